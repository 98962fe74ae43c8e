"""How the simulated human arm moves: a registered, swappable modelling assumption.

The simulated human never stops for safety (the robot does). What it does when its path is
blocked by the robot is a model, chosen by name (``SimConfig.human_motion``):

``back-off`` (default)
    It does not walk into the robot: if its next step would bring it within
    ``contact_margin_m`` of the robot (and closer than it already is), it re-plans from where
    it is around the robot's current pose; if that fails, it backs off towards its rest pose,
    and once farther than the safety model's release clearance (``stop``: the resume distance)
    it retries its goal every ``replan_wait_s`` (no deadlock: at rest it is farther than that
    from the robot anywhere on the table). When no path home exists around the robot, or none
    it can follow from where it is, it steps away from the robot along the gradient of their
    clearance (:func:`escape_path`) instead of standing still: until it is clear by the release
    clearance (a stopped robot would wait for it forever), and while the robot has no path past
    it, as far as stepping away helps (a blocked robot would wait as long). Each of these three
    waits was a livelock on random layouts (``docs/simulation.md``).

The robot it avoids is a :class:`~sharedtable.sim.motion.Body`: the world's planar robot, or a
robot driven from outside the world (the live loop's UR5, its capsules on the table plane).
"""

from __future__ import annotations

import math
from typing import Protocol

import numpy as np

from sharedtable.registry import Registry
from sharedtable.sim.config import SimConfig
from sharedtable.sim.motion import ArmMotion, Body, Coast, MotionPlanner, PhaseMachine
from sharedtable.sim.trajectory import Trajectory


class HumanMotionModel(Protocol):
    """One control step of the simulated human arm.

    A model may also offer the leap its retries (optional, :class:`BackOffHuman` does):
    ``retry_query(hum, rob)``, the question a retry at its coast's ``until_time_s`` asks
    (:func:`~sharedtable.sim.leap.ordinary_steps`' ``human_query``, or None), and
    ``retried(hum, times, retry_at_s)``, what the retries the leap ran over leave.
    """

    def start_turn(self) -> None:
        """Forget per-turn state (a new action begins)."""

    def step(self, hum: ArmMotion, rob: Body, dt: float, now: float) -> str | None:
        """Advance the human by ``dt`` [s] at world time ``now`` [s]; returns the id of a block
        it released in this step, else None."""

    def coast(self, hum: ArmMotion) -> Coast | None:
        """What :meth:`step` does over the coming steps until something happens, or None when
        the model cannot tell (every step is then executed one by one)."""

    def coasted(self, hum: ArmMotion, coast: Coast, clock_s: float, q: tuple[float, float]) -> None:
        """The world jumped over ordinary steps of ``coast``: the clock [s] and configuration
        [rad] they ended with."""

    def coasted_into_dwell(
        self, hum: ArmMotion, rob: Body, now: float, clock_s: float, q: tuple[float, float]
    ) -> None:
        """The world jumped over the end of the path of the human's coast into the dwell after
        it (asked only of a model whose coasts set ``then_dwell_s``): the phase ended, the
        world time now ``now`` [s], then the dwell's clock [s] and the path's last point
        ``q`` [rad]."""


HUMAN_MOTIONS: Registry[type] = Registry("human motion model")

HUMAN_MOTIONS.register_lazy(
    "back-off",
    "sharedtable.sim.human_motion:BackOffHuman",
    help="re-plan around the robot, else back off towards rest (default)",
)


class BackOffHuman:
    """Re-plan around the robot, else back off towards rest (see the module docstring)."""

    def __init__(self, phases: PhaseMachine, motion: MotionPlanner, config: SimConfig) -> None:
        self.phases = phases
        self.motion = motion
        self.config = config
        self.backoff: Trajectory | None = None  # the retreat path while blocked
        self.backoff_clock = 0.0  # [s]
        self.backoff_floor = 0.0  # [m] clearance the retreat path was planned to keep
        self._last_retreat: tuple | None = None  # (its situation, floor, path): _start_back_off

    def start_turn(self) -> None:
        self.backoff = None

    def step(self, hum: ArmMotion, rob: Body, dt: float, now: float) -> str | None:
        if not hum.phase.moving:
            return self.phases.advance(hum, rob, dt, now)
        if self.backoff is not None:
            self._back_off_step(hum, rob, dt, now)
            return None
        if hum.traj is None:  # a failed plan: back off instead of standing in the way
            if now >= hum.retry_at and self.phases.retry(hum, rob, now):
                return None
            self._start_back_off(hum, rob, now)
            return None
        nxt = hum.traj.at(hum.clock + dt)
        if self._may_step(hum, rob, nxt):
            return self.phases.advance(hum, rob, dt, now)
        # Blocked: a detour from here whose first step is allowed, else back off.
        if self.motion.plan_phase(hum, rob, now) and self._may_step(hum, rob, hum.traj.at(dt)):
            return None
        self._start_back_off(hum, rob, now)
        return None

    def coast(self, hum: ArmMotion) -> Coast | None:
        """Dwelling or waiting as the phase machine says. On its planned path while each step
        keeps it farther than the contact margin from the robot (:meth:`_may_step` is then
        true without comparing with the clearance before the step), its end into a dwell
        included (:meth:`coasted_into_dwell`). Backing off, before its
        retry time: along the retreat path while each step keeps it clear of the robot by
        the path's floor or the contact margin, or, at the path's end, standing still."""
        if not hum.phase.moving:
            return self.phases.coast(hum)
        if self.backoff is not None:
            if self.backoff_clock >= self.backoff.duration - 1e-9:
                return Coast(until_time_s=hum.retry_at)
            above = max(0.0, min(self.backoff_floor - 1e-6, self.config.contact_margin_m))
            return Coast(
                self.backoff_clock,
                True,
                self.backoff.duration,
                self.backoff,
                until_time_s=hum.retry_at,
                above_clearance_m=above,
            )
        if hum.traj is None:
            return None
        cm, then = self.config.contact_margin_m, self.phases.then_dwell_s(hum)
        return Coast(
            hum.clock, True, hum.traj.duration, hum.traj, above_clearance_m=cm, then_dwell_s=then
        )

    def coasted(self, hum: ArmMotion, coast: Coast, clock_s: float, q: tuple[float, float]) -> None:
        if self.backoff is not None and hum.phase.moving:
            if coast.advances:
                self.backoff_clock = clock_s
                hum.q = q
            return
        self.phases.coasted(hum, coast, clock_s, q)

    def coasted_into_dwell(
        self, hum: ArmMotion, rob: Body, now: float, clock_s: float, q: tuple[float, float]
    ) -> None:
        """The world jumped over the end of the human's path into its dwell (its coast's
        ``then_dwell_s``): the phase machine's step there, then the dwell's clock [s]."""
        self.phases.coasted_into_dwell(hum, rob, now, clock_s, q)

    def retry_query(self, hum: ArmMotion, rob: Body) -> tuple[tuple, float] | None:
        """The leap's question for the human's next retry (:func:`~sharedtable.sim.leap.
        ordinary_steps`' ``human_query``): standing at the end of a retreat, on a rest pose
        (the first of its rest goals), a retry at which it is clear of the robot by more than
        the release clearance, and whose query finds no path, leaves it where it stands: the
        retreat planned then is its own rest pose (the nearest goal, clear, reached by a
        straight line of length 0, with no margin), and only the retry time and the counts
        change (:meth:`retried`). The query with the robot's configuration left open
        (:meth:`MotionPlanner.retry_query`) and that clearance [m]; None otherwise."""
        backoff = self.backoff
        if backoff is None or not hum.phase.moving or hum.traj is not None:
            return None
        if self.backoff_clock < backoff.duration - 1e-9:
            return None  # on its way
        query = self.motion.retry_query(hum, rob)
        if query is None:
            return None
        rest = self.motion.rest_goals(hum)
        if not len(rest) or rest[0, 0] != hum.q[0] or rest[0, 1] != hum.q[1]:
            return None  # not on a rest pose: the next retreat goes somewhere
        return query, max(self.motion.release_m, _CLEAR_M)

    def retried(self, hum: ArmMotion, times: int, retry_at_s: float) -> None:
        """The leap ran over ``times`` retries asked by :meth:`retry_query`: each failed
        (counted, the phase unplanned) and planned the retreat that keeps the human where it
        stands; the next retry at ``retry_at_s`` [s]."""
        self.motion.failed(hum, retry_at_s, times)
        hum.failed_query = None  # not known here: the next retry asks the planner
        self.backoff = Trajectory(np.array([hum.q, hum.q]), hum.speed)
        self.backoff_clock = 0.0
        self.backoff_floor = 0.0  # no margin, the start far clear of it
        self._last_retreat = None

    def _start_back_off(self, hum: ArmMotion, rob: Body, now: float) -> None:
        self.backoff_clock = 0.0
        hum.retry_at = now + self.config.replan_wait_s
        blocked = isinstance(rob, ArmMotion) and rob.phase.moving and rob.traj is None
        # The retreat is a pure function of where both arms stand, the human's speed and
        # whether the robot is blocked; with a deterministic planner the last one is reused
        # when nothing changed (the same configuration objects: neither arm moved since).
        situation = None
        if self.phases.same_answers and isinstance(rob, ArmMotion):
            situation = (hum.arm, hum.q, hum.speed, rob.arm, rob.q, blocked)
            last = self._last_retreat
            if last is not None and all(a is b for a, b in zip(situation, last[0], strict=True)):
                _, self.backoff_floor, self.backoff = last
                return
        self.backoff = self._retreat(hum, rob, blocked)
        self._last_retreat = (
            None if situation is None else (situation, self.backoff_floor, self.backoff)
        )

    def _retreat(self, hum: ArmMotion, rob: Body, blocked: bool) -> Trajectory:
        """The retreat path from where the human stands (and its floor, ``backoff_floor``)."""
        # A retreat ends where the robot may resume: rest poses not clear of the robot by the
        # release clearance are no use (the robot would stay stopped by a resting human).
        goals = self.motion.clear_goals(
            hum, rob, self.motion.rest_goals(hum), self.motion.release_m
        )
        # The path keeps at least the floor: no margin, relaxed for the start.
        path, self.backoff_floor = self.motion.path_around(hum, rob, goals, 0.0)
        if path is not None:
            home = Trajectory(path, hum.speed)
            # The planner checks a path at samples, the step rule every step: a path home that
            # grazes the robot between samples may be one the human cannot follow. Against a
            # stopped robot, planning again would give that path again, forever.
            first = home.at(self.config.control_step_s)
            if self._may_retreat(hum, rob, first, rob.clearance_to(hum.arm, hum.q)):
                return home
        # No way home around the robot that the human can take: step away from the robot,
        # until its monitor would let it resume; while the robot has no path past the human
        # (a blocked query), as far as stepping away helps: it would wait as long as the
        # human stands in its way.
        clear = math.inf if blocked else self.motion.release_m
        return Trajectory(escape_path(hum, rob, clear), hum.speed)

    def _back_off_step(self, hum: ArmMotion, rob: Body, dt: float, now: float) -> None:
        cl = rob.clearance_to(hum.arm, hum.q)
        if cl > self.motion.release_m and now >= hum.retry_at:
            self.backoff = None
            if self.phases.retry(hum, rob, now):
                return
            self._start_back_off(hum, rob, now)
            return
        finished = self.backoff_clock >= self.backoff.duration - 1e-9
        nxt = self.backoff.at(self.backoff_clock + dt)
        if not finished and self._may_retreat(hum, rob, nxt, cl):
            self.backoff_clock += dt
            hum.q = nxt
        elif now >= hum.retry_at:  # stuck on, or at the end of, the retreat path: plan anew
            self._start_back_off(hum, rob, now)

    def _may_retreat(self, hum: ArmMotion, rob: Body, nxt, before: float) -> bool:
        """The retreat's step rule: not into contact (in contact, which only a robot put onto
        the human causes, only a step out of it; ``before``: the clearance now [m]), and no
        closer than the retreat path was planned to keep, else the no-contact rule
        (:meth:`_no_contact`, on the same two clearances)."""
        after = rob.clearance_to(hum.arm, nxt)
        return (after > 0.0 or after > before) and (
            after >= self.backoff_floor - 1e-6 or self._no_contact(after, before)
        )

    def _may_step(self, hum: ArmMotion, rob: Body, nxt) -> bool:
        """The no-contact rule (:meth:`_no_contact`) for a step to ``nxt`` [rad]."""
        after = rob.clearance_to(hum.arm, nxt)
        if after > self.config.contact_margin_m:
            return True
        return self._no_contact(after, rob.clearance_to(hum.arm, hum.q))

    def _no_contact(self, after: float, before: float) -> bool:
        """The no-contact rule: a step is allowed if it keeps the human farther than the
        contact margin from the robot, or does not bring it closer than it already is (and
        not into contact; in contact, which only a robot moving onto the human causes, only
        a step out of it). ``before``, ``after``: the clearances [m] before and after it."""
        if after > self.config.contact_margin_m:
            return True
        return (after > 0.0 or after > before) and after >= before - 1e-4


# [m] the least clearance at which a standing human's retry may be leapt over: far beyond the
# 1e-9 m within which a retreat's margin would be relaxed (:meth:`BackOffHuman.retry_query`).
_CLEAR_M = 1e-6

ESCAPE_STEP_RAD = 0.05  # [rad] joint-space length of one escape step
ESCAPE_STEPS = 40


def escape_path(hum: ArmMotion, rob: Body, clear_m: float) -> np.ndarray:
    """A joint path (k, 2) [rad] from the human's configuration that increases its clearance
    from the (frozen) robot monotonically, by steps of :data:`ESCAPE_STEP_RAD` along the
    numerical gradient of the clearance, within the joint limits, until the clearance exceeds
    ``clear_m`` [m] (or no step helps). Deterministic."""
    lim = hum.arm.limits
    q = np.array(hum.q, dtype=float)
    path = [q.copy()]
    here = rob.clearance_to(hum.arm, q)
    h = 1e-4
    for _ in range(ESCAPE_STEPS):
        if here > clear_m:
            break
        grad = np.array(
            [
                rob.clearance_to(hum.arm, q + e) - rob.clearance_to(hum.arm, q - e)
                for e in (np.array([h, 0.0]), np.array([0.0, h]))
            ]
        )
        norm = float(np.hypot(*grad))
        if norm == 0.0:
            break
        nxt = np.clip(q + ESCAPE_STEP_RAD * grad / norm, lim[:, 0], lim[:, 1])
        there = rob.clearance_to(hum.arm, nxt)
        if there <= here:
            break
        q, here = nxt, there
        path.append(q.copy())
    if len(path) == 1:
        path.append(q.copy())
    return np.array(path)
