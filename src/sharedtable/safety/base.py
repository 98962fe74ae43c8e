"""The safety model protocol: what the robot's safety function observes, what it commands, and
the bound an engine needs to skip control steps safely.

Every control step (the simulator) or camera frame (the live rig) a safety model observes the
separation between the two arms: their *clearance* [m] (surface to surface, the arms'
capsules) and, for a model that asks (``needs_speeds``), the human's speed towards the robot
and the robot's speed at full command. It commands a *speed scale* in [0, 1] for the robot's
motion: 1 full speed, 0 a stop (a *safety stop* is counted each time the scale drops to 0).

Everything a model counts is counted alike (:class:`SafetyTally`): safety stops, contacts
(clearance <= 0, one per contact episode), the time the robot ran slowed (0 < scale < 1), the
least clearance, and the least *separation margin*, the clearance minus the separation the
model required, over the control steps in which it let the robot move.

An engine that jumps over control steps (the simulator's :mod:`~sharedtable.sim.leap`) asks
the model for its *quiet band* (:meth:`SafetyModel.quiet_band`): the clearances for which an
observation changes nothing but the least clearance and margin, and the floor below which a
step must be observed exactly (:attr:`SafetyModel.quiet_floor_m`). A model that needs speeds
has no quiet band: every step is observed.

Models are registered in :data:`SAFETY_MODELS` (below) by a factory ``(context, **options)``; a
new model is one module and one registry entry (``docs/extending.md``).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol, runtime_checkable

from sharedtable.errors import SharedTableError
from sharedtable.registry import Registry

#: [m] the default stop threshold and the resume threshold of its 1 cm hysteresis (the
#: simulator's ``stop_distance_m`` / ``resume_distance_m`` and the live safety path's; sources:
#: ``docs/simulation.md``). Defined here once.
DEFAULT_STOP_DISTANCE_M = 0.08
DEFAULT_RESUME_DISTANCE_M = 0.09


@dataclass(frozen=True)
class SafetyContext:
    """What an engine tells the safety model it builds.

    Attributes:
        stop_distance_m: [m] the engine's stop threshold (the paper's, ``stop``'s).
        resume_distance_m: [m] the engine's resume threshold.
        control_step_s: [s] how often the model observes (a control step, a camera frame).
    """

    stop_distance_m: float = DEFAULT_STOP_DISTANCE_M
    resume_distance_m: float = DEFAULT_RESUME_DISTANCE_M
    control_step_s: float = 0.02


class Speeds(NamedTuple):
    """What a model that ``needs_speeds`` observes besides the clearance (all >= 0)."""

    human_m_s: float = 0.0  # [m/s] how fast the human closes the gap to the robot
    robot_m_s: float = 0.0  # [m/s] the robot's speed bound at full command
    robot_joint_rad_s: float = 0.0  # [rad/s] the robot's joint speed at full command


STILL_ARMS = Speeds()  # what a model that does not ask for speeds is given


@dataclass
class SafetyTally:
    """What every safety model counts (see the module docstring)."""

    stops: int = 0
    collisions: int = 0
    slowdown_time_s: float = 0.0  # [s] time the robot ran slowed (0 < scale < 1)
    min_clearance_m: float = math.inf  # [m] over every observation
    turn_slowdown_s: float = 0.0  # [s] slowed time since the last new_turn()
    turn_margin_m: float = math.inf  # [m] least margin since the last new_turn()
    scale: float = 1.0  # the last command
    moving: bool = True  # the last command was > 0
    in_contact: bool = False

    def observe(self, clearance_m: float, scale: float, required_m: float, dt_s: float) -> None:
        """One observation: the clearance [m], the command, the separation [m] the command
        needed (its margin is counted only when ``scale > 0``), the observation period [s]."""
        # Each ``if x < least: least = x`` is ``least = min(least, x)``, as it picks (NaN too).
        if clearance_m < self.min_clearance_m:
            self.min_clearance_m = clearance_m
        contact = clearance_m <= 0.0
        if contact and not self.in_contact:
            self.collisions += 1
        self.in_contact = contact
        self.scale = scale
        if scale <= 0.0:
            if self.moving:
                self.stops += 1
            self.moving = False
            return
        self.moving = True
        margin = clearance_m - required_m
        if margin < self.turn_margin_m:
            self.turn_margin_m = margin
        if scale < 1.0:
            self.slowdown_time_s += dt_s
            self.turn_slowdown_s += dt_s

    def new_turn(self) -> None:
        """Start a turn's slowed time and least margin afresh."""
        self.turn_slowdown_s = 0.0
        self.turn_margin_m = math.inf


class TallyCounts:
    """The counts of a model's :attr:`tally` under the names the engines read (a mixin)."""

    tally: SafetyTally

    @property
    def stops(self) -> int:
        """Safety stops (the command dropped to 0)."""
        return self.tally.stops

    @property
    def collisions(self) -> int:
        """Contact episodes (clearance <= 0)."""
        return self.tally.collisions

    @property
    def min_clearance(self) -> float:
        """[m] the least clearance observed."""
        return self.tally.min_clearance_m


@runtime_checkable
class SafetyModel(Protocol):
    """What every safety model provides."""

    name: str
    needs_speeds: bool  # observe the speeds too (the engine measures them every step)
    tally: SafetyTally

    @property
    def stopped(self) -> bool:
        """The last command was a stop (scale 0)."""

    @property
    def release_clearance_m(self) -> float:
        """[m] above this clearance a still human never holds the robot stopped (engines keep
        the robot this far from the human's rest pose, and a backing-off human retreats this
        far: no deadlock)."""

    def command(self, clearance_m: float, speeds: Speeds = STILL_ARMS) -> float:
        """Observe one step, the arms' clearance [m] and (if ``needs_speeds``) their
        :class:`Speeds`, and return the speed scale in [0, 1] for the robot."""

    def new_turn(self) -> None:
        """A turn begins: its least margin starts afresh (the other counts go on)."""

    def quiet_band(self) -> tuple[float, float] | None:
        """The open interval of clearances [m] for which :meth:`command` would change nothing
        but the least clearance and margin; None when every step must be observed."""

    @property
    def quiet_floor_m(self) -> float:
        """[m] a skipped step's clearance must be no lower than this (the least clearance and
        margin then stay exact)."""

    def update_quiet(self, min_clearance_m: float) -> None:
        """Observe a run of clearances inside :meth:`quiet_band` whose least is
        ``min_clearance_m`` [m]: the same as :meth:`command` on each of them."""


SafetyFactory = Callable[..., SafetyModel]
SAFETY_MODELS: Registry[SafetyFactory] = Registry("safety model")
SAFETY_MODELS.register_lazy(
    "stop",
    "sharedtable.safety.stop:StopModel.from_context",
    help="stop below a clearance, resume above another (paper)",
)
SAFETY_MODELS.register_lazy(
    "ssm",
    "sharedtable.safety.ssm:SsmModel",
    help="ISO/TS 15066 speed and separation monitoring: slow to keep S_p",
)


def make_safety_model(
    name: str,
    context: SafetyContext | None = None,
    options: Mapping[str, Any] | None = None,
) -> SafetyModel:
    """Safety model ``name`` for an engine (``context``), with its ``options`` (one
    :class:`SharedTableError` line for an unknown name, key or bad value)."""
    factory = SAFETY_MODELS.get(name)
    options = dict(options or {})
    unknown = _unknown_options(factory, frozenset(options))
    if unknown is not None:
        raise SharedTableError(f"safety model {name!r}: {unknown}")
    return factory(context or SafetyContext(), **options)


@functools.lru_cache(maxsize=64)
def _unknown_options(factory: SafetyFactory, names: frozenset[str]) -> str | None:
    """Why ``factory`` does not take options ``names`` (None: it does). A pure function of
    the two, computed once (an engine builds its model at every reset)."""
    import inspect

    signature = inspect.signature(factory)
    try:
        signature.bind(None, **dict.fromkeys(names))
    except TypeError:
        takes_any = any(p.kind is p.VAR_KEYWORD for p in signature.parameters.values())
        allowed = [p for p in list(signature.parameters)[1:] if not takes_any]
        unknown = sorted(names - set(allowed))
        return f"unknown option(s) {', '.join(unknown)}" + (
            f" (allowed: {', '.join(allowed)})" if allowed else " (it takes none)"
        )
    return None


def check_safety(name: str, options: Mapping[str, Any] | None = None, source: str = "") -> None:
    """Refuse an unknown safety model or bad options now (one error line naming ``source``),
    by building the model once with the default context."""
    try:
        make_safety_model(name, SafetyContext(), options)
    except SharedTableError as exc:
        raise SharedTableError(f"{source}: {exc}" if source else str(exc)) from None
