"""The event-to-event time advance gives, bit for bit, what stepping every control step gives.

``World.step`` jumps over the control steps in which nothing can happen (``sim/leap.py``);
``World(fast_forward=False)`` executes every step one by one (the reference semantics). Whole
seeded episodes are compared float for float, and :func:`ordinary_steps` itself against a
brute-force run of its rules on random trajectories and thresholds.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

from sharedtable.board import Cell, Owner
from sharedtable.geometry import arm_clearance
from sharedtable.layout import load_layout
from sharedtable.sim.config import SimConfig
from sharedtable.sim.human_motion import BackOffHuman
from sharedtable.sim.leap import ordinary_steps
from sharedtable.sim.motion import STILL, ArmMotion, Coast, MotionPlanner, PhaseMachine
from sharedtable.sim.safety import SafetyMonitor
from sharedtable.sim.trajectory import Trajectory
from sharedtable.sim.world import World, simulate_episode


def snapshot(world: World, episode) -> dict:
    """Everything an episode leaves behind, floats as they are."""
    metrics = {k: v for k, v in episode.metrics.as_dict().items() if k != "planning_time_s"}
    mon = world.monitor
    return {
        "metrics": metrics,
        "turns": [t.to_dict(True) for t in episode.turns],
        "state": world.state.to_dict(),
        "time_s": world.time_s,
        "arms": [(a.q, a.clock, a.phase, a.held_block, a.speed) for a in world.agents.values()],
        "monitor": (mon.state, mon.stops, mon.collisions, mon.min_clearance),
        "replans": world.motion.replans,
        "failed": world.failed,
    }


def both(layout, robot, human, seed=0, config=None, planner="exact"):
    """Snapshots of the reference (every step) and of the fast path."""
    return [
        snapshot(*simulate_episode(layout, robot, human, planner, seed, config, fast_forward=ff))
        for ff in (False, True)
    ]


@pytest.mark.parametrize("name", ["fig2", "easy", "hard"])
@pytest.mark.parametrize("robot", ["task-oriented", "supportive"])
@pytest.mark.parametrize("human", ["closest", "stochastic"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_fast_path_equals_every_step(layouts, name, robot, human, seed):
    ref, fast = both(layouts[name], robot, human, seed)
    assert fast == ref


@pytest.mark.parametrize("name", ["random-2-0", "random-2-3", "random-2-7", "random-2-11"])
@pytest.mark.parametrize("robot", ["task-oriented", "supportive"])
def test_fast_path_equals_every_step_on_random_layouts(name, robot):
    ref, fast = both(load_layout(name), robot, "stochastic", seed=1)
    assert fast == ref


@pytest.mark.parametrize(
    "overrides",
    [
        {"max_episode_s": 4.0},  # the time limit strikes mid-turn
        {"robot_plans_clear_of_stop": True},
        {"retract_when_waiting": False},
        {"stop_distance_m": 0.12, "resume_distance_m": 0.2},  # many stops
        {"stop_distance_m": 0.0, "resume_distance_m": 0.0},  # never stops
        {"control_step_s": 0.013, "replan_wait_s": 0.07},
    ],
)
def test_fast_path_equals_every_step_under_other_settings(layouts, overrides):
    cfg = SimConfig().with_overrides(**overrides)
    for robot in ("task-oriented", "supportive"):
        ref, fast = both(layouts["hard"], robot, "stochastic", seed=4, config=cfg)
        assert fast == ref, robot


@pytest.mark.parametrize("planner", ["ompl-rrtconnect"])
def test_fast_path_equals_every_step_with_ompl(layouts, planner):
    ref, fast = both(layouts["easy"], "supportive", "closest", planner=planner)
    assert fast == ref


@pytest.mark.parametrize("robot", ["task-oriented", "supportive"])
def test_a_blocked_query_asked_again_unchanged_is_not_planned_again(layouts, robot, monkeypatch):
    """With the deterministic planner, a blocked query retried with both arms standing where
    they stood fails at once (``PhaseMachine.retry``), and a backing-off human's retreat from
    where it stood is the one planned then: the same episodes, replans counted alike, with
    fewer planning queries (every query asked in Python: the leap's own retry queries, which
    compiled kernels ask, are switched off)."""
    plan, init = MotionPlanner.path_around, PhaseMachine.__init__
    calls = []

    def counted(self, ag, *args):
        calls.append(ag.q)
        return plan(self, ag, *args)

    monkeypatch.setattr(MotionPlanner, "path_around", counted)
    monkeypatch.setattr(MotionPlanner, "retry_query", lambda self, ag, other: None)
    monkeypatch.setattr(BackOffHuman, "retry_query", lambda self, hum, rob: None)
    runs, asked = {}, {}
    for same in (False, True):

        def forced(self, motion, config, rng=None, same_answers=False, same=same):
            init(self, motion, config, rng, same)

        monkeypatch.setattr(PhaseMachine, "__init__", forced)
        calls.clear()
        runs[same] = [
            snapshot(*simulate_episode(layouts["hard"], robot, "stochastic", seed=seed))
            for seed in range(4)
        ]
        asked[same] = len(calls)
    assert runs[True] == runs[False]
    assert asked[True] < asked[False]


def test_the_step_log_keeps_every_step(layouts):
    """With ``log_steps`` every step is executed and logged, with the same result."""
    lay = layouts["hard"]
    logged, ep = simulate_episode(lay, "task-oriented", "stochastic", seed=2, log_steps=True)
    assert len(logged.steps) == round(logged.time_s / logged.config.control_step_s)
    ref = snapshot(*simulate_episode(lay, "task-oriented", "stochastic", seed=2))
    assert snapshot(logged, ep) == ref


def test_a_turn_step_by_step_is_the_reference(layouts):
    """The live loop's calls (``begin_turn``, ``control_step``, ``end_turn``) are the
    reference: driving them by hand gives the fast path's outcomes."""
    from sharedtable.conflicts import ConflictModel
    from sharedtable.kernel.episode import choose_actions
    from sharedtable.policies import make_human_policy, make_robot_policy

    lay = layouts["hard"]
    model = ConflictModel.for_layout(lay)
    outcomes = []
    for fast in (False, True):
        robot, human = make_robot_policy("supportive", model), make_human_policy("closest", model)
        world = World(lay, seed=3, human_timing=human.timing)
        state = world.reset(3)
        robot.reset(state)
        human.reset(state)
        rng = np.random.default_rng(3)
        got = []
        while not state.done() and len(got) < 30:
            ra, ha = choose_actions(state, robot, human, rng)
            if fast:
                out = world.step(ra, ha)
            else:
                world.begin_turn(ra, ha)
                while not world.turn_over:
                    world.control_step()
                out = world.end_turn()
            got.append(out.to_dict(True))
            state = world.observe()
        outcomes.append(got)
    assert outcomes[0] == outcomes[1]


# ------------------------------------------------------------- ordinary_steps on its own
GEOMETRY = load_layout("hard").geometry
ROBOT, HUMAN = GEOMETRY.arm(Owner.ROBOT), GEOMETRY.arm(Owner.HUMAN)


def arm_motion(owner, arm, q) -> ArmMotion:
    return ArmMotion(owner, arm, 2.0, q, q)


def brute_force(
    rob,
    rc: Coast,
    hum,
    hc: Coast,
    band,
    min_seen,
    t,
    dt,
    max_t,
    horizon,
    wait=0.0,
    then=None,
    h_then=None,
):
    """The rules of :func:`ordinary_steps`, one step at a time, every clearance computed (with
    ``wait`` > 0 the robot's retries fail at once, each rescheduled ``wait`` later; with a
    dwell ``then`` [s] its path's end runs into that dwell, at the path's last point (inf: it
    waits there, its clock stopped), and ``h_then`` likewise the human's, which moves before
    the clearance is measured)."""
    lo = max(band[0], rc.above_clearance_m, hc.above_clearance_m)
    until = (
        min(max_t, hc.until_time_s) if wait > 0 else min(max_t, rc.until_time_s, hc.until_time_s)
    )
    rclock, hclock, rq, low, steps = rc.clock_s, hc.clock_s, rob.q, math.inf, 0
    retry_at, retries, r_traj, r_end, ended = rc.until_time_s, 0, rc.traj, rc.end_s, False
    h_traj, h_end, h_ended, hq = hc.traj, hc.end_s, False, hum.q
    r_adv, h_adv = rc.advances, hc.advances
    while steps < horizon and t < until:
        retry = t >= retry_at
        hn = hclock + dt if h_adv else hclock
        rn = rclock + dt if r_adv else rclock
        ends = r_adv and rn >= r_end - 1e-9
        h_ends = h_adv and hn >= h_end - 1e-9
        if (h_ends and (h_then is None or not h_traj)) or (ends and (then is None or not r_traj)):
            break
        hq_next = hq
        if h_traj:
            hq_next = h_traj.at(h_traj.duration) if h_ends else h_traj.at(hn)
        c = arm_clearance(ROBOT, rq, HUMAN, hq_next)
        if not lo < c < band[1]:
            break
        low = min(low, c)
        if retry:
            retries, retry_at = retries + 1, t + wait
        if ends:  # at its path's last point, dwelling with its clock from 0, or waiting
            rq, r_traj, r_end, then, ended = r_traj.at(r_traj.duration), None, then, None, True
            r_adv, rn = (False, rn) if r_end == math.inf else (True, 0.0)
        if h_ends:  # likewise the human
            h_traj, h_end, h_then, h_ended = None, h_then, None, True
            h_adv, hn = (False, hn) if h_end == math.inf else (True, 0.0)
        steps, t, hclock, rclock, hq = steps + 1, t + dt, hn, rn, hq_next
        if r_traj:
            rq = r_traj.at(rclock)
    return steps, t, rclock, hclock, low, retries, retry_at, ended, rq, h_ended, hq


START_S = 0.4  # [s] world time at the start of a scenario
CELLS = [(r, c) for r in range(GEOMETRY.rows) for c in range(GEOMETRY.cols)]


def pose(draw, arm) -> tuple[float, float]:
    """An IK pose of ``arm`` over a cell of the table."""
    from sharedtable.board import Cell

    r, c = draw(st.sampled_from(CELLS))
    return tuple(map(float, arm.choose_ik(GEOMETRY.cell_xy(Cell(r, c)))))


@st.composite
def scenarios(draw):
    """Two arms over the table, each still, dwelling, waiting for a retry or on a path
    between poses over cells (through a random waypoint or not); retry times and dwell ends
    sometimes exactly where the accumulated steps land."""
    dt = draw(st.sampled_from([0.02, 0.013]))

    def landing(start: float, tolerance: float = 0.0) -> float:
        x = start
        for _ in range(draw(st.integers(0, 40))):
            x += dt
        return x + tolerance

    qs = {}
    coasts = []
    for arm in (ROBOT, HUMAN):
        q = pose(draw, arm)
        kind = draw(st.sampled_from(["still", "dwell", "traj", "traj", "retry"]))
        if kind == "still":
            coasts.append(STILL)
        elif kind == "retry":
            exact = draw(st.booleans())
            until = landing(START_S) if exact else START_S + draw(st.floats(-0.1, 2.0))
            coasts.append(Coast(until_time_s=until))
        elif kind == "dwell":
            clock = draw(st.floats(0.0, 0.3))
            exact = draw(st.booleans())
            end = landing(clock, 1e-9) if exact else clock + draw(st.floats(-0.05, 1.5))
            coasts.append(Coast(clock, True, end))
        else:
            pts = [q, pose(draw, arm)]
            if draw(st.booleans()):
                pts.insert(1, (draw(st.floats(-2.0, 2.0)), draw(st.floats(0.2, 6.0))))
            traj = Trajectory(np.array(pts), draw(st.floats(1.0, 4.0)))
            # from its start or near its end (which a leap then often reaches)
            clock = draw(st.one_of(st.floats(0.0, 0.5), st.floats(0.9, 1.0))) * traj.duration
            above = draw(st.sampled_from([-math.inf, 0.0, 0.005, 0.05]))
            coasts.append(Coast(clock, True, traj.duration, traj, above_clearance_m=above))
            q = traj.at(clock)
        qs[arm] = q
    return qs[ROBOT], qs[HUMAN], coasts, dt, draw(st.integers(0, 2**32 - 1))


@settings(max_examples=400)
@given(scenarios())
def test_ordinary_steps_equal_the_rules_step_by_step(scenario):
    rq, hq, (rc, hc), dt, seed = scenario
    rng = np.random.default_rng(seed)
    rob, hum = arm_motion(Owner.ROBOT, ROBOT, rq), arm_motion(Owner.HUMAN, HUMAN, hq)
    t = START_S
    max_t = t + float(rng.uniform(-0.01, 3.0))
    # Thresholds where they matter: at clearances the coasting arms actually pass through.
    seen = clearances(rob, rc, hum, hc, t, dt, max_t) or [arm_clearance(ROBOT, rq, HUMAN, hq)]

    def pick() -> float:
        return float(rng.choice(seen)) + float(rng.choice([0.0, 1e-12, -1e-12, 0.01, -0.05]))

    kind = rng.integers(5)
    if kind == 0:  # the monitor's own band, in a random state
        mon = SafetyMonitor(0.08, 0.09)
        for _ in range(int(rng.integers(0, 3))):
            mon.update(pick() + float(rng.normal(0, 0.02)))
        band = mon.quiet_band()
    elif kind == 1:
        band = (pick(), math.inf)
    elif kind == 2:
        band = (-math.inf, pick())
    elif kind == 3:
        band = tuple(sorted((pick(), pick())))
    else:
        band = (min(seen) - float(rng.uniform(0.0, 0.1)), math.inf)
    min_seen = float(rng.choice([math.inf, pick(), pick(), -1.0]))
    last = None
    if rng.random() < 0.5:  # the clearance of the step before, the arms then elsewhere
        rq_then = (rq[0] + float(rng.normal(0, 0.05)), rq[1] + float(rng.normal(0, 0.05)))
        hq_then = hq
        if rng.random() < 0.3:
            hq_then = (hq[0] + float(rng.normal(0, 0.05)), hq[1] + float(rng.normal(0, 0.05)))
        last = (arm_clearance(ROBOT, rq_then, HUMAN, hq_then), rq_then, hq_then)
    # Sometimes the robot's retries (a retry coast) fail at once: ordinary steps, counted.
    wait = float(rng.choice([0.0, 0.1, 0.07])) if rc.until_time_s < math.inf else 0.0
    # Sometimes either arm's path runs into a dwell at its end: ordinary too.
    then = [None, 0.2, 0.013][int(rng.integers(3))] if rc.traj else None
    h_then = [None, 0.2, 0.013][int(rng.integers(3))] if hc.traj else None
    got = ordinary_steps(rob, rc, hum, hc, band, min_seen, t, dt, max_t, last, wait, then, h_then)
    steps, t_end, rclock, hclock, low, retries, retry_at, ended, rq_end, h_ended, hq_end = (
        brute_force(rob, rc, hum, hc, band, min_seen, t, dt, max_t, 4096, wait, then, h_then)
    )
    event(f"paths ended: robot {ended}, human {h_ended}")
    if steps == 0:
        assert got is None
        return
    assert got is not None
    assert (got.steps, got.time_s, got.robot_clock_s, got.human_clock_s) == (
        steps,
        t_end,
        rclock,
        hclock,
    )
    # the monitor's minimum comes out the same (skipped steps were no lower than it)
    assert min(min_seen, got.min_clearance_m) == min(min_seen, low)
    assert got.robot_q == rq_end
    assert got.human_q == hq_end
    assert (got.robot_retries, got.robot_retry_at_s) == (retries, retry_at)
    assert (got.robot_path_ended, got.human_path_ended) == (ended, h_ended)


def test_a_leap_runs_over_the_humans_path_end_into_its_dwell():
    """Seeded scenarios built to reach it: the human near the end of a path between poses
    over cells, the robot standing still, dwelling or on a path, a band no step leaves. The
    leap runs over the human's path end into its dwell (at the path's last point, its clock
    from 0) or into waiting there (``then_dwell_s`` inf: its clock stopped at the path's end)
    exactly as the rules step by step do, and without ``then_dwell_s`` it stops there."""
    rng = np.random.default_rng(38)
    ended, waited = 0, 0
    for k in range(200):
        dt = (0.02, 0.013)[k % 2]
        cells = [CELLS[int(i)] for i in rng.integers(len(CELLS), size=4)]
        ik = [
            arm.choose_ik(GEOMETRY.cell_xy(Cell(*c)))
            for arm, c in zip((ROBOT, ROBOT, HUMAN, HUMAN), cells, strict=True)
        ]
        htraj = Trajectory(np.array(ik[2:]), float(rng.uniform(1.0, 4.0)))
        hc = Coast(float(rng.uniform(0.8, 1.0)) * htraj.duration, True, htraj.duration, htraj)
        hq = htraj.at(hc.clock_s)
        rq = tuple(map(float, ik[0]))
        rc = (STILL, Coast(float(rng.uniform(0.0, 0.2)), True, 0.6))[k % 3 % 2]
        if k % 3 == 2:
            rtraj = Trajectory(np.array(ik[:2]), float(rng.uniform(1.0, 4.0)))
            rc = Coast(0.0, True, rtraj.duration, rtraj)
        rob, hum = arm_motion(Owner.ROBOT, ROBOT, rq), arm_motion(Owner.HUMAN, HUMAN, hq)
        band, h_then = (-math.inf, math.inf), (0.2, 0.013)[k % 2]
        if rc is STILL:  # the band's low end at the path end's own clearance, either side
            end_c = arm_clearance(ROBOT, rq, HUMAN, htraj.at(htraj.duration))
            band = (end_c + (1e-12, -1e-12)[k // 3 % 2], math.inf)
        for then in (h_then, math.inf, None):
            got = ordinary_steps(rob, rc, hum, hc, band, math.inf, START_S, dt, 60.0, None,
                                 0.0, None, then)  # fmt: skip
            want = brute_force(rob, rc, hum, hc, band, math.inf, START_S, dt, 60.0, 4096, 0.0,
                               None, then)  # fmt: skip
            if want[0] == 0:
                assert got is None
                continue
            assert (got.steps, got.time_s, got.robot_clock_s, got.human_clock_s) == want[:4]
            assert (got.robot_q, got.human_q, got.human_path_ended) == (want[8], want[10], want[9])
            assert got.min_clearance_m == want[4]
            ended += got.human_path_ended
            if then == math.inf and got.human_path_ended:
                waited += 1
                assert got.human_clock_s >= htraj.duration - 1e-9  # stopped at the path's end
            if then is None:
                assert not got.human_path_ended
    assert 200 < ended < 400 and 100 < waited < 200  # sharp bands stop some at the end


def clearances(rob, rc, hum, hc, t, dt, max_t) -> list[float]:
    """The clearance of each step the coasts run without thresholds."""
    out = []
    rclock, hclock, rq = rc.clock_s, hc.clock_s, rob.q
    until = min(max_t, rc.until_time_s, hc.until_time_s)
    while len(out) < 400 and t < until:
        hn = hclock + dt if hc.advances else hclock
        rn = rclock + dt if rc.advances else rclock
        if (hc.advances and hn >= hc.end_s - 1e-9) or (rc.advances and rn >= rc.end_s - 1e-9):
            break
        out.append(arm_clearance(ROBOT, rq, HUMAN, hc.traj.at(hn) if hc.traj else hum.q))
        t, hclock, rclock = t + dt, hn, rn
        if rc.traj:
            rq = rc.traj.at(rclock)
    return out


# ------------------------------------------------------------------- the pieces it uses
@given(
    st.lists(st.floats(-0.05, 0.3), max_size=6),
    st.floats(-0.05, 0.3),
)
def test_quiet_band_changes_nothing_but_the_minimum(history, c):
    mon = SafetyMonitor(0.08, 0.09)
    for x in history:
        mon.update(x)
    lo, hi = mon.quiet_band()
    before = (mon.state, mon.stops, mon.collisions, mon.quiet_band())
    if lo < c < hi:
        mon.update(c)
        assert (mon.state, mon.stops, mon.collisions, mon.quiet_band()) == before


def test_only_a_deterministic_planner_lets_a_failed_query_be_skipped(layouts):
    """An unchanged failed query fails at once only with a planner that says it is
    deterministic (``exact``); OMPL's seeded planners, and a plug-in that does not say, are
    asked again."""
    from sharedtable.sim.world import World

    class Quiet:  # a plug-in planner without the attribute
        name = "quiet"

    assert World(layouts["hard"]).phases.same_answers is True
    assert World(layouts["hard"], planner="ompl-rrtconnect").phases.same_answers is False
    world = World(layouts["hard"])
    world.planner = Quiet()
    world.reset()
    assert world.phases.same_answers is False
