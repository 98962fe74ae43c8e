"""Event-to-event time advance: the control steps in which nothing can happen, found at once.

Between events both arms only *coast* (:class:`~sharedtable.sim.motion.Coast`): each stands
still, dwells (its phase clock advances) or follows its planned trajectory, the safety model
keeps its command and only lowers its minima (clearance, margin), and nothing is planned. An
*event* is whatever else a control step may do: a phase ends (but an arm's path running into
the dwell after it, reach -> grasp or carry -> release, where nothing is planned or released:
the coast's ``then_dwell_s``), a blocked query is retried (but
the robot's retry of a query known to fail again, or found in the leap to have no path by the
planner's answers without a search, :func:`leap_chained`, which is only counted and
rescheduled), the
episode hits its time limit, the model stops or resumes the robot or a contact begins or ends,
or a human motion model's own rule for its steps fails (:meth:`HumanMotionModel.coast`). The
clearances in which the model is quiet are its own (:meth:`SafetyModel.quiet_band`); a model
without a quiet band (``ssm``, which observes speeds) has every step executed.

:func:`ordinary_steps` runs ahead over the coming control steps with only this arithmetic and
returns how many of them, from now, are ordinary, with the state after them; the world jumps
there and executes the next step one by one (:meth:`~sharedtable.sim.world.World.control_step`,
the reference semantics). The jump gives bit for bit what stepping would (tested): time and
clocks are added one step at a time, the arms stand where the same
:meth:`~sharedtable.sim.trajectory.Trajectory.at` of the same clock puts them, and every
decision is taken on the same floats.

Most steps need no clearance at all. No point of an arm moves farther than
``(l1 + l2)|dq1| + l2|dq2|`` for a joint change ``dq``, so along a trajectory at most its
:meth:`~sharedtable.sim.trajectory.Trajectory.rate_bound` times the control step (with a
relative margin of 1e-6 for round-off) per step, and from a step whose clearance is known
exactly (computed in the run, or measured by the control step just executed) the next ``k``
steps' clearances lie within ``k`` times the two arms' reaches of it. They are skipped while
that keeps them strictly inside the quiet interval and no lower than the smallest clearance
seen so far (so the monitor's minimum is unchanged), with :data:`SLACK_M` to spare for
round-off; otherwise the step's clearance is computed exactly
(:func:`~sharedtable.geometry.arm_clearance`'s floats, by
:func:`sharedtable.kernels.arm_distance`).
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np

from sharedtable import kernels
from sharedtable.geometry import ArmGeometry
from sharedtable.sim.motion import ArmMotion, Coast
from sharedtable.sim.planning import quick
from sharedtable.sim.trajectory import Trajectory

HORIZON_STEPS = 4096  # control steps run ahead at most by one leap
SLACK_M = 1e-9  # [m] margin of the skipping bound over round-off in positions and distances
_END_S = 1e-9  # [s] the phase machine's tolerance on a phase's end
_NO_PATH = Trajectory(np.zeros((2, 2)), 1.0)  # stands in for an arm without a path (unused)


class Leap(NamedTuple):
    """The outcome of a run of ordinary control steps."""

    steps: int  # how many control steps
    time_s: float  # [s] world time after them
    robot_clock_s: float  # [s] the robot's phase clock after them
    human_clock_s: float  # [s] the human's
    robot_q: tuple[float, float]  # [rad] the robot's configuration after them
    human_q: tuple[float, float]  # [rad] the human's
    min_clearance_m: float  # [m] the smallest clearance the monitor observed in them
    robot_retries: int = 0  # the robot's planning retries in them that failed at once
    robot_retry_at_s: float = math.inf  # [s] the robot's next retry time after them
    robot_path_ended: bool = False  # the robot's path ended in them, into its next dwell
    human_path_ended: bool = False  # the human's likewise
    human_retries: int = 0  # the standing human's retries in them that found no path
    human_retry_at_s: float = math.inf  # [s] its next retry time after them


def ordinary_steps(
    rob: ArmMotion,
    rc: Coast,
    hum: ArmMotion,
    hc: Coast,
    band: tuple[float, float],
    min_seen_m: float,
    time_s: float,
    dt: float,
    max_time_s: float,
    last: tuple[float, tuple[float, float], tuple[float, float]] | None = None,
    retry_wait_s: float = 0.0,
    robot_then_dwell_s: float | None = None,
    human_then_dwell_s: float | None = None,
    robot_query: tuple | None = None,
    human_query: tuple[tuple, float] | None = None,
    query_wait_s: float = 0.0,
) -> Leap | None:
    """How many of the coming control steps are ordinary, and the state after them.

    In control step ``k`` (from 1) the human moves first, the monitor then observes the
    clearance between the robot as it stood and the human as it now stands, and the robot,
    unless halted, moves last.

    Args:
        rob: the robot; ``rc`` its coast (:data:`~sharedtable.sim.motion.STILL` while the
            monitor holds it).
        hum: the human; ``hc`` its coast.
        band: the safety model's quiet interval (:meth:`SafetyModel.quiet_band
            <sharedtable.safety.SafetyModel.quiet_band>`) [m].
        min_seen_m: the floor a skipped step's clearance must not go below so that the
            model's minima stay exact (:attr:`SafetyModel.quiet_floor_m`: for ``stop``, the
            least clearance seen, or while running the turn's least running clearance) [m].
        time_s: world time now [s].
        dt: the control step [s].
        max_time_s: the episode's time limit [s].
        last: the clearance [m] the monitor observed in the control step just executed, with
            the robot's and the human's configurations [rad] it was measured at; None if
            unknown. A bound from it may settle the first steps.
        retry_wait_s: > 0 when the robot's coast's ``until_time_s`` is a planning retry
            that fails at once (:meth:`PhaseMachine.retry_fails
            <sharedtable.sim.motion.PhaseMachine.retry_fails>`): its steps are ordinary, each
            rescheduling the retry this much later [s] from its own start; 0: a retry is an
            event.
        robot_then_dwell_s: the dwell [s] of the phase the robot's path runs into at its end
            when that end neither plans nor releases (:meth:`PhaseMachine.then_dwell_s
            <sharedtable.sim.motion.PhaseMachine.then_dwell_s>`): ordinary, the robot then
            standing at the path's last point with its clock from 0; None: an event.
        human_then_dwell_s: the same for the human's path (its coast's ``then_dwell_s``).
        robot_query: for a blocked robot (standing, its coast's ``until_time_s`` a planning
            retry) whose retries may not fail at once, its query with the human's
            configuration left open (:meth:`MotionPlanner.retry_query
            <sharedtable.sim.motion.MotionPlanner.retry_query>`): a retry step whose query
            has no answer without a search (:data:`~sharedtable.sim.planning.quick.NO_GOAL`,
            asked with the human where it stands after its move in that step) is ordinary,
            rescheduling the retry ``query_wait_s`` later [s]; any other retry is an event.
            None: every such retry is an event.
        human_query: for a human standing until its coast's ``until_time_s``, a retry (the
            human model's ``retry_query``): its query with the robot's configuration left
            open, and a clearance [m]. A retry step at which the human is clear of the robot
            (as it stands at the step's start) by more than that and whose query has no
            answer without a search is ordinary: the human stands on, its retry rescheduled
            ``query_wait_s`` later (the model's ``retried``). None: an event.

    Returns:
        None when the very next step is an event, else the :class:`Leap`.
    """
    lo = max(band[0], rc.above_clearance_m, hc.above_clearance_m)
    until = min(max_time_s, hc.until_time_s)  # and the robot's: ``rc.until_time_s``
    r_end = rc.end_s - _END_S if rc.advances else math.inf
    h_end = hc.end_s - _END_S if hc.advances else math.inf
    r_dt = dt if rc.advances else 0.0
    h_dt = dt if hc.advances else 0.0
    rtraj, htraj = rc.traj, hc.traj
    rarm, harm = rob.arm, hum.arm
    # Per step the clearance changes by at most the moving arms' reaches, plus ``spare``: how
    # far the arms stood from where ``known`` was measured beyond that, and round-off. An arm
    # off its trajectory's point at its clock is covered too (the bound does not assume it is
    # on). All of it in one kernel (:func:`sharedtable.kernels.leap_ahead`), with the run.
    if last is None:
        known, (rq_then, hq_then) = math.nan, (rob.q, hum.q)
    else:
        known, rq_then, hq_then = last
    then = math.nan if robot_then_dwell_s is None else robot_then_dwell_s - _END_S
    h_then = math.nan if human_then_dwell_s is None else human_then_dwell_s - _END_S
    args = (
        rarm.kernel_args, (rtraj or _NO_PATH).kernel_path(), rtraj is not None, rc.clock_s,
        r_dt, r_end, rob.q[0], rob.q[1],
        harm.kernel_args, (htraj or _NO_PATH).kernel_path(), htraj is not None, hc.clock_s,
        h_dt, h_end, hum.q[0], hum.q[1],
        (rarm.radius, harm.radius), (lo, band[1]), time_s, dt, until, HORIZON_STEPS, SLACK_M,
        last is not None, known, rq_then[0], rq_then[1], hq_then[0], hq_then[1], min_seen_m,
        rc.until_time_s, retry_wait_s, then, h_then,
    )  # fmt: skip
    h_retries, h_retry_at = 0, math.inf
    if robot_query is None and human_query is None:
        out = kernels.leap_ahead(*args)
    else:
        r_query = _no_query() if robot_query is None else robot_query
        h_query, h_clear = (_no_query(), math.inf) if human_query is None else human_query
        out = leap_chained(
            *args, max_time_s, robot_query is not None, r_query, human_query is not None,
            h_query, hc.until_time_s, h_clear, query_wait_s,
        )  # fmt: skip
        out, h_retries, h_retry_at = out[:13], out[13], out[14]
    steps, t, rclock, hclock, low, rq1, rq2, hq1, hq2, retries, retry_at, ended, h_ended = out
    if steps == 0:
        return None
    rq = (rq1, rq2) if rtraj else rob.q
    hq = (hq1, hq2) if htraj else hum.q
    return Leap(
        steps,
        t,
        rclock,
        hclock,
        rq,
        hq,
        low,
        retries,
        retry_at,
        ended,
        h_ended,
        h_retries,
        h_retry_at,
    )


@functools.cache
def _no_query() -> tuple:
    """A query of the right types for a kernel argument that is not asked (never read; made
    on first use, not at import)."""
    arm = ArmGeometry((0.0, 0.0), 0.0, 0.5, 0.5, 0.05)
    goals = np.zeros((1, 2))
    goals.flags.writeable = False
    return quick.QuickAnswers(8, 0.02).query(arm, (0.0, 1.0), arm, 0.0, goals)


def leap_chained(rarm, rpath, r_on, rclock, r_dt, r_end, rq1, rq2, harm, hpath, h_on, hclock,
                 h_dt, h_end, hq1, hq2, radii, band, t, dt, until, horizon, slack, has_last,
                 known, rq1_then, rq2_then, hq1_then, hq2_then, min_seen, r_until, r_wait,
                 r_then, h_then, max_time, r_ask, r_query, h_ask, h_query, h_until, h_clear,
                 wait):  # fmt: skip
    """:func:`sharedtable.kernels.leap_ahead` (its arguments first) that also runs over the
    retries the planner's answers without a search find no path for: a blocked robot's
    (``r_ask``: its ``r_query``, the human's configuration left open) and a standing human's
    (``h_ask``: its ``h_query``, the robot's left open, at ``h_until`` [s], when clear of the
    robot by more than ``h_clear`` [m]); ``max_time`` [s] the episode's limit, ``wait`` [s]
    between retries (:func:`ordinary_steps`, ``robot_query`` and ``human_query``).

    Runs of ordinary steps up to each retry step; a retry step whose retries find no path is
    then one ordinary step (the human moves first, the robot's query sees it where it
    stands after that), and the run goes on. The runs are consecutive leaps, which give
    what stepping gives: each starts with the monitor's floor lowered by the clearances
    seen before it, as :meth:`~sharedtable.safety.SafetyModel.update_quiet` lowers it
    between two leaps, and computes its first clearance exactly.

    Returns what :func:`~sharedtable.kernels.leap_ahead` returns, then the human's retries
    passed and its next retry time [s].
    """
    steps = 0
    low = math.inf
    r_tries = h_tries = 0
    ended = h_ended = False
    single = r_due = h_due = False  # single: the next run is the one retry step
    r_step_wait = r_wait
    h_until_before = h_until
    while True:
        if h_ask:
            until = max_time if max_time < h_until else h_until
        run = 1 if single else horizon - steps
        out = kernels.leap_ahead(
            rarm, rpath, r_on, rclock, r_dt, r_end, rq1, rq2, harm, hpath, h_on, hclock, h_dt,
            h_end, hq1, hq2, radii, band, t, dt, until, run, slack,
            has_last, known, rq1_then, rq2_then, hq1_then, hq2_then, min_seen, r_until,
            r_step_wait, r_then, h_then,
        )  # fmt: skip
        k, t_after, rc, hc, least, x1, x2, y1, y2, tries, r_next, r_ended, h_end_now = out
        if single:
            if not k:
                h_until = h_until_before
                break  # that step is an event for another reason
            if h_due:
                h_tries += 1
        if k:
            steps += k
            t, rclock, hclock, r_until = t_after, rc, hc, r_next
            rq1, rq2, hq1, hq2 = x1, x2, y1, y2
            has_last, known = False, math.nan  # the next run computes its first exactly
            r_tries += tries
            if least < low:
                low = least
                if least < min_seen:
                    min_seen = least
            if r_ended:  # into the dwell after the robot's path (as run_ahead goes on)
                r_on, ended = False, True
                if r_then == math.inf:  # waiting: its clock stopped
                    r_dt = 0.0
                r_end, r_then = r_then, math.nan
            if h_end_now:  # likewise the human
                h_on, h_ended = False, True
                if h_then == math.inf:
                    h_dt = 0.0
                h_end, h_then = h_then, math.nan
        if single:
            single, r_step_wait = False, r_wait
            if not (steps < horizon and t < max_time):
                break
            continue
        if not (steps < horizon and t < max_time):
            break  # the horizon or the time limit
        r_due = r_ask and t >= r_until
        h_due = h_ask and t >= h_until
        if not (r_due or h_due):
            break  # an event before any retry
        # The human moves first: a standing human's retry, else its coast's step.
        o1, o2 = hq1, hq2
        if h_due:
            d = kernels.arm_distance(
                rarm[0], rarm[1], rarm[2], rarm[3], rarm[4], rq1, rq2,
                harm[0], harm[1], harm[2], harm[3], harm[4], hq1, hq2,
            )  # fmt: skip
            if not d - radii[0] - radii[1] > h_clear:
                break  # not clear: the human backs off another way
            if quick.answer(h_query, rq1, rq2)[0] != quick.NO_GOAL:
                break  # the retry plans (or searches): an event
        elif h_on:
            hnext = hclock + h_dt
            if hnext >= h_end:
                break  # its path ends in that step: an event here
            o1, o2 = kernels.path_at(hpath[0], hpath[1], hpath[2], hnext)
        if r_due and quick.answer(r_query, o1, o2)[0] != quick.NO_GOAL:
            break  # the robot's retry plans (or searches): an event
        single = True
        if r_due:
            r_step_wait = wait
        if h_due:
            h_until_before, h_until = h_until, t + wait
            until = max_time if max_time < h_until else h_until
    return (steps, t, rclock, hclock, low, rq1, rq2, hq1, hq2, r_tries, r_until, ended, h_ended,
            h_tries, h_until)  # fmt: skip


kernels.register(globals(), ("leap_chained",))
