"""The exact planner's grid search (A* that stops at the goal) and its compiled kernels: the
shortest path, the documented order among equally short ones, the same answer compiled and
interpreted, and the compiled map and dense checks giving numpy's arrays."""

import math

import numpy as np
import pytest

from sharedtable import kernels
from sharedtable.board import Owner
from sharedtable.sim.planning import dense, search
from sharedtable.sim.planning.cache import clear_caches
from sharedtable.sim.planning.collision import AllOf, ArmObstacleChecker
from sharedtable.sim.planning.exact import ExactGridPlanner
from sharedtable.sim.planning.grid import config_grid
from sharedtable.sim.planning.maps import _BOUND_SLACK_M, _compute_grid_map, pose_distances
from sharedtable.sim.planning.search import move_between, move_table

PY = kernels.interpreted  # the reference functions, never compiled


def _problem(rng, n: int, density: float):
    """A random free map on an n x n grid of unit cells, banned edges, and virtual ends."""
    grid = config_grid(((0.0, n - 1.0), (0.0, n - 1.0)), n)
    free = rng.random(n * n) < density
    moves, lengths = move_table(1.0, 1.0)
    banned = np.zeros(n * n, dtype=np.int64)
    for a in rng.choice(n * n, n, replace=False):
        m = int(rng.integers(16))
        b = a + moves[0][m] * n + moves[1][m]
        if 0 <= a // n + moves[0][m] < n and 0 <= a % n + moves[1][m] < n:
            banned[a] |= 1 << m
            banned[b] |= 1 << (m ^ 1)
    ends = []
    for _ in range(2):
        k = np.sort(rng.choice(np.flatnonzero(free), 3, replace=False))
        q = grid.nodes[k[0]] + rng.uniform(-0.5, 0.5, 2)
        ends.append((k, np.linalg.norm(grid.nodes[k] - q, axis=1), q))
    return grid, free, banned, moves, lengths, ends


def _search(fn, grid, free, banned, moves, lengths, ends, seq):
    (s, sw, _), (g, gw, q) = ends
    return fn(
        grid.n, *seq(*grid.axes, free, banned), seq(*moves), seq(lengths)[0],
        *seq(s, sw, g, gw), float(q[0]), float(q[1]),
        *search.work_space(seq(free)[0], seq is _arrays),
    )  # fmt: skip


def _lists(*xs):
    return tuple(np.asarray(x).tolist() for x in xs)


def _arrays(*xs):
    return tuple(np.asarray(x) for x in xs)


def _reference_distance(grid, free, banned, moves, lengths, ends) -> float:
    """scipy's Dijkstra on the same graph, built edge by edge."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    n, nn = grid.n, grid.n * grid.n
    rows, cols, w = [], [], []
    for u in np.flatnonzero(free):
        i, j = divmod(int(u), n)
        for m in range(16):
            vi, vj = i + moves[0][m], j + moves[1][m]
            via = [(i + moves[2][m], j + moves[3][m]), (i + moves[4][m], j + moves[5][m])]
            if not (0 <= vi < n and 0 <= vj < n) or (banned[u] >> m) & 1:
                continue
            if free[vi * n + vj] and all(free[a * n + b] for a, b in via):
                rows.append(u)
                cols.append(vi * n + vj)
                w.append(lengths[m])
    (s, sw, _), (g, gw, _) = ends
    rows += [nn] * len(s) + list(g)
    cols += list(s) + [nn + 1] * len(g)
    w += list(sw) + list(gw)
    graph = csr_matrix((w, (rows, cols)), shape=(nn + 2, nn + 2))
    return float(dijkstra(graph, directed=True, indices=nn)[nn + 1])


def _cost(grid, chain, ends) -> float:
    (_, _, _), (_, _, q) = ends
    (s, sw, _) = ends[0]
    pts = grid.nodes[chain]
    first = sw[list(s).index(chain[0])]
    last = float(np.linalg.norm(pts[-1] - q))
    return first + float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1))) + last


def test_search_finds_a_shortest_path_around_banned_edges():
    rng = np.random.default_rng(30)
    found = none = 0
    for trial in range(40):
        problem = _problem(rng, 12, (0.55, 0.75, 0.95)[trial % 3])
        chain = _search(PY["grid_astar"], *problem, _lists)
        ref = _reference_distance(*problem)
        if not chain:
            assert ref == math.inf
            none += 1
            continue
        grid, free, banned, moves, lengths, ends = problem
        for a, b in zip(chain[:-1], chain[1:], strict=True):  # moves of the graph only
            m = move_between(grid.n, a, b, moves)
            assert m >= 0 and free[b] and not (banned[a] >> m) & 1
        assert math.isclose(_cost(grid, chain, ends), ref, rel_tol=1e-12)
        found += 1
    assert found > 10 and none > 0


def test_equally_short_paths_are_ordered_as_documented():
    """On a free 4 x 4 grid from node (0, 0) to node (3, 1), a knight's move then a unit
    move and a unit move then a knight's move are equally long: the search expands (2, 1)
    before (1, 0), being nearer the goal, so it takes the knight's move first."""
    grid = config_grid(((0.0, 3.0), (0.0, 3.0)), 4)
    moves, lengths = move_table(1.0, 1.0)
    free = np.ones(16, dtype=bool)
    ends = [(np.array([0]), np.array([0.0]), None), (np.array([13]), np.array([0.0]), (3, 1))]
    for seq in (_lists, _arrays):
        got = _search(PY["grid_astar"], grid, free, np.zeros(16, int), moves, lengths, ends, seq)
        assert got == [0, 9, 13]
    banned = np.zeros(16, dtype=np.int64)
    m = move_between(4, 0, 9, moves)
    banned[0] |= 1 << m
    banned[9] |= 1 << (m ^ 1)
    got = _search(PY["grid_astar"], grid, free, banned, moves, lengths, ends, _lists)
    assert got == [0, 4, 13]  # the other of the two


def test_compiled_search_gives_the_interpreted_paths(compiled):
    rng = np.random.default_rng(31)
    for trial in range(60):
        problem = _problem(rng, 16, (0.6, 0.8, 1.0)[trial % 3])  # 1.0: ties everywhere
        expected = _search(PY["grid_astar"], *problem, _lists)
        assert list(_search(search.grid_astar, *problem, _arrays)) == expected
    assert search.grid_astar is not PY["grid_astar"]


def test_searches_in_threads_reuse_no_other_threads_state(compiled):
    """The compiled search's work arrays are kept per thread (:func:`search.work_space`):
    searches run at once in four threads find the paths of one thread after another."""
    from concurrent.futures import ThreadPoolExecutor

    rng = np.random.default_rng(36)
    problems = [_problem(rng, 24, (0.6, 0.8, 1.0)[k % 3]) for k in range(40)]
    expected = [list(_search(search.grid_astar, *p, _arrays)) for p in problems]
    with ThreadPoolExecutor(4) as pool:
        got = list(pool.map(lambda p: list(_search(search.grid_astar, *p, _arrays)), problems))
    assert got == expected and sum(map(bool, expected)) > 10


@pytest.fixture(scope="module")
def arms(layouts):
    g = layouts["hard"].geometry
    return g, g.arm(Owner.ROBOT), g.arm(Owner.HUMAN)


def _random_q(arm, rng):
    lim = arm.limits
    return lim[:, 0] + rng.random(2) * (lim[:, 1] - lim[:, 0])


def test_compiled_dense_checks_give_numpys_mask(compiled, arms):
    g, robot, human = arms
    rng = np.random.default_rng(32)
    rest = ArmObstacleChecker(robot, human, g.rest_configuration(Owner.HUMAN), 0.095)
    planner = ExactGridPlanner()
    cases = []
    for k in range(200):
        chk = ArmObstacleChecker(robot, human, _random_q(human, rng), (0.0, 0.02)[k % 2])
        chk = AllOf([chk, rest]) if k % 3 else chk
        a = np.stack([_random_q(robot, rng) for _ in range(20)])
        cases.append((chk, a, a + rng.normal(size=(20, 2)) * (0.05, 0.3, 1.0)[k % 3]))
    compiled._LOADED["compiled"] = False  # numpy's vectorised pass
    try:
        expected = [planner._segments_valid(a, b, c) for c, a, b in cases]
    finally:
        compiled._LOADED["compiled"] = True
    got = [planner._segments_valid(a, b, c) for c, a, b in cases]
    assert all(np.array_equal(x, y) for x, y in zip(got, expected, strict=True))
    assert 0.2 < np.mean(np.concatenate(expected)) < 0.98


def _every_sample_ok(chk, a, b, step) -> bool:
    """A segment's validity as the vectorised check decides it: every sample, by the
    checker's own ``valid_many`` (numpy)."""
    d = b - a
    count = max(1, math.ceil(max(abs(d[0]), abs(d[1])) / step))
    f = np.arange(1, count + 1) / count
    return bool(np.all(chk.valid_many(np.stack([a[0] + d[0] * f, a[1] + d[1] * f], -1))))


def test_skipping_proven_samples_keeps_every_verdict(compiled, arms):
    """:func:`dense.segment_ok` tests the clearance only of samples its slack bound does not
    prove: the verdict of testing every sample on seeded segments of every length, with
    margins set to graze them (a segment's least sample clearance, to within 1e-12 to 1e-6 m,
    either side), both arms, with and without the rest pose's constraint; the interpreted
    kernel agrees too."""
    g, robot, human = arms
    rng = np.random.default_rng(35)
    rest = ArmObstacleChecker(robot, human, g.rest_configuration(Owner.HUMAN), 0.095)
    kept, grazed = [], 0
    for k in range(600):
        arm, other = (robot, human) if k % 2 else (human, robot)
        q_other, step = _random_q(other, rng), (0.02, 0.005, 0.1)[k % 3]
        a = _random_q(arm, rng)
        b = a + rng.normal(size=2) * (0.05, 0.4, 1.5)[k % 3]
        margin = 0.02
        if k % 4 == 0:  # graze: the margin at the least clearance of the samples
            probe = ArmObstacleChecker(arm, other, q_other, 0.0)
            count = max(1, math.ceil(np.max(np.abs(b - a)) / step))
            f = np.arange(1, count + 1)[:, None] / count
            least = float(np.min(probe.clearance(a + (b - a) * f)))
            margin = max(0.0, least + (1, -1)[k // 4 % 2] * 10.0 ** -rng.integers(6, 13))
            grazed += 1
        chk = ArmObstacleChecker(arm, other, q_other, margin)
        if arm is robot and k % 3 == 0:
            chk = AllOf([chk, rest])
        want = _every_sample_ok(chk, a, b, step)
        args = (chk.arm.kernel_args, *chk.dense_args, chk.dense_limits, *a, *b, step)
        assert dense.segment_ok(*args) == want
        if k % 10 == 0:
            assert PY["segment_ok"](*args) == want
        kept.append(want)
    assert grazed == 150 and 0.2 < np.mean(kept) < 0.9


def test_compiled_corner_cuts_give_the_vectorised_cuts(compiled, arms):
    """One round of corner cutting corner by corner in the kernel: the same cut ends (bit for
    bit) and the same corners cut as the batched numpy round, on seeded random paths."""
    g, robot, human = arms
    rng = np.random.default_rng(34)
    rest = ArmObstacleChecker(robot, human, g.rest_configuration(Owner.HUMAN), 0.095)
    planner = ExactGridPlanner()
    h = planner.step * planner.CUT_STEP_FRACTION
    cases = []
    for k in range(150):
        chk = ArmObstacleChecker(robot, human, _random_q(human, rng), 0.02)
        chk = (AllOf([chk, rest]) if k % 2 else chk).tightened(0.001 * (k % 3))
        path = np.cumsum(rng.normal(size=(int(rng.integers(3, 12)), 2)) * 0.3, axis=0)
        cases.append((path + _random_q(robot, rng), chk))
    compiled._LOADED["compiled"] = False
    try:
        expected = [planner._corner_cuts(path, chk, h) for path, chk in cases]
    finally:
        compiled._LOADED["compiled"] = True
    got = [planner._corner_cuts(path, chk, h) for path, chk in cases]
    for a, b in zip(got, expected, strict=True):
        assert all(x.tobytes() == y.tobytes() for x, y in zip(a, b, strict=True))
    done = np.concatenate([d for _, _, d in expected])
    assert 0.1 < done.mean() < 0.95  # some corners cut, some not


def test_compiled_relaxation_gives_the_vectorised_paths(compiled, arms):
    """Vertex relaxation vertex by vertex in the kernels: the same paths, bit for bit, as the
    vectorised passes, on seeded random paths (valid and not) and on the planner's own grid
    paths of blocked queries."""
    g, robot, human = arms
    rng = np.random.default_rng(35)
    rest = ArmObstacleChecker(robot, human, g.rest_configuration(Owner.HUMAN), 0.095)
    planner = ExactGridPlanner()
    cases = []
    for k in range(120):
        chk = ArmObstacleChecker(robot, human, _random_q(human, rng), 0.02)
        chk = AllOf([chk, rest]) if k % 2 else chk
        steps = rng.normal(size=(int(rng.integers(2, 14)), 2)) * (0.05, 0.2, 0.5)[k % 3]
        cases.append((np.cumsum(steps, axis=0) + _random_q(robot, rng), chk))
    for start, goal, chk in _blocked(robot, human, rest, rng, 12):
        path = planner._grid_path(start, goal, chk)
        if path is not None:
            cases.append((path, chk))
    compiled._LOADED["compiled"] = False
    try:
        expected = [planner._relax(path, chk) for path, chk in cases]
    finally:
        compiled._LOADED["compiled"] = True
    got = [planner._relax(path, chk) for path, chk in cases]
    assert all(a.tobytes() == b.tobytes() for a, b in zip(got, expected, strict=True))
    pairs = zip(expected, cases, strict=True)
    moved = [len(a) != len(p) or a.tobytes() != p.tobytes() for a, (p, _) in pairs]
    assert 0.2 < np.mean(moved) < 1.0


def test_compiled_shortcuts_give_the_vectorised_paths(compiled, arms):
    """Greedy shortcutting in one kernel: the same vertices (or the same failure) as the
    batched far-end-first search, on seeded random paths and the planner's grid paths."""
    g, robot, human = arms
    rng = np.random.default_rng(36)
    rest = ArmObstacleChecker(robot, human, g.rest_configuration(Owner.HUMAN), 0.095)
    planner = ExactGridPlanner()
    cases = []
    for k in range(150):
        chk = ArmObstacleChecker(robot, human, _random_q(human, rng), 0.02)
        chk = AllOf([chk, rest]) if k % 2 else chk
        steps = rng.normal(size=(int(rng.integers(2, 30)), 2)) * (0.02, 0.1, 0.4)[k % 3]
        cases.append((np.cumsum(steps, axis=0) + _random_q(robot, rng), chk))
    for start, goal, chk in _blocked(robot, human, rest, rng, 12):
        path = planner._grid_path(start, goal, chk)
        if path is not None:
            cases.append((path, chk))
    compiled._LOADED["compiled"] = False
    try:
        expected = [planner._shortcut(path, chk) for path, chk in cases]
    finally:
        compiled._LOADED["compiled"] = True
    got = [planner._shortcut(path, chk) for path, chk in cases]
    for a, b in zip(got, expected, strict=True):
        assert (a is None and b is None) or a.tobytes() == b.tobytes()
    failed = np.mean([b is None for b in expected])
    pairs = zip(expected, cases, strict=True)
    shortened = np.mean([b is not None and len(b) < len(p) for b, (p, _) in pairs])
    assert 0.05 < failed < 0.9 and shortened > 0.05


def test_compiled_visible_nodes_are_the_interpreted_ones(compiled, arms):
    """The search ends' visible nodes in one kernel: the same nodes as the interpreted rule
    (bound, else safe stepping), from starts near and far from the obstacle, both arms."""
    g, robot, human = arms
    rng = np.random.default_rng(37)
    rest = ArmObstacleChecker(robot, human, g.rest_configuration(Owner.HUMAN), 0.095)
    planner = ExactGridPlanner()
    cases = []
    for k in range(80):
        if k % 2:
            chk = AllOf([ArmObstacleChecker(robot, human, _random_q(human, rng), 0.02), rest])
        else:
            chk = ArmObstacleChecker(human, robot, _random_q(robot, rng), 0.0)
        q = _random_q(chk.arm, rng)
        chk = chk.relaxed_for(q)
        gm = _compute_grid_map(chk.key, 96)
        cand = gm.grid.near(q, 3.01 * gm.grid.cell)
        cases.append((q, cand[gm.free[cand]], gm, chk))
    compiled._LOADED["compiled"] = False
    try:
        expected = [planner._visible(*case) for case in cases]
    finally:
        compiled._LOADED["compiled"] = True
    got = [planner._visible(*case) for case in cases]
    assert all(a.tolist() == b.tolist() for a, b in zip(got, expected, strict=True))
    seen = np.array(
        [len(b) / max(1, len(c)) for b, (_, c, _, _) in zip(expected, cases, strict=True)]
    )
    assert 0.2 < seen.mean() < 0.98


def test_compiled_grid_path_gives_the_interpreted_paths(compiled, arms, monkeypatch):
    """The exact planner's grid path after the map in one kernel (``exact.grid_chain``): the
    interpreted steps' paths, bit for bit, or none where they find none, on seeded blocked
    queries of both arms (clipping edges repaired among them)."""
    from sharedtable.sim.planning import exact

    g, robot, human = arms
    rng = np.random.default_rng(41)
    rest = ArmObstacleChecker(robot, human, g.rest_configuration(Owner.HUMAN), 0.095)
    cases = [(np.asarray(s), np.asarray(e), c) for s, e, c in _blocked(robot, human, rest, rng, 60)]
    while len(cases) < 120:
        chk = ArmObstacleChecker(human, robot, _random_q(robot, rng), 0.0)
        start, goal = _random_q(human, rng), _random_q(human, rng)
        if chk.valid(*start) and chk.valid(*goal) and not chk.segment_valid(start, goal, 0.02):
            cases.append((np.asarray(start), np.asarray(goal), chk))
    planner = ExactGridPlanner()
    bans = []
    ban = exact._GridSearch.ban
    monkeypatch.setattr(
        exact._GridSearch, "ban", lambda self, a, b: bans.append(a) or ban(self, a, b)
    )
    compiled._LOADED["compiled"] = False
    try:  # the interpreted steps, their search interpreted too (on lists, as they call it)
        clear_caches()
        with monkeypatch.context() as m:
            m.setattr(search, "grid_astar", PY["grid_astar"])
            expected = [planner._grid_path(*case) for case in cases]
    finally:
        compiled._LOADED["compiled"] = True
    clear_caches()
    got = [planner._grid_path(*case) for case in cases]
    for a, b in zip(got, expected, strict=True):
        assert (a is None and b is None) or np.array_equal(a, b)
    solved = sum(b is not None for b in expected)
    assert 60 < solved < len(cases) and bans  # some none, some repaired


def _blocked(robot, human, rest, rng, n):
    """Seeded queries of the robot that need a grid search (the straight line blocked)."""
    out = []
    while len(out) < n:
        chk = AllOf([ArmObstacleChecker(robot, human, _random_q(human, rng), 0.02), rest])
        start, goal = _random_q(robot, rng), _random_q(robot, rng)
        if chk.valid(*start) and chk.valid(*goal) and not chk.segment_valid(start, goal, 0.02):
            out.append((start, goal, chk))
    return out


def test_compiled_maps_give_numpys_free_nodes_and_components(compiled, arms):
    g, robot, human = arms
    rng = np.random.default_rng(33)
    rest = (robot, human, tuple(map(float, g.rest_configuration(Owner.HUMAN))), 0.095)
    keys = []
    for k in range(60):
        q = tuple(map(float, _random_q(robot, rng)))
        keys.append(((human, robot, q, (0.0, 0.005, 0.02)[k % 3]),))
        keys.append(((robot, human, tuple(map(float, _random_q(human, rng))), 0.02), rest))
    clear_caches()
    compiled._LOADED["compiled"] = False
    try:
        expected = [_compute_grid_map(key, 96) for key in keys]
    finally:
        compiled._LOADED["compiled"] = True
    clear_caches()
    got = [_compute_grid_map(key, 96) for key in keys]
    for a, b in zip(got, expected, strict=True):
        assert np.array_equal(a.free, b.free)
        assert np.array_equal(a.labels, b.labels)


def test_compiled_labels_are_ndimages(compiled):
    """:func:`maps.four_labels` numbers the 4-connected components as
    ``scipy.ndimage.label`` does (the same array and count) on seeded images of every free
    fraction, from single rows to the planner's 96 x 96, blobs and noise."""
    from scipy.ndimage import label

    from sharedtable.sim.planning import maps

    rng = np.random.default_rng(37)
    four = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]])
    counts = []
    for k in range(400):
        n = (1, 2, 7, 31, 96)[k % 5]
        img = rng.random((n, n)) < rng.random()
        if k % 2:  # blobs: a smoothed field cut at a level, as obstacle maps look
            field = rng.random((n, n))
            for _ in range(3):
                field = (field + np.roll(field, 1, 0) + np.roll(field, 1, 1)) / 3
            img = field > np.median(field)
        want, count = label(img, structure=four)
        out = np.empty(n * n, dtype=np.int32)
        assert maps.four_labels(n, img.ravel(), out) == count
        assert np.array_equal(out, want.ravel())
        counts.append(count)
    assert max(counts) > 50 and 0 in counts


def test_compiled_maps_give_numpys_masks_and_bounds_below(compiled, arms):
    """The maps compiled have numpy's free nodes and its rows' elbow bounds (the same floats),
    and node slack bounds no higher than numpy's: the compiled map traces the rows whose
    link-2 distances numpy computes, so it keeps none of them and bounds their nodes by the
    elbow bound (seeded obstacle poses and margins); the rows' bounds are no higher than
    their nodes'."""
    g, robot, human = arms
    rng = np.random.default_rng(34)
    rest = (robot, human, tuple(map(float, g.rest_configuration(Owner.HUMAN))), 0.095)
    keys = []
    for k in range(40):
        q = tuple(map(float, _random_q(robot, rng)))
        keys.append(((human, robot, q, (0.0, 0.005, 0.02)[k % 3]),))
        keys.append(((robot, human, tuple(map(float, _random_q(human, rng))), 0.02), rest))

    def bounds():
        clear_caches()
        maps = [_compute_grid_map(key, 96) for key in keys]  # computes some rows' link 2
        for m in maps:  # the rows' bounds (the compiled search's) bound their nodes' bounds
            assert np.all(m.row_slack_bound[:, None] <= m.slack_bound.reshape(96, 96))
        return [(m.slack_bound, [pose_distances(*c[:3], 96).elbow_bound for c in m.constraints],
                 m.free) for m in maps]  # fmt: skip

    compiled._LOADED["compiled"] = False
    try:
        expected = bounds()
    finally:
        compiled._LOADED["compiled"] = True
    got = bounds()
    looser = 0
    for (slack, elbows, free), (slack_np, elbows_np, free_np) in zip(got, expected, strict=True):
        assert np.array_equal(free, free_np)
        assert np.all(slack <= slack_np)
        looser += int(np.sum(slack < slack_np))
        assert all(np.array_equal(a, b) for a, b in zip(elbows, elbows_np, strict=True))
    assert looser  # numpy computed some rows' link-2 distances, which bound their nodes closer
    # The kernels interpreted give the same floats (a few poses: they are slow so).
    for key, (_, elbows_np, _) in list(zip(keys, expected, strict=True))[:4]:
        d = pose_distances(*key[0][:3], 96)
        (ex, ey), _, _ = d._links.link2
        out = np.empty(96)
        PY["elbow_bounds"](96, ex, ey, d._obstacle, d.arm.link2, _BOUND_SLACK_M, out)
        assert np.array_equal(out, elbows_np[0])


def test_compiled_clearance_of_one_configuration_is_numpys(compiled, arms):
    """The relaxed margin's clearance of a start, compiled (``dense.clearance_to``), is the
    vectorised clearance's float, on seeded obstacle poses and configurations near and far;
    so is the relaxed checker's margin."""
    g, robot, human = arms
    rng = np.random.default_rng(35)
    seen = []
    for k in range(60):
        arm, other = (robot, human) if k % 2 else (human, robot)
        chk = ArmObstacleChecker(arm, other, _random_q(other, rng), 0.05)
        qs = [_random_q(arm, rng) for _ in range(20)]
        got = [chk._clearance_of(*map(float, q)) for q in qs]
        assert got == [float(chk.clearance(q)) for q in qs]
        seen += got
        for q in qs:
            relaxed = chk.relaxed_for(q)
            compiled._LOADED["compiled"] = False
            try:
                fresh = ArmObstacleChecker(arm, other, chk.q_other, 0.05).relaxed_for(q)
            finally:
                compiled._LOADED["compiled"] = True
            assert relaxed.margin == fresh.margin
    assert sum(c < 0.05 for c in seen) > 20 and sum(c > 0.05 for c in seen) > 20  # both kinds


def test_compiled_straight_query_gives_the_checkers_answers(compiled, arms):
    """A query's goal test and straight segment in one kernel: the answers of the checker's
    own ``valid`` and ``segment_valid`` (interpreted), and the same ``_plan`` results, on
    seeded queries of both arms (relaxed for their starts) that end each of the three ways."""
    from sharedtable.sim.planning import exact

    g, robot, human = arms
    rng = np.random.default_rng(38)
    rest = ArmObstacleChecker(robot, human, g.rest_configuration(Owner.HUMAN), 0.095)
    planner = ExactGridPlanner()
    cases = []
    for k in range(400):
        if k % 2:
            chk = AllOf([ArmObstacleChecker(robot, human, _random_q(human, rng), 0.02), rest])
        else:
            chk = ArmObstacleChecker(human, robot, _random_q(robot, rng), 0.0)
        start = _random_q(chk.arm, rng)
        goal = start + rng.normal(size=2) * 0.2 if k % 3 else _random_q(chk.arm, rng)
        cases.append((start, goal, chk.relaxed_for(start)))
    compiled._LOADED["compiled"] = False
    try:
        expected = [
            0 if not c.valid(*b) else 1 if c.segment_valid(a, b, planner.step) else 2
            for a, b, c in cases
        ]
        quick = [(a, b, c) for (a, b, c), e in zip(cases, expected, strict=True) if e < 2]
        plans = [planner._plan(a, b, c) for a, b, c in quick]
    finally:
        compiled._LOADED["compiled"] = True
    ends = [(c.arm.kernel_args, c.kernel_limits, c.kernel_obstacles) for _, _, c in cases]
    pairs = [(*map(float, a), *map(float, b)) for a, b, _ in cases]
    got = [exact.straight_query(*e, *p, planner.step) for e, p in zip(ends, pairs, strict=True)]
    assert got == expected
    shares = [np.mean(np.array(expected) == s) for s in (0, 1, 2)]
    assert min(shares) > 0.03  # each outcome among the cases
    for (a, b, c), want in zip(quick, plans, strict=True):
        res = planner._plan(a, b, c)
        assert res.status == want.status
        assert (res.path is None and want.path is None) or res.path.tobytes() == want.path.tobytes()
