"""The exact planner's answers without a search (:mod:`sharedtable.sim.planning.quick`): the
rules the planner follows, goal by goal, and the same paths and margins as the checkers' way
in seeded episodes."""

import numpy as np
import pytest

from sharedtable import kernels
from sharedtable.board import Cell, Owner
from sharedtable.sim import motion as sim_motion
from sharedtable.sim.planning import quick
from sharedtable.sim.planning.cache import clear_caches
from sharedtable.sim.planning.collision import AllOf, ArmObstacleChecker
from sharedtable.sim.planning.exact import ExactGridPlanner
from sharedtable.sim.planning.grid import config_grid
from sharedtable.sim.planning.maps import rows_apart
from sharedtable.sim.world import simulate_episode

N = 96


def _random_q(arm, rng) -> np.ndarray:
    lim = arm.limits
    return lim[:, 0] + rng.random(2) * (lim[:, 1] - lim[:, 0])


def _cell_xy(geometry, rng) -> np.ndarray:
    """[m] the centre of a random cell of the table."""
    cell = Cell(int(rng.integers(geometry.rows)), int(rng.integers(geometry.cols)))
    return geometry.cell_xy(cell)


def _expected(planner, start, goals, checker) -> tuple[int, int]:
    """The first answer by the planner's rules, goal by goal: a goal inside the obstacle is
    skipped, a free straight segment answers, a goal a wall of blocked rows separates from
    the start is skipped (no path), any other needs the search."""
    grid = config_grid(tuple(map(tuple, checker.arm.limits)), N)
    for i, goal in enumerate(goals):
        if not checker.valid(*goal):
            continue
        if checker.segment_valid(start, goal, planner.step):
            return quick.STRAIGHT, i
        near = [planner._close(q, grid, checker) for q in (start, goal)]
        if rows_apart(checker.key, N, *near):
            continue
        return quick.SEARCH, i
    return quick.NO_GOAL, -1


def test_first_answer_follows_the_planners_rules_goal_by_goal(compiled, layouts):
    """Seeded queries of both arms, with and without the keep-out of the human's rest pose,
    margins from 0 to 0.08 m, starts inside the margin among them (relaxed): the kind and goal
    of :func:`first_answer` are the rules' (:func:`_expected`, on the checkers), its margin is
    the relaxed checker's, a goal it answers before the search is answered so by the planner,
    and the kernel interpreted gives the same."""
    g = layouts["hard"].geometry
    robot, human = g.arm(Owner.ROBOT), g.arm(Owner.HUMAN)
    rest_q = tuple(map(float, g.rest_configuration(Owner.HUMAN)))
    planner = ExactGridPlanner(grid=N)
    answers = planner.quick_answers()
    rng = np.random.default_rng(29)
    kinds, relaxed = [], 0
    for k in range(300):
        margin = (0.0, 0.005, 0.02, 0.08)[k % 4]
        keep = k % 3 == 0
        arm, other = (robot, human) if keep or k % 2 else (human, robot)
        if k % 5:  # configurations over the table's cells (where the arms meet), else anywhere
            q_other = tuple(map(float, other.choose_ik(_cell_xy(g, rng))))
            start = tuple(map(float, arm.choose_ik(_cell_xy(g, rng))))
            goals = np.array(arm.ik(_cell_xy(g, rng)))
        else:
            q_other = tuple(map(float, _random_q(other, rng)))
            start = tuple(map(float, _random_q(arm, rng)))
            goals = np.array([_random_q(arm, rng) for _ in range(1 + k % 4)])
        checker = ArmObstacleChecker(arm, other, np.array(q_other), margin)
        if keep:
            checker = AllOf([checker, ArmObstacleChecker(arm, other, np.array(rest_q), 0.1)])
        checker = checker.relaxed_for(start)
        keep_q = rest_q if keep else None
        kind, first, margin_after = answers.first(
            arm, start, other, q_other, margin, goals, keep_q, 0.1
        )
        assert (kind, first) == _expected(planner, np.array(start), goals, checker)
        assert margin_after == checker.margin
        relaxed += margin_after != margin
        clear_caches()
        statuses = [planner.plan(np.array(start), goal, checker).status for goal in goals]
        answered = statuses if kind == quick.NO_GOAL else statuses[:first]
        assert set(answered) <= {"goal-blocked", "no-path"}
        if kind == quick.STRAIGHT:
            assert statuses[first] == "straight"
        if kind == quick.SEARCH:
            assert statuses[first] in {"solved", "no-path"}
        if k < 30:
            tables = quick.arm_tables(arm, N)
            keep_args = (True, *rest_q, 0.1) if keep else (False, 0.0, 0.0, 0.1)
            by_python = kernels.interpreted["first_answer"](
                arm.kernel_args, arm.radius, tables[0], *start, other.kernel_args,
                other.radius, *q_other, margin, *keep_args, goals, planner.step, *tables[1:],
            )  # fmt: skip
            assert tuple(by_python) == (kind, first, margin_after)
        kinds.append(kind)
    # every answer is tested (86 no goal, 178 straight, 36 search with this seed), and
    # relaxed starts (48)
    assert min(kinds.count(x) for x in (quick.NO_GOAL, quick.STRAIGHT, quick.SEARCH)) >= 30
    assert relaxed >= 20


def test_episodes_get_the_same_paths_and_margins_as_through_the_checkers(compiled, layouts):
    """Every query of seeded hard episodes (both robots, the stochastic human), answered once
    by :meth:`MotionPlanner.path_around` and once with the quick answers switched off: the
    same path, to the bit, or none, and the same relaxed margin."""
    original = sim_motion.MotionPlanner.path_around
    compared = []

    def both(self, ag, other, goals, margin, keep_out=False):
        got = original(self, ag, other, goals, margin, keep_out)
        answers, self.quick = self.quick, None
        try:
            want = original(self, ag, other, goals, margin, keep_out)
        finally:
            self.quick = answers
        compared.append(answers is not None)
        assert (got[0] is None) == (want[0] is None)
        if got[0] is not None:
            assert got[0].tobytes() == np.asarray(want[0], dtype=float).tobytes()
        assert got[1] == want[1]
        return got

    with pytest.MonkeyPatch.context() as m:
        m.setattr(sim_motion.MotionPlanner, "path_around", both)
        for robot in ("task-oriented", "supportive"):
            for seed in range(3):
                simulate_episode(layouts["hard"], robot, "stochastic", "exact", seed)
    assert len(compared) >= 300 and all(compared)


def test_retries_leapt_over_give_what_stepping_gives(compiled, layouts):
    """Compiled, the leap runs over a blocked robot's retries and a standing human's that the
    quick answers find no path for (:func:`~sharedtable.sim.leap.leap_chained`): seeded hard
    episodes with the stochastic human end exactly as the reference, which executes every
    control step, and retries of both arms were leapt over."""
    from sharedtable.sim import leap

    original = leap.leap_chained
    robot_tries, human_tries = [], []

    def counted(*args):
        out = original(*args)
        robot_tries.append(out[9])
        human_tries.append(out[13])
        return out

    with pytest.MonkeyPatch.context() as m:
        m.setattr(leap, "leap_chained", counted)
        for robot in ("task-oriented", "supportive"):
            for seed in range(4):
                runs = [
                    simulate_episode(
                        layouts["hard"], robot, "stochastic", "exact", seed, fast_forward=fast
                    )  # fmt: skip
                    for fast in (False, True)
                ]
                (ref_world, ref), (world, fast) = runs
                assert fast.metrics == ref.metrics
                assert [t.to_dict(True) for t in fast.turns] == [t.to_dict(True) for t in ref.turns]
                assert world.motion.replans == ref_world.motion.replans
                assert world.time_s == ref_world.time_s
                arms = [(a.q, a.clock, a.phase, a.retry_at) for a in world.agents.values()]
                assert arms == [
                    (a.q, a.clock, a.phase, a.retry_at) for a in ref_world.agents.values()
                ]
    # leapt over in the 8 episodes: 141 and 76 with these seeds
    assert sum(robot_tries) >= 100 and sum(human_tries) >= 50


def test_rest_goals_clear_of_the_robot_are_the_clearance_rules(compiled, layouts):
    """:meth:`MotionPlanner.clear_goals` (one kernel call against a planar arm) keeps the rest
    goals that :meth:`Body.clearance_to` finds clear by more than the threshold, in order:
    seeded poses of both arms, thresholds from 0 to 0.5 m, both verdicts tested."""
    g = layouts["hard"].geometry
    robot_arm, human_arm = g.arm(Owner.ROBOT), g.arm(Owner.HUMAN)
    rest = tuple(map(float, g.rest_configuration(Owner.HUMAN)))
    rng = np.random.default_rng(5)
    kept = dropped = 0
    for k in range(200):
        q_r = tuple(map(float, robot_arm.choose_ik(_cell_xy(g, rng))))
        q_h = tuple(map(float, human_arm.choose_ik(_cell_xy(g, rng))))
        rob = sim_motion.ArmMotion(Owner.ROBOT, robot_arm, 1.0, q_r, q_r)
        hum = sim_motion.ArmMotion(Owner.HUMAN, human_arm, 1.0, rest, q_h)
        goals = sim_motion.MotionPlanner.rest_goals(None, hum)
        clear = (0.0, 0.1, 0.3, 0.5)[k % 4]
        got = sim_motion.MotionPlanner.clear_goals(hum, rob, goals, clear)
        want = [q for q in goals if rob.clearance_to(human_arm, q) > clear]
        assert [q.tobytes() for q in got] == [q.tobytes() for q in want]
        kept += len(want)
        dropped += len(goals) - len(want)
    assert kept >= 100 and dropped >= 100  # 267 and 133 with this seed
