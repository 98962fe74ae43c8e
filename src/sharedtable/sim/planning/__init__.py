"""Joint-space motion planning behind one interface, selectable by name (``--planner``).

``plan(start, goal, checker, rng) -> PlanResult``; the obstacle is the other arm frozen where it
stands, inflated by the planning margin (:class:`ArmObstacleChecker`). Backends:

* ``exact``: our own 2-DOF planner (straight line if free, else a configuration-space grid
  with Dijkstra, then shortcutting and vertex relaxation); deterministic.
* ``ompl-rrtstar``: OMPL's RRT* (the paper's planner) with an iteration budget.
* ``ompl-rrtconnect``: OMPL's RRTConnect followed by OMPL's path simplification.

The exact planner's collision maps and answers are cached per process (:mod:`.cache`,
:mod:`.maps`); :func:`clear_caches` empties them (results never depend on them).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from sharedtable.registry import Registry
from sharedtable.sim.planning.cache import clear_caches
from sharedtable.sim.planning.collision import (
    ArmObstacleChecker,
    StateChecker,
    densify,
    path_cost,
)


@dataclass
class PlanResult:
    """A planned joint path (waypoints (k, 2) [rad], start and goal included; read-only, a
    cached answer's own array) or a failure."""

    path: np.ndarray | None
    status: str  # "straight", "solved", "goal-blocked", "no-path"
    planning_time_s: float = 0.0

    @property
    def ok(self) -> bool:
        return self.path is not None

    @property
    def cost(self) -> float:
        """[rad] joint-space path length (inf on failure)."""
        return path_cost(self.path) if self.path is not None else float("inf")


class Planner(Protocol):
    """A joint-space planner. ``deterministic``: it answers the same query the same way every
    time (no ``rng`` drawn: the world passes ``rng=None``), so the simulator may skip a failed
    query asked again unchanged (:meth:`~sharedtable.sim.motion.PhaseMachine.retry`); a
    plug-in without the attribute is taken as not deterministic."""

    name: str
    deterministic: bool

    def plan(
        self,
        start: np.ndarray,
        goal: np.ndarray,
        checker: StateChecker,
        rng: np.random.Generator | None,
    ) -> PlanResult: ...


PLANNERS: Registry = Registry("planner")

PLANNERS.register_lazy(
    "exact",
    "sharedtable.sim.planning:exact_planner",
    help="2-DOF grid Dijkstra + shortcutting, deterministic (default)",
)
PLANNERS.register_lazy(
    "ompl-rrtstar",
    "sharedtable.sim.planning:rrtstar_planner",
    help="OMPL RRT* (the paper's planner), seeded, a budget of collision checks",
)
PLANNERS.register_lazy(
    "ompl-rrtconnect",
    "sharedtable.sim.planning:rrtconnect_planner",
    help="OMPL RRTConnect + path simplification, seeded",
)


def exact_planner(config) -> Planner:
    """2-DOF grid Dijkstra + shortcutting, deterministic (default)."""
    from sharedtable.sim.planning.exact import ExactGridPlanner

    return ExactGridPlanner(
        grid=config.exact_grid,
        step=config.collision_step_rad,
        refine_rounds=config.exact_refine_rounds,
    )


def rrtstar_planner(config) -> Planner:
    """OMPL RRT* (the paper's planner), seeded, a budget of collision checks."""
    from sharedtable.sim.planning.ompl_backend import OmplPlanner

    return OmplPlanner("rrtstar", budget_s=config.rrtstar_time_s, step=config.collision_step_rad)


def rrtconnect_planner(config) -> Planner:
    """OMPL RRTConnect + path simplification, seeded."""
    from sharedtable.sim.planning.ompl_backend import OmplPlanner

    return OmplPlanner(
        "rrtconnect", budget_s=config.rrtconnect_time_s, step=config.collision_step_rad
    )


def make_planner(name: str, config) -> Planner:
    """A registered planner by name, configured from a ``SimConfig``."""
    return PLANNERS.get(name)(config)


__all__ = [
    "PLANNERS",
    "ArmObstacleChecker",
    "PlanResult",
    "Planner",
    "StateChecker",
    "clear_caches",
    "densify",
    "make_planner",
]
