"""Per-arm motion: the phases of one pick-and-place action and their planning.

An action runs through :class:`Phase` ``(REACT ->) REACH -> GRASP -> CARRY -> RELEASE``; an
agent that
finished early (or has nothing to do) ``RETRACT``\\ s to its rest pose and then ``WAITS``. Each
moving phase is planned in joint space when it starts (:class:`MotionPlanner`), around the
other arm as it stands, and followed at the arm's joint speed (:class:`Trajectory`). A query
with no solution is retried after ``replan_wait_s``.
"""

from __future__ import annotations

import enum
import functools
import math
import time
from dataclasses import dataclass
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from sharedtable import kernels
from sharedtable.actions import IDLE, Action
from sharedtable.board import Owner
from sharedtable.geometry import ArmGeometry, TableGeometry, arm_clearance
from sharedtable.policies.timing import HumanTiming
from sharedtable.sim import goals as sim_goals
from sharedtable.sim.config import SimConfig
from sharedtable.sim.goals import phase_goal_rows, rest_goal_rows
from sharedtable.sim.planning.collision import (
    ArmObstacleChecker,
    StateChecker,
    all_of,
    obstacle_checker,
)
from sharedtable.sim.planning.quick import NO_GOAL, STRAIGHT
from sharedtable.sim.trajectory import Trajectory


@runtime_checkable
class Body(Protocol):
    """An arm as the other arm plans around it and the safety monitor measures it: its
    footprint on the table plane, as it stands now.

    The simulator's arms (:class:`ArmMotion`) are bodies; so is another robot's arm driven
    from outside the world, e.g. a UR5 backend's capsules projected to the table
    (:class:`~sharedtable.live.robot_body.CapsuleBody`, the live loop's simulated table).
    """

    def clearance_to(self, arm: ArmGeometry, q) -> float:
        """[m] surface clearance between this body and ``arm`` at ``q`` [rad] (<= 0: contact)."""
        ...

    def checker_for(self, arm: ArmGeometry, margin: float) -> StateChecker:
        """The planning constraint: ``arm`` clear of this body by ``margin`` [m]."""
        ...


class Phase(enum.Enum):
    """Where an arm is in its action."""

    REACT = "react"
    REACH = "reach"
    GRASP = "grasp"
    CARRY = "carry"
    RELEASE = "release"
    RETRACT = "retract"
    WAITING = "waiting"

    # Cached on the member (read at every control step: an attribute once computed).
    @functools.cached_property
    def moving(self) -> bool:
        """A phase that follows a planned trajectory."""
        return self in (Phase.REACH, Phase.CARRY, Phase.RETRACT)

    @functools.cached_property
    def dwelling(self) -> bool:
        """A phase that stands still for a dwell time (reaction, grasp, release)."""
        return self in (Phase.REACT, Phase.GRASP, Phase.RELEASE)


@dataclass
class ArmMotion:
    """One arm's execution state within a turn (mutable)."""

    owner: Owner
    arm: ArmGeometry
    base_speed: float  # [rad/s] joint speed limit
    rest: tuple[float, float]  # [rad] rest configuration
    q: tuple[float, float]  # [rad] current configuration
    timing: HumanTiming | None = None  # a simulated human's motion variability
    speed: float = 0.0  # [rad/s] the current motion's speed (base speed x a sampled factor)
    react_s: float = 0.0  # [s] the current reaction delay
    action: Action = IDLE
    phase: Phase = Phase.WAITING
    traj: Trajectory | None = None
    clock: float = 0.0  # [s] time into the current phase
    retry_at: float = -1.0  # [s] world time of the next planning attempt (blocked query)
    released: bool = True  # the action of this turn is complete
    held_block: str | None = None
    failed_query: tuple | None = None  # the blocked query last retried, if it failed

    def __post_init__(self) -> None:
        self.speed = self.speed or self.base_speed

    def start(self, action: Action) -> None:
        """Begin a turn's action (``IDLE``: retract and wait)."""
        self.action = action
        self.released = action.is_idle
        self.held_block = None
        self.retry_at = -1.0

    # A planar 2-link arm as a :class:`Body` (the floats of the arm-to-arm clearance).
    def clearance_to(self, arm: ArmGeometry, q) -> float:
        return arm_clearance(self.arm, self.q, arm, q)

    def checker_for(self, arm: ArmGeometry, margin: float) -> ArmObstacleChecker:
        return obstacle_checker(arm, self.arm, self.q, margin)


class Coast(NamedTuple):
    """What an arm does over the coming control steps as long as nothing happens: the input of
    the event-to-event time advance (:mod:`sharedtable.sim.leap`).

    Each control step adds the step to the arm's phase ``clock`` (when ``advances``); on a
    trajectory the arm is then at ``traj.at(clock)``, else it stands still. Something happens
    (an event, which the step-by-step path executes) at the step whose clock reaches ``end_s``
    (within the phase machine's 1e-9 s), at the first step starting at world time
    ``until_time_s`` or later (a planning retry), and at a step after which the arms'
    clearance is not above ``above_clearance_m`` (a model's own rule for its steps). A path
    whose end runs into a dwell of ``then_dwell_s`` [s] (reach -> grasp, carry -> release:
    nothing planned or released, :meth:`PhaseMachine.then_dwell_s`) makes that end ordinary
    too: the arm then stands at the path's last point, dwelling, its clock from 0.

    A named tuple (made anew at every executed control step: cheap to build).
    """

    clock_s: float = 0.0  # [s] the phase clock now
    advances: bool = False  # the clock advances by one control step per step
    end_s: float = math.inf  # [s] the clock at which the phase ends
    traj: Trajectory | None = None  # the path followed (None: standing still)
    until_time_s: float = math.inf  # [s] world time from which a step is an event
    above_clearance_m: float = -math.inf  # [m] steps are ordinary while clearance stays above
    then_dwell_s: float | None = None  # [s] the dwell the path's end runs into (None: an event)


STILL = Coast()  # an arm that does nothing over the coming steps (waiting, or held by safety)


@functools.lru_cache(maxsize=4096)
def _centre(geometry: TableGeometry, loc) -> tuple[float, float]:
    """[m] the centre of a cell or slot (:meth:`TableGeometry.location_xy`), remembered per
    table (a planner is made for every episode)."""
    return tuple(map(float, geometry.location_xy(loc)))


@functools.lru_cache(maxsize=64)
def _rest_goal(rest: tuple[float, float]) -> np.ndarray:
    """A retract's one goal: the rest configuration [rad], as a read-only (1, 2) row."""
    goal = np.array([rest], dtype=float)
    goal.flags.writeable = False
    return goal


class MotionPlanner:
    """Plans each moving phase of either arm around the other (one planner, one stream).

    The robot also keeps clear of the human's *rest* pose by the safety model's release
    clearance (``stop``: the resume distance) +5 mm, so a robot can never be stopped by a resting
    human (no deadlock by construction). A start already inside the inflated obstacle shrinks
    the margin to the start's clearance (:meth:`ArmObstacleChecker.relaxed_for`).

    Args:
        geometry: the table and arms.
        config: the simulator parameters.
        planner: a joint-space planner (``plan(start, goal, checker, rng)``).
        rng: the planners' generator (None for a planner that draws nothing: one whose
            ``deterministic`` is true).
        release_m: [m] the safety model's release clearance (``SafetyModel.release_clearance_m``;
            None: the config's resume distance).
    """

    def __init__(
        self,
        geometry: TableGeometry,
        config: SimConfig,
        planner,
        rng,
        release_m: float | None = None,
    ) -> None:
        self.geometry = geometry
        self.config = config
        self.release_m = config.resume_distance_m if release_m is None else release_m
        self.keep_out_m = self.release_m + 0.005  # [m] the robot's keep-out of the resting human
        self.planner = planner
        self.rng = rng
        self.replans = 0
        self.planning_time_s = 0.0  # [s] wall-clock time spent planning
        # The planner's answers without a search, in one call per query, if it has them
        # (the exact planner: :mod:`~sharedtable.sim.planning.quick`).
        quick = getattr(planner, "quick_answers", None)
        self.quick = quick() if quick is not None else None

    def _constraint(self, ag: ArmMotion, other: Body, margin: float, keep_out: bool):
        """``ag`` clear of ``other`` by ``margin`` [m] (and, with ``keep_out``, of ``other``'s
        rest pose: :meth:`keep_out`), relaxed for ``ag``'s start."""
        checker = other.checker_for(ag.arm, margin)
        if keep_out:
            checker = all_of([checker, self.keep_out(ag, other)])
        return checker.relaxed_for(ag.q)

    def keep_out(self, ag: ArmMotion, other: ArmMotion) -> ArmObstacleChecker:
        """``ag`` clear of ``other`` at rest by the release clearance (+5 mm); built once per
        process (:func:`~sharedtable.sim.planning.collision.obstacle_checker`: a checker is a
        pure function of its key)."""
        return obstacle_checker(ag.arm, other.arm, other.rest, self.keep_out_m)

    def goal_configs(self, ag: ArmMotion) -> np.ndarray:
        """IK goals for the agent's current phase, preferred branch first, one per row (k, 2)
        [rad] (:func:`~sharedtable.sim.goals.phase_goals`; read-only)."""
        if ag.phase is Phase.RETRACT:
            return _rest_goal(ag.rest)
        loc = ag.action.source if ag.phase is Phase.REACH else ag.action.target
        x, y = _centre(self.geometry, loc)
        return phase_goal_rows(ag.arm, x, y, ag.q)

    def rest_goals(self, ag: ArmMotion) -> np.ndarray:
        """Rest = the rest *hand position*, on whichever elbow branch (and winding) is nearest
        the current configuration: retracting never flips the elbow
        (:func:`~sharedtable.sim.goals.rest_goals`), one goal per row (k, 2) [rad]."""
        return rest_goal_rows(ag.arm, ag.rest, ag.q)

    @staticmethod
    def clear_goals(ag: ArmMotion, other: Body, goals: np.ndarray, clear_m: float):
        """The rows of ``goals`` [rad] at which ``ag`` is clear of ``other`` by more than
        ``clear_m`` [m] (:meth:`Body.clearance_to`; against a planar arm, compiled, in one
        kernel call: the same floats)."""
        if isinstance(other, ArmMotion) and kernels.compiled():
            arm, q = other.arm, other.q
            clear = np.empty(len(goals), dtype=bool)
            sim_goals.clear_rows(arm.kernel_args, q[0], q[1], arm.radius, ag.arm.kernel_args,
                                 ag.arm.radius, goals, clear_m, clear)  # fmt: skip
            return goals[clear]
        return [g for g in goals if other.clearance_to(ag.arm, g) > clear_m]

    def first_path(self, start, goals, checker):
        """The first goal's successful plan, or the last failure (None without goals)."""
        t0 = time.perf_counter()
        res = None
        start = np.array(start)  # one array for every goal (the planners do not change it)
        for goal in goals:
            res = self.planner.plan(start, goal, checker, self.rng)
            if res.ok:
                break
        self.planning_time_s += time.perf_counter() - t0
        return res

    def failed(self, ag: ArmMotion, retry_at_s: float, times: int = 1) -> None:
        """``ag``'s phase query failed (``times`` times): counted as replans, no path, the
        next attempt at world time ``retry_at_s`` [s]."""
        self.replans += times
        ag.traj = None
        ag.retry_at = retry_at_s

    def path_around(
        self, ag: ArmMotion, other: Body, goals, margin: float, keep_out: bool = False
    ) -> tuple[np.ndarray | None, float]:
        """The path of :meth:`first_path` from ``ag``'s configuration to the first of
        ``goals`` it reaches clear of ``other`` by ``margin`` [m] (and, with ``keep_out``, of
        ``other``'s rest pose), None if none; and the margin relaxed for the start [m].

        Against a planar arm, with the kernels compiled and a planner that has them, the
        answers that need no search come from one call
        (:class:`~sharedtable.sim.planning.quick.QuickAnswers`: the same answers); only a
        goal that needs the search, and the goals after it, go through the checkers."""
        quick = self.quick
        if quick is not None and len(goals) and isinstance(other, ArmMotion) and kernels.compiled():
            t0 = time.perf_counter()
            keep_q = other.rest if keep_out else None
            kind, first, relaxed = quick.first(
                ag.arm, ag.q, other.arm, other.q, margin, np.asarray(goals, dtype=float),
                keep_q, self.keep_out_m,
            )  # fmt: skip
            self.planning_time_s += time.perf_counter() - t0
            if kind == STRAIGHT:
                return np.array([ag.q, goals[first]]), relaxed
            if kind == NO_GOAL:
                return None, relaxed
            goals = goals[first:]
        checker = self._constraint(ag, other, margin, keep_out)
        res = self.first_path(ag.q, goals, checker)
        return (res.path if res is not None and res.ok else None), checker.margin

    def _phase_margin(self, ag: ArmMotion) -> tuple[float, bool]:
        """A phase query's margin [m], and whether it keeps out of the other arm's rest pose
        (the robot's do: it never plans into a stop against the human at rest)."""
        robot = ag.owner is Owner.ROBOT
        return self.config.planning_margin_for(robot), robot

    def retry_query(self, ag: ArmMotion, other: Body) -> tuple | None:
        """``ag``'s phase query with ``other``'s configuration left open, as the leap asks it
        at each retry of a blocked phase (:meth:`QuickAnswers.query
        <sharedtable.sim.planning.quick.QuickAnswers.query>`, the arguments of
        :meth:`plan_phase`'s first call); None where :meth:`path_around` would not take the
        quick answers."""
        quick = self.quick
        if quick is None or not isinstance(other, ArmMotion) or not kernels.compiled():
            return None
        goals = self.goal_configs(ag)
        if not len(goals):
            return None
        margin, keep_out = self._phase_margin(ag)
        keep_q = other.rest if keep_out else None
        return quick.query(ag.arm, ag.q, other.arm, margin, goals, keep_q, self.keep_out_m)

    def plan_phase(self, ag: ArmMotion, other: Body, now: float) -> bool:
        """Plan ``ag``'s current moving phase; on failure schedule a retry at ``now`` +
        ``replan_wait_s``."""
        path, _ = self.path_around(ag, other, self.goal_configs(ag), *self._phase_margin(ag))
        if path is None:
            self.failed(ag, now + self.config.replan_wait_s)
            return False
        ag.traj = Trajectory(path, ag.speed)
        ag.clock = 0.0
        ag.retry_at = -1.0
        return True


class PhaseMachine:
    """Advances an arm through its phases (the transitions of :class:`Phase`).

    :meth:`advance` returns the block id an arm released in this step (the engine moves the
    block on its board), else None. An arm with a :class:`HumanTiming` waits a sampled reaction
    delay before each reach and moves each motion at a sampled speed factor, drawn from
    ``rng`` (the engine's own stream; nothing is drawn for a deterministic timing).

    ``same_answers``: the planner answers a query the same way every time (deterministic, as
    ``exact``); a blocked query retried with nothing changed then fails again without being
    asked (:meth:`retry`).
    """

    def __init__(
        self, motion: MotionPlanner, config: SimConfig, rng=None, same_answers: bool = False
    ) -> None:
        self.motion = motion
        self.config = config
        self.rng = rng
        self.same_answers = same_answers

    def begin(self, ag: ArmMotion, other: Body, action: Action, now: float) -> None:
        """Start a turn's action: react (a variable human), reach, or retract when idle."""
        ag.start(action)
        if action.is_idle:
            self.enter(ag, other, Phase.RETRACT, now)
        elif ag.timing is not None and ag.timing.reaction_mean_s > 0:
            ag.react_s = ag.timing.reaction_delay(self.rng)
            self.enter(ag, other, Phase.REACT, now)
        else:
            self.enter(ag, other, Phase.REACH, now)

    def enter(self, ag: ArmMotion, other: Body, phase: Phase, now: float) -> None:
        ag.phase = phase
        ag.clock = 0.0
        ag.traj = None
        if phase.moving:
            if ag.timing is not None and ag.timing.speed_cv > 0:
                ag.speed = ag.base_speed * ag.timing.speed_factor(self.rng)
            self.motion.plan_phase(ag, other, now)

    def advance(self, ag: ArmMotion, other: Body, dt: float, now: float) -> str | None:
        """Advance ``ag`` by one control step ``dt`` [s] at world time ``now`` [s]."""
        if ag.phase is Phase.WAITING:
            return None
        if ag.phase.dwelling:
            ag.clock += dt
            if ag.clock >= self.dwell_s(ag) - 1e-9:
                return self._phase_done(ag, other, now)
            return None
        if ag.traj is None:
            if now >= ag.retry_at:
                self.retry(ag, other, now)
            return None
        ag.clock += dt
        ag.q = ag.traj.at(ag.clock)
        if ag.clock >= ag.traj.duration - 1e-9:
            ag.q = ag.traj.at(ag.traj.duration)
            return self._phase_done(ag, other, now)
        return None

    def retry(self, ag: ArmMotion, other: Body, now: float) -> bool:
        """Plan ``ag``'s blocked phase again (:meth:`MotionPlanner.plan_phase`: True if
        planned). With ``same_answers``, the query it failed last, asked again with both arms
        standing as they stood (the same configuration objects: not moved since), in the same
        phase of the same action, fails at once, counted and rescheduled as the planner's
        failure."""
        if self.retry_fails(ag, other):
            self.motion.failed(ag, now + self.config.replan_wait_s)
            return False
        planned = self.motion.plan_phase(ag, other, now)
        known = self.same_answers and isinstance(other, ArmMotion)
        ag.failed_query = None if planned or not known else self._query(ag, other)
        return planned

    def retry_fails(self, ag: ArmMotion, other: Body) -> bool:
        """Would :meth:`retry` fail at once, without asking the planner (the same query
        failed last, with both arms standing as they stood)?"""
        last = ag.failed_query
        if last is None or ag.traj is not None or not isinstance(other, ArmMotion):
            return False
        phase, action, q, other_arm, other_q = last  # the objects of ``_query``
        return (
            ag.phase is phase
            and ag.action is action
            and ag.q is q
            and other.arm is other_arm
            and other.q is other_q
        )

    @staticmethod
    def _query(ag: ArmMotion, other: ArmMotion) -> tuple:
        """What a blocked phase's query is made of, as objects (compared by identity)."""
        return (ag.phase, ag.action, ag.q, other.arm, other.q)

    def then_dwell_s(self, ag: ArmMotion) -> float | None:
        """[s] the dwell of the phase ``ag``'s path runs into at its end when that end neither
        plans nor releases (reach -> grasp, carry -> release), ``math.inf`` for the retract of
        an arm whose action is done (it then waits: nothing planned, released or changed for
        the turn, its clock stopped at the path's end), else None."""
        if ag.phase is Phase.REACH:
            return self.config.grasp_dwell_s
        if ag.phase is Phase.CARRY:
            return self.config.release_dwell_s
        if ag.phase is Phase.RETRACT and ag.released:
            return math.inf
        return None

    def coasted_into_dwell(
        self, ag: ArmMotion, other: Body, now: float, clock_s: float, q: tuple[float, float]
    ) -> None:
        """The world jumped over ``ag``'s path's end (:meth:`then_dwell_s`): the phase done as
        :meth:`advance` does it (nothing planned), then the dwell's clock [s] after the jump
        (waiting: the clock the path ended with), with ``ag`` at its path's last point ``q``
        [rad]."""
        self._phase_done(ag, other, now)
        ag.clock = clock_s
        ag.q = q

    def dwell_s(self, ag: ArmMotion) -> float:
        """[s] how long ``ag``'s current (dwelling) phase stands still."""
        c = self.config
        if ag.phase is Phase.REACT:
            return ag.react_s
        return c.grasp_dwell_s if ag.phase is Phase.GRASP else c.release_dwell_s

    def coast(self, ag: ArmMotion) -> Coast:
        """What :meth:`advance` does to ``ag`` over the coming steps until its next event."""
        if ag.phase is Phase.WAITING:
            return STILL
        if ag.phase.dwelling:
            return Coast(ag.clock, True, self.dwell_s(ag))
        if ag.traj is None:  # a blocked query, retried at ``retry_at``
            return Coast(until_time_s=ag.retry_at)
        return Coast(ag.clock, True, ag.traj.duration, ag.traj, then_dwell_s=self.then_dwell_s(ag))

    def coasted(self, ag: ArmMotion, coast: Coast, clock_s: float, q: tuple[float, float]) -> None:
        """The world jumped over ordinary steps of ``coast`` (:meth:`coast`): the clock [s] and
        configuration [rad] they ended with."""
        if coast.advances:
            ag.clock = clock_s
            ag.q = q

    def _phase_done(self, ag: ArmMotion, other: Body, now: float) -> str | None:
        if ag.phase is Phase.REACT:
            self.enter(ag, other, Phase.REACH, now)
        elif ag.phase is Phase.REACH:
            ag.held_block = ag.action.block
            self.enter(ag, other, Phase.GRASP, now)
        elif ag.phase is Phase.GRASP:
            self.enter(ag, other, Phase.CARRY, now)
        elif ag.phase is Phase.CARRY:
            self.enter(ag, other, Phase.RELEASE, now)
        elif ag.phase is Phase.RELEASE:
            block = ag.held_block
            ag.held_block = None
            ag.released = True
            if self.config.retract_when_waiting:
                self.enter(ag, other, Phase.RETRACT, now)
            else:
                ag.phase = Phase.WAITING
            return block
        elif ag.phase is Phase.RETRACT:
            ag.released = ag.released or ag.action.is_idle
            ag.phase = Phase.WAITING
            ag.traj = None
        return None
