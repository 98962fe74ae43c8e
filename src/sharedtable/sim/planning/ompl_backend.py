"""OMPL backends (``ompl-rrtstar``, ``ompl-rrtconnect``), seeded and deterministic.

Unlike ``exact``, these backends plan every query, free or not, as the paper's RRT* did: the
returned paths carry the sampling planner's own (seeded) variability. RRT* stops at its budget
or as soon as its path is within ``cost_tolerance`` of the straight-line lower bound.

OMPL's global RNG is re-seeded before every query from the caller's ``numpy`` generator
(``ompl.util.RNG.setSeed``) and a fresh planner is built, so each query's sampling is fixed by
the seed. The budget is a *number of collision checks* derived from the time budget on a
reference machine (``checks_per_s``), not wall time: a wall-clock limit would make results
depend on machine load. A generous wall-time cap (10 x the budget) guards against hangs.
"""

from __future__ import annotations

import time

import numpy as np

from sharedtable.sim.planning import PlanResult
from sharedtable.sim.planning.collision import StateChecker

CHECKS_PER_S = 150_000  # collision checks per second of budget (measured rate of this checker)


def _ompl():
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    return ob, og, ou


class OmplPlanner:
    """RRT* or RRTConnect(+simplify) from OMPL on the joint box of the arm.

    Args:
        algorithm: ``"rrtstar"`` or ``"rrtconnect"``.
        budget_s: [s] nominal planning budget per query (converted to collision checks).
        step: [rad] collision-check resolution along motions.
    """

    def __init__(
        self,
        algorithm: str,
        budget_s: float = 0.2,
        step: float = 0.02,
        cost_tolerance: float = 0.01,
    ) -> None:
        self.algorithm = algorithm
        self.name = "ompl-" + algorithm
        self.deterministic = False  # seeded from the run's stream: a retry may find a path
        self.budget_s = budget_s
        self.step = step
        self.max_checks = int(budget_s * CHECKS_PER_S)
        self.cost_tolerance = cost_tolerance

    def plan(self, start, goal, checker: StateChecker, rng: np.random.Generator):
        ob, og, ou = _ompl()
        t0 = time.perf_counter()
        start = np.asarray(start, dtype=float)
        goal = np.asarray(goal, dtype=float)
        if not checker.valid(*goal):
            return PlanResult(None, "goal-blocked", time.perf_counter() - t0)
        ou.RNG.setSeed(int(rng.integers(1, 2**31 - 1)))
        lim = checker.arm.limits
        space = ob.RealVectorStateSpace(2)
        bounds = ob.RealVectorBounds(2)
        for k in range(2):
            bounds.setLow(k, float(lim[k, 0]))
            bounds.setHigh(k, float(lim[k, 1]))
        space.setBounds(bounds)
        ss = og.SimpleSetup(space)
        calls = [0]
        valid = checker.valid

        def is_valid(state) -> bool:
            calls[0] += 1
            return valid(state[0], state[1])

        ss.setStateValidityChecker(is_valid)
        si = ss.getSpaceInformation()
        si.setStateValidityCheckingResolution(self.step / space.getMaximumExtent())
        s = space.allocState()
        g = space.allocState()
        s[0], s[1] = float(start[0]), float(start[1])
        g[0], g[1] = float(goal[0]), float(goal[1])
        ss.setStartAndGoalStates(s, g)
        if self.algorithm == "rrtstar":
            objective = ob.PathLengthOptimizationObjective(si)
            bound = float(np.linalg.norm(goal - start))  # no path is shorter
            objective.setCostThreshold(ob.Cost((1.0 + self.cost_tolerance) * bound))
            ss.setOptimizationObjective(objective)
            planner = og.RRTstar(si)
        else:
            planner = og.RRTConnect(si)
        ss.setPlanner(planner)
        deadline = t0 + 10 * self.budget_s
        budget = self.max_checks
        exact_only = self.algorithm == "rrtconnect"

        def stop() -> bool:
            if calls[0] >= budget or time.perf_counter() > deadline:
                return True
            return exact_only and ss.haveExactSolutionPath()

        status = ss.solve(ob.PlannerTerminationCondition(stop))
        if not ss.haveExactSolutionPath() or not bool(status):
            return PlanResult(None, "no-path", time.perf_counter() - t0)
        if self.algorithm == "rrtconnect":
            ss.simplifySolution(1.0)
        p = ss.getSolutionPath()
        path = np.array([[p.getState(i)[0], p.getState(i)[1]] for i in range(p.getStateCount())])
        path[0], path[-1] = start, goal
        if not checker.path_valid(path, self.step):
            return PlanResult(None, "no-path", time.perf_counter() - t0)
        path.flags.writeable = False  # as every backend's (the exact planner's are cached)
        return PlanResult(path, "solved", time.perf_counter() - t0)
