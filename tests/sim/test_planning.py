import numpy as np
import pytest

from sharedtable.board import Cell, Owner
from sharedtable.sim.config import SimConfig
from sharedtable.sim.planning import ArmObstacleChecker, densify, make_planner


def queries(layout, n, seed):
    """Seeded blocked queries of the simulator's kind: robot reaches while the human reaches."""
    g = layout.geometry
    rob, hum = g.arm(Owner.ROBOT), g.arm(Owner.HUMAN)
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        cr, ch, c0 = (Cell(int(rng.integers(g.rows)), int(rng.integers(g.cols))) for _ in range(3))
        qh = hum.choose_ik(g.cell_xy(ch))
        chk = ArmObstacleChecker(rob, hum, qh, 0.02)
        start = rob.choose_ik(g.cell_xy(c0))
        goal = rob.choose_ik(g.cell_xy(cr))
        if not (chk.valid(*start) and chk.valid(*goal)):
            continue
        if chk.segment_valid(start, goal, 0.02):
            continue  # only queries that need planning
        out.append((start, goal, chk))
    return out


@pytest.fixture(scope="module")
def blocked(layouts):
    return queries(layouts["hard"], 6, seed=7)


def test_paths_are_collision_free_when_checked_densely(blocked):
    cfg = SimConfig()
    for name in ("exact", "ompl-rrtconnect"):
        planner = make_planner(name, cfg)
        for k, (s, g, chk) in enumerate(blocked):
            res = planner.plan(s, g, chk, np.random.default_rng(k))
            if res.ok:
                dense = densify(res.path, 0.005)
                assert np.all(chk.valid_many(dense)), name
                assert np.allclose(res.path[0], s) and np.allclose(res.path[-1], g)
                assert not res.path.flags.writeable, name  # every backend's path is read-only


def test_exact_cost_within_2_percent_of_rrtstar(blocked):
    cfg = SimConfig()
    exact = make_planner("exact", cfg)
    rrt = make_planner("ompl-rrtstar", cfg)
    compared = 0
    for k, (s, g, chk) in enumerate(blocked):
        e = exact.plan(s, g, chk, None)
        r = rrt.plan(s, g, chk, np.random.default_rng(k))
        if r.ok:
            assert e.ok
            assert e.cost <= 1.02 * r.cost, (k, e.cost, r.cost)
            compared += 1
    assert compared >= 3


def test_goal_blocked_reported(layouts):
    g = layouts["hard"].geometry
    rob, hum = g.arm(Owner.ROBOT), g.arm(Owner.HUMAN)
    qh = hum.choose_ik(g.cell_xy(Cell.parse("D8")))
    chk = ArmObstacleChecker(rob, hum, qh, 0.02)
    goal = rob.choose_ik(g.cell_xy(Cell.parse("D8")))
    res = make_planner("exact", SimConfig()).plan(g.rest_configuration(Owner.ROBOT), goal, chk)
    assert res.status == "goal-blocked" and not res.ok


def test_ompl_is_seeded(blocked):
    rrt = make_planner("ompl-rrtstar", SimConfig())
    solved = 0
    for k, (s, g, chk) in enumerate(blocked):
        a = rrt.plan(s, g, chk, np.random.default_rng(k))
        b = rrt.plan(s, g, chk, np.random.default_rng(k))
        assert a.status == b.status
        if a.ok:
            solved += 1
            assert np.array_equal(a.path, b.path)
    assert solved >= 3


def test_unknown_planner():
    from sharedtable.errors import SharedTableError

    with pytest.raises(SharedTableError, match="unknown planner"):
        make_planner("astar", SimConfig())


def test_safe_stepping_segment_check_agrees_with_fine_sampling(layouts):
    """The Lipschitz safe-stepping check accepts a segment only if a 10x finer dense check
    finds no point deeper than one resolution step of arm motion into the margin."""
    g = layouts["hard"].geometry
    rob, hum = g.arm(Owner.ROBOT), g.arm(Owner.HUMAN)
    rng = np.random.default_rng(2)
    step = 0.02
    lip = rob.link1 + 2 * rob.link2  # [m/rad] bound on point motion per unit max-norm step
    agree = 0
    for _ in range(150):
        qh = hum.choose_ik(g.cell_xy(Cell(int(rng.integers(g.rows)), int(rng.integers(g.cols)))))
        chk = ArmObstacleChecker(rob, hum, qh, 0.02)
        lim = rob.limits
        a, b = (lim[:, 0] + rng.random(2) * (lim[:, 1] - lim[:, 0]) for _ in range(2))
        fast = chk.segment_valid(a, b, step)
        fine = densify(np.stack([a, b]), step / 10)
        slack = chk.clearance(fine) - chk.margin
        if fast:
            assert slack.min() >= -lip * step
        agree += fast == bool(np.all(slack >= 0))
    assert agree >= 140


def test_corner_cutting_shortens_and_stays_clear(layouts):
    """The opt-in refinement never lengthens a path, keeps its ends, and its cuts are clear
    everywhere (checked 20x finer than the planner's resolution)."""
    from sharedtable.sim.planning.exact import ExactGridPlanner

    plain, refined = ExactGridPlanner(), ExactGridPlanner(refine_rounds=2)
    cut = 0
    for s, g, chk in queries(layouts["hard"], 12, seed=23):
        a, b = plain.plan(s, g, chk), refined.plan(s, g, chk)
        assert a.status == b.status
        if not a.ok:
            continue
        assert b.cost <= a.cost + 1e-12
        assert np.array_equal(b.path[0], s) and np.array_equal(b.path[-1], g)
        new = [p for p in b.path if not any(np.array_equal(p, q) for q in a.path)]
        if new:  # every cut segment (between new vertices) is clear at 1 mrad
            cut += 1
            on_cut = [
                np.stack([p, q])
                for p, q in zip(b.path[:-1], b.path[1:], strict=True)
                if not any(np.array_equal(p, v) for v in a.path)
                or not any(np.array_equal(q, v) for v in a.path)
            ]
            assert all(np.all(chk.valid_many(densify(seg, 0.001))) for seg in on_cut)
    assert cut >= 2


def test_every_checker_implements_the_state_checker_protocol(layouts):
    import numpy as np

    from sharedtable.board import Owner
    from sharedtable.sim.planning.collision import AllOf, ArmObstacleChecker, StateChecker

    g = layouts["hard"].geometry
    rob, hum = g.arm(Owner.ROBOT), g.arm(Owner.HUMAN)
    one = ArmObstacleChecker(rob, hum, g.rest_configuration(Owner.HUMAN), 0.02)
    both = AllOf([one, ArmObstacleChecker(rob, hum, np.array([0.3, 1.0]), 0.09)])
    for checker in (one, both, one.relaxed_for(g.rest_configuration(Owner.ROBOT))):
        assert isinstance(checker, StateChecker)
        q = g.rest_configuration(Owner.ROBOT)
        assert checker.valid(*q) == bool(checker.valid_many(q[None])[0])
