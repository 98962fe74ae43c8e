"""The exact planner's caches and shortcuts give exactly what the plain computation gives."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sharedtable import kernels
from sharedtable.board import Cell, Owner
from sharedtable.geometry import (
    capsule_clearance,
    segment_distance,
    segment_distance_pre,
    segment_distance_to_links,
)
from sharedtable.sim.planning import maps
from sharedtable.sim.planning.cache import LruCache, cache_stats, clear_caches
from sharedtable.sim.planning.collision import (
    AllOf,
    ArmObstacleChecker,
    all_of,
    obstacle_checker,
)
from sharedtable.sim.planning.exact import ExactGridPlanner
from sharedtable.sim.planning.grid import config_grid, grid_links
from sharedtable.sim.planning.maps import (
    PoseDistances,
    checker_rows_apart,
    grid_map,
    has_grid_map,
    rows_apart,
)

N = 96


@pytest.fixture(scope="module")
def arms(layouts):
    g = layouts["hard"].geometry
    return g, g.arm(Owner.ROBOT), g.arm(Owner.HUMAN)


def random_q(arm, rng) -> np.ndarray:
    lim = arm.limits
    return lim[:, 0] + rng.random(2) * (lim[:, 1] - lim[:, 0])


def reference_free(checker, nodes: np.ndarray) -> np.ndarray:
    """The collision map as first written: every link against every obstacle link by the
    general :func:`segment_distance`, minus both radii, against the margin (AND over AllOf)."""
    members = getattr(checker, "checkers", [checker])
    free = np.ones(len(nodes), dtype=bool)
    for c in members:
        starts, ends = c.arm.segments(nodes)
        obs_s, obs_e = c.other.segments(c.q_other)
        d = segment_distance(starts[:, :, None, :], ends[:, :, None, :], obs_s, obs_e)
        free &= d.reshape(len(nodes), 4).min(1) - (c.arm.radius + c.other.radius) >= c.margin
    return free


def free_graph(grid, free, keep=None):
    """The free graph of a map as a scipy matrix: every grid edge whose ends and passed-through
    nodes are free (``keep``: only those of them too)."""
    from scipy.sparse import csr_matrix

    use = grid.edges_free(free) if keep is None else grid.edges_free(free) & keep
    return csr_matrix((grid.ew[use], (grid.ei[use], grid.ej[use])), shape=(len(free),) * 2)


def reference_grid_distance(planner, start, goal, checker) -> float:
    """The length [rad] of the shortest grid path as first defined: from the start through
    the free nodes it sees, over every free grid edge that is valid when checked densely, to
    the goal (scipy's Dijkstra on the whole graph, no cache, no component test; inf: none)."""
    from scipy.sparse import bmat, csr_matrix
    from scipy.sparse.csgraph import dijkstra

    grid = config_grid(tuple(map(tuple, checker.arm.limits)), planner.grid)
    nodes, ei, ej = grid.nodes, grid.ei, grid.ej
    free = reference_free(checker, nodes)
    # Every free edge is checked densely, except those that a Lipschitz bound from the exact
    # slacks at their ends shows clear (no point of the arm moves farther than the sweep).
    members = getattr(checker, "checkers", [checker])
    slack = np.min([c.clearance(nodes) - c.margin for c in members], axis=0)
    arm = checker.arm
    dq = np.abs(nodes[ej] - nodes[ei])
    sweep = (arm.link1 + arm.link2) * dq[:, 0] + arm.link2 * dq[:, 1]
    valid = grid.edges_free(free) & (slack[ei] + slack[ej] - sweep > 1e-9)
    doubt = np.flatnonzero(grid.edges_free(free) & ~valid)
    valid[doubt] = planner._segments_valid(nodes[ei[doubt]], nodes[ej[doubt]], checker)
    cell = (checker.arm.limits[:, 1] - checker.arm.limits[:, 0]) / (planner.grid - 1)
    links = []
    for q in (start, goal):
        cand = np.flatnonzero(np.all(np.abs(nodes - q) <= 2.01 * cell, axis=1) & free)
        near = np.array([k for k in cand if checker.segment_valid(q, nodes[k], planner.step)])
        if near.size == 0:
            return math.inf
        w = np.linalg.norm(nodes[near] - q, axis=1)
        links.append(csr_matrix((w, (np.zeros(near.size, int), near)), shape=(1, len(nodes))))
    graph = bmat([[free_graph(grid, free, valid), links[0].T, links[1].T], [links[0], None, None],
                  [links[1], None, None]]).tocsr()  # fmt: skip
    n_all = len(nodes)
    return float(dijkstra(graph, directed=False, indices=n_all)[n_all + 1])


@settings(max_examples=300)
@given(st.lists(st.floats(-1.0, 1.0), min_size=8, max_size=8))
def test_precomputed_kernel_is_bit_identical_to_segment_distance(v):
    p0, p1, q0, q1 = (np.array(v[k : k + 2]) for k in range(0, 8, 2))
    d1, d2 = p1 - p0, q1 - q0
    a, e = np.sum(d1 * d1), np.sum(d2 * d2)
    if a <= 1e-15 or e <= 1e-15:
        return
    assert segment_distance_pre(p0, d1, a, q0, d2, e) == segment_distance(p0, p1, q0, q1)


def test_precomputed_kernel_broadcasts_like_segment_distance():
    rng = np.random.default_rng(3)
    p0, p1 = rng.uniform(-1, 1, (2, 2500, 2, 1, 2))  # many segment pairs against ...
    q0, q1 = rng.uniform(-1, 1, (2, 3, 2))  # ... three others
    d1, d2 = p1 - p0, q1 - q0
    a, e = np.sum(d1 * d1, -1), np.sum(d2 * d2, -1)
    first = [np.moveaxis(v, -1, 0) for v in (p0, d1, q0, d2)]  # coordinate first
    fast = segment_distance_pre(first[0], first[1], a, first[2], first[3], e)
    assert fast.shape == (2500, 2, 3)
    assert np.array_equal(fast, segment_distance(p0, p1, q0, q1))


def test_distance_to_links_is_the_broadcast_kernel_bit_for_bit():
    """The flat layout (every pair side by side in 1-D arrays) gives the floats of the broadcast
    one, then the nearer of the two links, as ``min`` over that axis does."""
    rng = np.random.default_rng(5)
    p0, p1 = rng.uniform(-1, 1, (2, 2, 700))  # 700 segments, coordinate first
    q0, q1 = rng.uniform(-1, 1, (2, 2, 2))  # two links, coordinate first
    d1, d2 = p1 - p0, q1 - q0
    a, e = np.sum(d1 * d1, 0), np.sum(d2 * d2, 0)
    broadcast = segment_distance_pre(
        p0[:, None], d1[:, None], a, q0[..., None], d2[..., None], e[:, None]
    )
    links = np.concatenate([q0, d2, e[None]])  # (5, 2)
    assert np.array_equal(segment_distance_to_links(p0, d1, a, links), broadcast.min(0))


def test_scalar_fk_gives_the_vectorised_fk_floats(arms):
    """The checkers take the obstacle's points from the scalar FK and the grid maps from the
    vectorised one: the same floats (numpy's cosines are the C library's here)."""
    g, robot, human = arms
    rng = np.random.default_rng(14)
    for arm in (robot, human):
        for _ in range(2000):
            q = random_q(arm, rng)
            assert arm.fk(q).tolist() == [list(p) for p in arm.points(*q)]


def test_obstacle_links_from_the_scalar_fk_are_the_vectorised_ones(arms):
    """A checker's and a pose's obstacle links (5, 2), built from the scalar FK's floats, are
    bit for bit those built from the vectorised FK as first written."""
    g, robot, human = arms
    rng = np.random.default_rng(15)
    for other, arm in ((human, robot), (robot, human)):
        for _ in range(300):
            q = random_q(other, rng)
            pts = other.fk(q)
            d2 = pts[1:] - pts[:2]
            expected = np.array([*pts[:2].T, *d2.T, np.sum(d2 * d2, -1)])
            assert ArmObstacleChecker(arm, other, q, 0.02)._obs_np.tobytes() == expected.tobytes()
            pose = PoseDistances(arm, other, tuple(map(float, q)), N)
            assert pose._obstacle.tobytes() == expected.tobytes()


def test_checker_clearance_is_capsule_clearance(arms):
    g, robot, human = arms
    rng = np.random.default_rng(2)
    for _ in range(50):
        qh = random_q(human, rng)
        chk = ArmObstacleChecker(robot, human, qh, 0.02)
        q = np.stack([random_q(robot, rng) for _ in range(30)]).reshape(5, 6, 2)
        assert np.array_equal(chk.clearance(q), capsule_clearance(robot, q, human, qh))
        assert chk.clearance(q[0, 0]) == capsule_clearance(robot, q[0, 0], human, qh)


def test_cached_obstacle_checker_is_one_per_key_and_behaves_as_a_new_one(arms):
    g, robot, human = arms
    rng = np.random.default_rng(21)
    qh = random_q(human, rng)
    first = obstacle_checker(robot, human, qh, 0.03)
    assert obstacle_checker(robot, human, tuple(qh), 0.03) is first
    assert obstacle_checker(robot, human, qh, 0.04) is not first
    fresh = ArmObstacleChecker(robot, human, qh, 0.03)
    assert first.key == fresh.key
    q = np.stack([random_q(robot, rng) for _ in range(40)])
    assert np.array_equal(first.valid_many(q), fresh.valid_many(q))
    assert [first.slack(*p) for p in q.tolist()] == [fresh.slack(*p) for p in q.tolist()]


def test_relaxed_and_combined_checkers_are_reused_and_behave_as_new_ones(arms):
    """A checker's relaxed and tightened twins are made once per margin, AllOf.relaxed_for is
    the checker itself when no member changes, and all_of gives one AllOf per member list:
    each answers as a checker built afresh from its key."""
    g, robot, human = arms
    rng = np.random.default_rng(22)
    rest = obstacle_checker(robot, human, (0.0, 1.2), 0.05)
    for _ in range(20):
        qh = random_q(human, rng)
        member = obstacle_checker(robot, human, qh, 0.03)
        both = all_of([member, rest])
        assert all_of([member, rest]) is both
        assert member.tightened(0.004) is member.tightened(0.004)
        q_start = random_q(robot, rng)
        relaxed = both.relaxed_for(q_start)
        assert both.relaxed_for(q_start) is relaxed
        unchanged = all(c.relaxed_for(q_start) is c for c in both.checkers)
        assert (relaxed is both) == unchanged
        fresh = AllOf(
            [ArmObstacleChecker(robot, human, c.q_other, c.margin) for c in relaxed.checkers]
        )
        assert relaxed.key == fresh.key
        q = np.stack([random_q(robot, rng) for _ in range(30)])
        assert np.array_equal(relaxed.valid_many(q), fresh.valid_many(q))
        assert [relaxed.slack(*p) for p in q.tolist()] == [fresh.slack(*p) for p in q.tolist()]
        assert [relaxed.segment_valid(q_start, p, 0.02) for p in q] == [
            fresh.segment_valid(q_start, p, 0.02) for p in q
        ]


def test_precomputed_kernel_rejects_degenerate_segments():
    z = np.zeros((2, 1))
    with pytest.raises(ValueError, match="positive length"):
        segment_distance_pre(z, z, np.zeros(1), np.zeros(2), np.ones(2), np.float64(2.0))


@pytest.mark.parametrize("owner", list(Owner))
def test_cached_maps_equal_the_checkers_own_validity(arms, owner):
    """On seeded random obstacle poses (and margins), the cached map of the grid nodes is
    bit-for-bit the map as first computed, cold and warm."""
    g, robot, human = arms
    arm, other = (robot, human) if owner is Owner.ROBOT else (human, robot)
    rng = np.random.default_rng(4)
    nodes = config_grid(tuple(map(tuple, arm.limits)), N).nodes
    for _ in range(12):
        chk = ArmObstacleChecker(arm, other, random_q(other, rng), float(rng.choice([0, 0.02])))
        clear_caches()
        cold = grid_map(chk.key, N).free
        warm = grid_map(chk.key, N).free
        assert np.array_equal(cold, reference_free(chk, nodes))
        assert np.array_equal(warm, cold)
    assert cache_stats()["grid maps"] == (1, 1)


def full_grid_distances(arm, other, q_other) -> np.ndarray:
    """Every node's centre-line distance by the full-grid kernel (as the maps were computed
    before the row bound): each arm link against each obstacle link, the least."""
    links = grid_links(arm, N)
    seg_s, seg_e = other.segments(np.asarray(q_other, dtype=float))
    out = None
    for q0, q1 in zip(seg_s, seg_e, strict=True):
        d2 = q1 - q0
        e = np.sum(d2 * d2)
        per_row = segment_distance_pre(*links.link1, q0, d2, e)
        d = np.minimum(np.repeat(per_row, N), segment_distance_pre(*links.link2, q0, d2, e))
        out = d if out is None else np.minimum(out, d)
    return out


def _pose_clearances(arms, owner, u0, u1):
    """A :class:`PoseDistances` of ``owner``'s arm against the other at the pose ``(u0, u1)``
    of its joint ranges, and every node's clearance by the full-grid kernel [m]."""
    g, robot, human = arms
    arm, other = (robot, human) if owner is Owner.ROBOT else (human, robot)
    lim = other.limits
    q_other = (lim[0, 0] + u0 * (lim[0, 1] - lim[0, 0]), lim[1, 0] + u1 * (lim[1, 1] - lim[1, 0]))
    full = full_grid_distances(arm, other, q_other) - (arm.radius + other.radius)
    return PoseDistances(arm, other, q_other, N), full


@settings(max_examples=60, deadline=None)
@given(
    st.sampled_from(list(Owner)),
    st.floats(0.0, 1.0),
    st.floats(0.0, 1.0),
    st.lists(st.floats(0.0, 0.12), min_size=1, max_size=4),
)
def test_row_bounded_distances_give_the_full_maps(arms, owner, u0, u1, margins):
    """The free nodes of a pose, margin after margin on one (lazily filled) object, are bit
    for bit those of every node's distance by the full-grid kernel; the bound spares rows."""
    pd, full = _pose_clearances(arms, owner, u0, u1)
    for m in [*margins, 0.02, 0.0]:
        assert np.array_equal(pd.free(m), full >= m)
    done = pd._done  # the rows whose link-2 distances were computed
    assert np.all(pd.elbow_bound[done] <= np.min(pd._link2[done], axis=1, initial=np.inf))


@settings(max_examples=30, deadline=None)
@given(
    st.sampled_from(list(Owner)),
    st.floats(0.0, 1.0),
    st.floats(0.0, 1.0),
    st.floats(0.0, 0.12),
)
def test_rows_traced_along_give_the_full_maps(arms, owner, u0, u1, margin):
    """The map's kernel (``and_free_nodes``, interpreted: the reference code) traces each row
    whose link-2 distances are not known, a node deciding its neighbours while its distance
    clears or misses the margin by their steps: bit for bit the mask of every node's
    distance, and no row's distances are kept."""
    pd, full = _pose_clearances(arms, owner, u0, u1)
    out = np.ones(N * N, dtype=bool)
    p0, d1, a = pd._links.link2
    kernels.interpreted["and_free_nodes"](
        N, pd.link1, pd.elbow_bound, pd._radii, margin, pd._done, pd._link2, p0, d1, a,
        pd._obstacle, pd._node_step_m, out,
    )  # fmt: skip
    assert np.array_equal(out, full >= margin)
    assert not pd._done.any()


def test_row_bound_spares_most_rows(arms):
    g, robot, human = arms
    rng = np.random.default_rng(9)
    spared = []
    for _ in range(10):
        pd = PoseDistances(human, robot, random_q(robot, rng), N)
        pd.free(0.02)
        spared.append(1.0 - pd._done.mean())
    assert np.mean(spared) > 0.5


def test_all_of_map_is_the_and_of_its_members(arms):
    g, robot, human = arms
    rng = np.random.default_rng(5)
    nodes = config_grid(tuple(map(tuple, robot.limits)), N).nodes
    rest = ArmObstacleChecker(robot, human, g.rest_configuration(Owner.HUMAN), 0.095)
    for _ in range(5):
        chk = ArmObstacleChecker(robot, human, random_q(human, rng), 0.02)
        both = AllOf([chk, rest])
        expected = reference_free(chk, nodes) & reference_free(rest, nodes)
        assert np.array_equal(grid_map(both.key, N).free, expected)
        assert np.array_equal(reference_free(both, nodes), expected)
        q = np.stack([random_q(robot, rng) for _ in range(60)]).reshape(5, 12, 2)
        assert np.array_equal(both.valid_many(q), chk.valid_many(q) & rest.valid_many(q))


def test_free_edges_by_shifted_views_equal_indexing():
    rng = np.random.default_rng(12)
    grid = config_grid(((-1.0, 1.0), (0.0, 2.0)), 17)
    for density in (0.3, 0.7, 0.95, 1.0):
        free = rng.random(17 * 17) < density
        expected = free[grid.ei] & free[grid.ej] & free[grid.via[:, 0]] & free[grid.via[:, 1]]
        assert np.array_equal(grid.edges_free(free), expected)


def test_moves_pass_through_unit_steps():
    """Each move's end is reached from its start by unit steps through its own passed-through
    cells (why the free graph's components are those of the free cells, 4-connected)."""
    from sharedtable.sim.planning.grid import MOVES

    for (di, dj), via in MOVES.items():
        cells, reached = {(0, 0), (di, dj), *via}, {(0, 0)}
        for _ in range(len(cells)):
            reached |= {
                c for c in cells for r in reached if abs(c[0] - r[0]) + abs(c[1] - r[1]) == 1
            }
        assert (di, dj) in reached, (di, dj)


def test_component_test_agrees_with_dijkstra(arms):
    """Two free nodes share a component exactly when Dijkstra on the free graph links them,
    on seeded random obstacle poses."""
    from scipy.sparse.csgraph import connected_components, dijkstra

    g, robot, human = arms
    rng = np.random.default_rng(6)
    split = 0
    for _ in range(8):
        rest = ArmObstacleChecker(robot, human, g.rest_configuration(Owner.HUMAN), 0.095)
        chk = AllOf([ArmObstacleChecker(robot, human, random_q(human, rng), 0.02), rest])
        gm = grid_map(chk.key, N)
        graph = free_graph(gm.grid, gm.free)
        free = np.flatnonzero(gm.free)
        src = int(rng.choice(free))
        dist = dijkstra(graph, directed=False, indices=src)
        for dst in rng.choice(free, 40):
            assert gm.connected(np.array([src]), np.array([dst])) == np.isfinite(dist[dst])
        split += not np.all(np.isfinite(dist[free]))
        _, ref = connected_components(graph, directed=False)  # same partition of free nodes
        pairs = {(int(a), int(b)) for a, b in zip(gm.labels[free], ref[free], strict=True)}
        assert len(pairs) == len({a for a, _ in pairs}) == len({b for _, b in pairs})
    assert split  # some poses do split the free space


def _near_reference(grid, q, reach):
    """The nodes near ``q`` as first written: numpy's test on every value of each axis."""
    i = np.flatnonzero(np.abs(grid.axes[0] - q[0]) <= reach[0])
    j = np.flatnonzero(np.abs(grid.axes[1] - q[1]) <= reach[1])
    return (i[:, None] * grid.n + j[None, :]).ravel()


@settings(max_examples=300, deadline=None)
@given(
    st.floats(-4.0, 4.0),
    st.floats(-4.0, 4.0),
    st.sampled_from([0.0, 0.5, 1.0, 2.01, 5.0]),
    st.sampled_from([N, 17]),
)
def test_near_nodes_by_window_equal_testing_every_axis_value(arms, x0, x1, cells, n):
    g, robot, human = arms
    grid = config_grid(tuple(map(tuple, robot.limits)), n)
    q, reach = np.array([x0, x1]), cells * grid.cell
    got = grid.near(q, reach)
    assert np.array_equal(got, _near_reference(grid, q, reach))
    again = grid.near(q.copy(), reach.copy())  # remembered: the same answer, read-only
    assert np.array_equal(again, got) and not again.flags.writeable
    on_node = grid.nodes[int(np.clip(round((x0 - grid.axes[0][0]) / grid.cell[0]), 0, n - 1)) * n]
    assert np.array_equal(grid.near(on_node, reach), _near_reference(grid, on_node, reach))


def test_rows_apart_only_where_the_component_test_rejects(arms):
    """A blocked row between the ends (:func:`rows_apart`) is a proof of the map's verdict:
    on seeded queries of both arms, with and without the rest pose's constraint, it never
    says apart where the map connects the ends' free nodes, and it decides most of the
    queries the map rejects."""
    g, robot, human = arms
    rng = np.random.default_rng(41)
    planner = ExactGridPlanner()
    rest = ArmObstacleChecker(robot, human, g.rest_configuration(Owner.HUMAN), 0.095)
    verdicts = []
    for k in range(300):
        if k % 2:
            chk = ArmObstacleChecker(human, robot, random_q(robot, rng), (0.0, 0.02)[k % 4 // 2])
        else:
            chk = AllOf([ArmObstacleChecker(robot, human, random_q(human, rng), 0.02), rest])
        gm = grid_map(chk.key, N)
        ends = [random_q(chk.arm, rng) for _ in range(2)]
        near = [planner._close(q, gm.grid, chk) for q in ends]
        close = [planner._close_free(q, gm, chk) for q in ends]
        connected = bool(close[0].size and close[1].size and gm.connected(*close))
        apart = rows_apart(chk.key, N, *near)
        assert not (apart and connected)
        verdicts.append((apart, connected))
    rejected = [apart for apart, connected in verdicts if not connected]
    assert len(rejected) > 30 and np.mean(rejected) > 0.5


@settings(max_examples=80, deadline=None)
@given(
    st.sampled_from(list(Owner)),
    st.lists(st.floats(0.0, 1.0), min_size=6, max_size=6),
    st.sampled_from([0.0, 0.005, 0.02, 0.08]),
)
def test_rows_apart_never_separates_connected_ends(arms, owner, u, margin):
    """Property: wherever the row test says apart, the map's component test says the ends'
    free nodes share no component (any obstacle pose, ends and margin)."""
    g, robot, human = arms
    arm, other = (robot, human) if owner is Owner.ROBOT else (human, robot)

    def span(a, x, y):  # the point (x, y) of the unit square in ``a``'s joint limits
        return a.limits[:, 0] + np.array([x, y]) * (a.limits[:, 1] - a.limits[:, 0])

    chk = ArmObstacleChecker(arm, other, span(other, *u[:2]), margin)
    gm = grid_map(chk.key, N)
    planner = ExactGridPlanner()
    ends = [span(arm, *u[2:4]), span(arm, *u[4:])]
    if rows_apart(chk.key, N, *(planner._close(q, gm.grid, chk) for q in ends)):
        close = [planner._close_free(q, gm, chk) for q in ends]
        assert not (close[0].size and close[1].size and gm.connected(*close))


def test_planner_answers_a_split_query_without_building_its_map(arms):
    """A query whose ends a blocked row separates gets ``no-path`` without a map, the answer
    the map would give (the planner on the same query after the map is built)."""
    g, robot, human = arms
    rng = np.random.default_rng(42)
    planner = ExactGridPlanner()
    seen = 0
    for _ in range(200):
        chk = ArmObstacleChecker(human, robot, random_q(robot, rng), 0.0)
        start, goal = random_q(human, rng), random_q(human, rng)
        grid = config_grid(tuple(map(tuple, human.limits)), N)
        near = [planner._close(q, grid, chk) for q in (start, goal)]
        if not (chk.valid(*start) and chk.valid(*goal)) or not rows_apart(chk.key, N, *near):
            continue
        clear_caches()
        assert planner.plan(start, goal, chk).status == "no-path"
        assert not has_grid_map(chk.key, N)
        clear_caches()
        grid_map(chk.key, N)
        assert planner._grid_path(start, goal, chk) is None
        seen += 1
    assert seen >= 5


def test_seeded_episodes_queries_get_the_same_answers_without_the_row_test(layouts, monkeypatch):
    """Every planning query of seeded hard episodes (both robots, the stochastic human) gets
    the same status and the same path, bit for bit, whether the row test answers it or the
    map does (the row test switched off), and the row test answers most of the no-paths.
    (The queries are all asked of the planner: its answers without a search, which compiled
    kernels give in one call, switched off.)"""
    from sharedtable.sim.planning import exact
    from sharedtable.sim.world import simulate_episode

    asked = []
    plan = ExactGridPlanner.plan

    def spy(self, start, goal, checker, rng=None):
        asked.append((self, np.array(start, dtype=float), np.array(goal, dtype=float), checker))
        return plan(self, start, goal, checker, rng)

    with monkeypatch.context() as m:
        m.setattr(ExactGridPlanner, "plan", spy)
        m.setattr(ExactGridPlanner, "quick_answers", None)
        for robot in ("task-oriented", "supportive"):
            simulate_episode(layouts["hard"], robot, "stochastic", "exact", 3)
    proved = []
    row_test = exact.checker_rows_apart

    def counted(*args):
        proved.append(row_test(*args))
        return proved[-1]

    answers = {}
    for name, test in (("rows", counted), ("map", lambda *args: False)):
        clear_caches()
        with monkeypatch.context() as m:
            m.setattr(exact, "checker_rows_apart", test)
            answers[name] = [pl.plan(s, g, c) for pl, s, g, c in asked]
    for a, b in zip(answers["rows"], answers["map"], strict=True):
        assert a.status == b.status
        assert (a.path is None and b.path is None) or a.path.tobytes() == b.path.tobytes()
    no_paths = sum(r.status == "no-path" for r in answers["map"])
    assert no_paths >= 5 and sum(proved) > no_paths / 2


def test_grid_search_finds_the_shortest_valid_grid_path(arms):
    """Seeded queries between random configurations and IK goals (solvable and not): the grid
    path exists exactly when the plain search over every valid edge finds one; it starts and
    ends at the query, its grid edges are valid when checked densely, and it is as short as
    the plain search's (longer only where a clipping edge was repaired by a local detour)."""
    g, robot, human = arms
    rng = np.random.default_rng(8)
    planner = ExactGridPlanner(grid=N)
    rest = ArmObstacleChecker(robot, human, g.rest_configuration(Owner.HUMAN), 0.095)
    outcomes = set()
    compared = exact = 0
    while compared < 30:
        qh = human.choose_ik(g.cell_xy(Cell(int(rng.integers(g.rows)), int(rng.integers(g.cols)))))
        chk = AllOf([ArmObstacleChecker(robot, human, qh, 0.02), rest])
        start = robot.choose_ik(g.cell_xy(Cell(int(rng.integers(g.rows)), int(rng.integers(15)))))
        goal = random_q(robot, rng) if compared % 3 == 0 else robot.ik(g.cell_xy(Cell(6, 7)))[0]
        if not (chk.valid(*start) and chk.valid(*goal)):
            continue
        got = planner._grid_path(start, goal, chk)
        ref = reference_grid_distance(planner, start, goal, chk)
        assert (got is None) == (ref == math.inf)
        if got is not None:
            assert np.array_equal(got[0], start) and np.array_equal(got[-1], goal)
            assert planner._segments_valid(got[1:-2], got[2:-1], chk).all()
            cost = float(np.sum(np.linalg.norm(np.diff(got, axis=0), axis=1)))
            assert cost >= ref - 1e-9
            exact += math.isclose(cost, ref, rel_tol=1e-12)
        outcomes.add(got is None)
        compared += 1
    assert outcomes == {True, False}
    assert exact >= 5


def test_cached_plans_equal_fresh_plans(arms):
    g, robot, human = arms
    rng = np.random.default_rng(9)
    planner = ExactGridPlanner(grid=N)
    qh = human.choose_ik(g.cell_xy(Cell(3, 7)))
    chk = ArmObstacleChecker(robot, human, qh, 0.02)
    for _ in range(10):
        start, goal = random_q(robot, rng), random_q(robot, rng)
        clear_caches()
        fresh = planner.plan(start, goal, chk)
        again = planner.plan(start, goal, ArmObstacleChecker(robot, human, qh.copy(), 0.02))
        assert again.path is fresh.path  # a hit: the cached answer itself
        assert cache_stats()["plan results"][0] >= 1
        clear_caches()  # and an answer computed afresh equals it
        recomputed = planner.plan(start, goal, chk)
        assert recomputed.status == fresh.status
        if fresh.path is None:
            assert recomputed.path is None
        else:
            assert recomputed.path is not fresh.path
            assert recomputed.path.tobytes() == fresh.path.tobytes()
            with pytest.raises(ValueError, match="read-only"):  # no caller changes it
                again.path[:] = 0.0


def test_relaxed_margin_is_the_vectorised_rule(arms):
    """The scalar fast path of ``relaxed_for`` gives the margin of the vectorised rule, for
    starts far from, near and inside the obstacle's margin."""
    g, robot, human = arms
    rng = np.random.default_rng(10)
    relaxed = 0
    for _ in range(300):
        chk = ArmObstacleChecker(robot, human, random_q(human, rng), 0.05)
        q = random_q(robot, rng)
        c = float(chk.clearance(q))
        assert math.isclose(chk.clearance_at(*q), c, abs_tol=1e-12)
        expected = chk.margin if c >= chk.margin else max(0.0, c - 1e-3)
        got = chk.relaxed_for(q)
        assert got.margin == expected
        assert (got is chk) == (c >= chk.margin)
        relaxed += got is not chk
    assert relaxed > 10


def test_lru_cache_is_bounded_and_recent_first():
    cache: LruCache[int] = LruCache("test", 2)
    calls = []
    for k in (1, 2, 1, 3, 2):
        cache.get(k, lambda k=k: calls.append(k) or k)
    assert calls == [1, 2, 3, 2] and len(cache) == 2
    counts = (cache.hits, cache.misses)
    assert 2 in cache and 3 in cache and 1 not in cache
    assert (cache.hits, cache.misses) == counts  # asking is neither a hit nor a miss
    cache.get(4, lambda: 4)  # evicts 3: asking did not make it recent
    assert 3 not in cache and 2 in cache
    cache.clear()
    assert len(cache) == 0 and (cache.hits, cache.misses) == (0, 0)


def reference_relax(planner, path, checker):
    """Vertex relaxation as first written: one dense check per candidate and per drop test."""
    from sharedtable.sim.planning import densify

    path = path.copy()
    for _ in range(planner.relax_passes):
        moved = False
        for k in range(1, len(path) - 1):
            mid = 0.5 * (path[k - 1] + path[k + 1])
            for alpha in (1.0, 0.5, 0.25, 0.125):
                cand = path[k] + alpha * (mid - path[k])
                if np.allclose(cand, path[k]):
                    break
                pts = densify(np.stack([path[k - 1], cand, path[k + 1]]), planner.step)
                if np.all(checker.valid_many(pts)):
                    path[k] = cand
                    moved = True
                    break
        if len(path) > 2:
            keep = [0]
            for k in range(1, len(path) - 1):
                if not planner._segments_valid(path[keep[-1]], path[k + 1 : k + 2], checker)[0]:
                    keep.append(k)
            keep.append(len(path) - 1)
            path = path[keep]
        if not moved:
            break
    return path


def test_relaxation_equals_the_plain_relaxation(layouts):
    """On the grid paths of seeded blocked queries (before and after shortcutting), the batched
    relaxation gives exactly the path of the one-check-at-a-time relaxation."""
    from test_planning import queries

    planner = ExactGridPlanner(grid=N)
    compared = 0
    for s, g, chk in queries(layouts["hard"], 30, seed=23):
        grid_path = planner._grid_path(s, g, chk)
        if grid_path is None:
            continue
        for path in (grid_path, planner._shortcut(grid_path, chk)):
            assert np.array_equal(planner._relax(path, chk), reference_relax(planner, path, chk))
            compared += 1
    assert compared >= 10


def test_coarse_first_dense_checks_give_the_same_answers(arms):
    """Checking every 8th sample first (long batches) answers exactly as checking all."""
    g, robot, human = arms
    rng = np.random.default_rng(13)
    coarse, full = ExactGridPlanner(), ExactGridPlanner()
    full.COARSE_FIRST = 10**9
    mixed = 0
    for _ in range(20):
        chk = ArmObstacleChecker(robot, human, random_q(human, rng), 0.02)
        a = random_q(robot, rng)
        bs = np.stack([random_q(robot, rng) for _ in range(25)])
        got = coarse._segments_valid(a, bs, chk)
        assert np.array_equal(got, full._segments_valid(a, bs, chk))
        mixed += 0 < got.sum() < len(got)
    assert mixed >= 5


def test_visible_nodes_by_bound_equal_stepping_every_segment(arms):
    """The planner's visible end nodes (segments settled by the slack bound where it holds)
    are exactly those whose every segment passes safe stepping, from starts near and far from
    the obstacle, including relaxed margins; the bound settles some of them."""
    g, robot, human = arms
    rng = np.random.default_rng(15)
    planner = ExactGridPlanner(grid=N)
    grid = config_grid(tuple(map(tuple, human.limits)), N)
    by_bound = stepped = 0
    for _ in range(60):
        chk = ArmObstacleChecker(human, robot, random_q(robot, rng), 0.02)
        q = random_q(human, rng)
        chk = chk.relaxed_for(q)
        clear_caches()
        gm = grid_map(chk.key, N)
        cand = grid.near(q, 3.01 * grid.cell)
        cand = cand[gm.free[cand]]
        expected = [k for k in cand if chk.segment_valid(q, grid.nodes[k], planner.step)]
        assert planner._visible(q, cand, gm, chk).tolist() == expected
        dq = np.abs(grid.nodes[cand] - q)
        reach = (human.link1 + human.link2) * dq[:, 0] + human.link2 * dq[:, 1]
        sure = chk.slack(*q) + gm.slack_bound[cand] - reach > 2e-9
        by_bound += int(sure.sum())
        stepped += int((~sure).sum())
    assert by_bound and stepped


def reference_cut_corners(planner, path, checker):
    """Corner cutting as first written: fraction by fraction, largest first, each tested on
    the corners no larger fraction suited."""
    arm = checker.arm
    h = planner.step * planner.CUT_STEP_FRACTION
    strict = checker.tightened(0.5 * (arm.link1 + 2.0 * arm.link2) * h)
    for _ in range(planner.refine_rounds):
        inner = np.arange(1, len(path) - 1)
        if not inner.size:
            break
        cut_a, cut_b = path[inner].copy(), path[inner].copy()
        done = np.zeros(inner.size, dtype=bool)
        for f in planner.CUTS:
            todo = np.flatnonzero(~done)
            if not todo.size:
                break
            k = inner[todo]
            a = path[k] + f * (path[k - 1] - path[k])
            b = path[k] + f * (path[k + 1] - path[k])
            ok = planner._segments_valid(a, b, strict, step=h)
            cut_a[todo[ok]], cut_b[todo[ok]] = a[ok], b[ok]
            done[todo[ok]] = True
        if not done.any():
            break
        pieces = [path[:1]]
        for i in range(inner.size):
            pieces.append(np.stack([cut_a[i], cut_b[i]]) if done[i] else path[inner[i]][None])
        pieces.append(path[-1:])
        path = np.concatenate(pieces)
    return path


def test_batched_corner_cuts_equal_the_fraction_by_fraction_cuts(arms):
    """On seeded solved queries around the human, the cut path is exactly the one the
    fraction-by-fraction rounds give."""
    g, robot, human = arms
    rng = np.random.default_rng(16)
    planner = ExactGridPlanner(grid=N, refine_rounds=3)
    compared = changed = 0
    while compared < 12:
        qh = human.choose_ik(g.cell_xy(Cell(int(rng.integers(g.rows)), int(rng.integers(g.cols)))))
        chk = ArmObstacleChecker(robot, human, qh, 0.02)
        start, goal = random_q(robot, rng), random_q(robot, rng)
        if not (chk.valid(*start) and chk.valid(*goal)) or chk.segment_valid(start, goal, 0.02):
            continue
        path = planner._grid_path(start, goal, chk)
        if path is None:
            continue
        path = planner._relax(planner._shortcut(path, chk), chk)
        cut = planner._cut_corners(path, chk)
        assert np.array_equal(cut, reference_cut_corners(planner, path, chk))
        changed += len(cut) != len(path)
        compared += 1
    assert changed


def reference_shortcut(planner, path, checker):
    """Shortcutting as first written: every later vertex tested at once, the farthest
    visible one kept."""
    out, i, last = [path[0]], 0, len(path) - 1
    while i < last:
        ok = planner._segments_valid(path[i], path[i + 1 :], checker)
        if not ok.any():
            return None
        i = i + 1 + int(np.flatnonzero(ok)[-1])
        out.append(path[i])
    return np.array(out)


def test_far_end_first_shortcuts_equal_testing_every_vertex(arms):
    """On seeded grid paths around the human (robot with the keep-out, and the human around
    the robot), shortcutting from the far end back keeps exactly the vertices it kept."""
    g, robot, human = arms
    rng = np.random.default_rng(17)
    planner = ExactGridPlanner(grid=N)
    rest = ArmObstacleChecker(robot, human, g.rest_configuration(Owner.HUMAN), 0.095)
    compared = 0
    while compared < 16:
        arm, other = (robot, human) if compared % 2 else (human, robot)
        chk = ArmObstacleChecker(arm, other, random_q(other, rng), 0.02)
        chk = AllOf([chk, rest]) if arm is robot else chk
        start, goal = random_q(arm, rng), random_q(arm, rng)
        if not (chk.valid(*start) and chk.valid(*goal)) or chk.segment_valid(start, goal, 0.02):
            continue
        path = planner._grid_path(start, goal, chk)
        if path is None:
            continue
        got, ref = planner._shortcut(path, chk), reference_shortcut(planner, path, chk)
        assert (got is None) == (ref is None)
        if got is not None:
            assert np.array_equal(got, ref)
        compared += 1


def test_remembered_clearances_are_the_computed_ones(arms):
    """A checker's scalar clearances, remembered per configuration and shared with its
    relaxed and tightened twins, are exactly those a fresh checker computes."""
    g, robot, human = arms
    rng = np.random.default_rng(18)
    for _ in range(10):
        q_other = random_q(robot, rng)
        chk = ArmObstacleChecker(human, robot, q_other, 0.02)
        qs = [tuple(map(float, random_q(human, rng))) for _ in range(40)]
        twins = [chk, chk.relaxed_for(np.array(qs[0])), chk.tightened(0.01)]
        for q in qs + qs[::-1] + qs[:80]:
            fresh = ArmObstacleChecker(human, robot, q_other, 0.02).clearance_at(*q)
            for c in twins:
                assert c.clearance_at(*q) == fresh
                assert c.slack(*q) == fresh - c.margin


def test_the_row_kernel_gives_the_row_tests_verdict(arms):
    """:func:`walls_between` (the planner's row test when compiled, on the checker's scalar
    constraints) says apart exactly where :func:`rows_apart` (on the cached row distances)
    does: seeded queries of both arms, with and without the rest pose's constraint, margins
    from 0 to 0.08 m, compiled (numba; last in this file, as a process stays compiled) and
    interpreted."""
    pytest.importorskip("numba")
    if not kernels.load():
        pytest.skip("kernels kept interpreted (SHAREDTABLE_JIT=0)")
    g, robot, human = arms
    rng = np.random.default_rng(43)
    rest = ArmObstacleChecker(robot, human, g.rest_configuration(Owner.HUMAN), 0.095)
    grid = config_grid(tuple(map(tuple, robot.limits)), N)
    planner = ExactGridPlanner()
    kernel = kernels.interpreted["walls_between"]
    verdicts = []
    for k in range(400):
        margin = (0.0, 0.005, 0.02, 0.08)[k % 4]
        if k % 2:
            chk = ArmObstacleChecker(human, robot, random_q(robot, rng), margin)
        else:
            chk = AllOf([ArmObstacleChecker(robot, human, random_q(human, rng), margin), rest])
        near = [planner._close(random_q(chk.arm, rng), grid, chk) for _ in range(2)]
        want = rows_apart(chk.key, N, *near)
        links = grid_links(chk.arm, N).link1
        if k < 40:  # interpreted (slow): a tenth of them
            assert kernel(N, *links, chk.kernel_obstacles, *near) == want
        assert checker_rows_apart(chk, N, *near) == want
        assert maps.walls_between(N, *links, chk.kernel_obstacles, *near) == want
        verdicts.append(want)
    assert 20 <= sum(verdicts) <= 380  # both verdicts are tested (26 apart with this seed)
