"""The ``exact`` planner: near-optimal joint-space paths for a 2-DOF arm, deterministically.

1. If the straight joint-space segment start -> goal is collision-free, it is the optimum.
2. Else the configuration space is gridded (``grid`` x ``grid`` cells over the joint limits,
   :mod:`~sharedtable.sim.planning.grid`); a query whose ends a wholly blocked grid row
   separates is rejected without a collision map
   (:func:`~sharedtable.sim.planning.maps.checker_rows_apart`); else the map of the obstacle is
   taken from the per-pose cache (:mod:`~sharedtable.sim.planning.maps`), a query whose
   start and goal lie in different connected components of the free grid is rejected at
   once, and otherwise A* that stops at the goal (:mod:`~sharedtable.sim.planning.search`)
   finds a shortest 16-connected grid path, whose edges are then checked densely and
   repaired where they clip the obstacle.
3. The grid path is shortened greedily (farthest collision-free shortcut, checked densely), its
   vertices are relaxed towards their neighbours' midpoint while the path stays free, which
   removes the grid's direction bias, and its corners are cut (``refine_rounds``). Compiled,
   each of these steps is one kernel pass (:mod:`~sharedtable.sim.planning.dense`).

The planner is a pure function of (start, goal, the checker's ``key``, its own parameters), so
whole results are cached too: the robot re-plans the same blocked query every
``replan_wait_s`` while the human dwells.
"""

from __future__ import annotations

import math
import time

import numpy as np

from sharedtable import kernels
from sharedtable.sim.planning import PlanResult, dense, quick, search
from sharedtable.sim.planning.cache import LruCache
from sharedtable.sim.planning.collision import StateChecker, segment_valid
from sharedtable.sim.planning.grid import ConfigGrid, arm_grid
from sharedtable.sim.planning.maps import GridMap, checker_rows_apart, grid_map, has_grid_map
from sharedtable.sim.planning.quick import QuickAnswers
from sharedtable.sim.planning.search import move_table


def _as_lists(*seqs) -> tuple[list, ...]:
    """Sequences as the interpreted kernels index them fastest: lists."""
    return tuple(np.asarray(x).tolist() for x in seqs)


def _as_arrays(*seqs) -> tuple[np.ndarray, ...]:
    """Sequences as the compiled kernels take them: numpy arrays."""
    return tuple(np.asarray(x) for x in seqs)


class _GridSearch:
    """One query's searches on a grid map (:func:`~sharedtable.sim.planning.search.grid_astar`,
    on lists interpreted and arrays compiled), with the edges it has banned."""

    def __init__(self, gm: GridMap) -> None:
        grid = gm.grid
        self.n = grid.n
        cell = tuple(map(float, grid.cell))
        self.moves, self.lengths = move_table(*cell)
        self.compiled = kernels.compiled()
        if self.compiled:  # the move tables made once, the bans in a kept array (zeroed)
            self.seq = _as_arrays
            banned = search.no_bans(grid.n * grid.n)
            self.tables = search.move_arrays(*cell)
        else:
            self.seq = _as_lists
            banned = [0] * (grid.n * grid.n)
            self.tables = (_as_lists(*self.moves), list(self.lengths))
        self.graph = (*self.seq(*grid.axes, gm.free), banned)

    def ban(self, a: int, b: int) -> None:
        """Leave out the grid edge between nodes ``a`` and ``b`` (both ways)."""
        m = search.move_between(self.n, a, b, self.moves)
        banned = self.graph[3]
        banned[a] |= 1 << m
        banned[b] |= 1 << (m ^ 1)  # move 2k + 1 is move 2k backwards

    def path(self, starts, start_w, goals, goal_w, goal) -> list[int]:
        """The grid nodes of a shortest path from the virtual start (linked to the nodes
        ``starts`` by ``start_w`` [rad]) to the virtual goal at ``goal`` [rad] (likewise)."""
        return search.grid_astar(
            self.n, *self.graph, *self.tables, *self.seq(starts, start_w, goals, goal_w),
            float(goal[0]), float(goal[1]), *search.work_space(self.graph[2], self.compiled),
        )  # fmt: skip


def _reset_search(free, g, pred, closed, shut, to_goal) -> None:
    """:func:`~sharedtable.sim.planning.search.work_space`'s filling of the search state, in
    place (a kernel)."""
    g[:] = math.inf
    pred[:] = -1
    closed[:] = False
    for k in range(len(free)):
        shut[k] = not free[k]
    to_goal[:] = math.inf


def _near_free(n, axes, x0, x1, reach, cell, free):
    """The free grid nodes within ``reach`` [rad] of ``(x0, x1)`` along each joint, increasing
    (:meth:`~sharedtable.sim.planning.grid.ConfigGrid.near` masked by ``free``; a kernel)."""
    a0, a1 = quick.near_rows(axes[0], x0, reach[0], cell[0], n)
    b0, b1 = quick.near_rows(axes[1], x1, reach[1], cell[1], n)
    out = [0] * 0
    for i in range(a0, a1 + 1):
        for j in range(b0, b1 + 1):
            if free[i * n + j]:
                out.append(i * n + j)
    return out


def _share_a_component(labels, a, b) -> bool:
    """:meth:`~sharedtable.sim.planning.maps.GridMap.connected` of two node lists."""
    for x in a:
        for y in b:
            if labels[x] == labels[y]:
                return True
    return False


def _seen_from(arm, limits, obstacles, q0, q1, s_q, cand, n, axes, bound, step, inside, sure):
    """The nodes of ``cand`` that ``(q0, q1)`` sees in a straight valid line
    (:meth:`ExactGridPlanner._visible`, compiled: :func:`~sharedtable.sim.planning.dense.
    visible_nodes` on them, ``bound`` (n,) a lower bound of each grid row's slacks)."""
    nodes = np.empty((len(cand), 2))
    bounds = np.empty(len(cand))
    for k in range(len(cand)):
        nodes[k, 0], nodes[k, 1] = axes[0][cand[k] // n], axes[1][cand[k] % n]
        bounds[k] = bound[cand[k] // n]
    ok = np.empty(len(cand), dtype=np.bool_)
    dense.visible_nodes(arm, limits, obstacles, q0, q1, s_q, nodes, bounds, step, inside, sure,
                        ok)  # fmt: skip
    out = [0] * 0
    for k in range(len(cand)):
        if ok[k]:
            out.append(cand[k])
    return out


def _links(n, axes, nodes, q0, q1):
    """The lengths [rad] of the links from ``(q0, q1)`` to ``nodes`` (numpy.linalg.norm's
    floats)."""
    w = np.empty(len(nodes))
    for k in range(len(nodes)):
        dx, dy = axes[0][nodes[k] // n] - q0, axes[1][nodes[k] % n] - q1
        w[k] = math.sqrt(dx * dx + dy * dy)
    return w


def grid_chain(n, axes, cell, reach, free, labels, bound, arm, limits, obstacles, ra, dobs,
               dradii, dmargins, dlim, s0, s1, s_slack, g0, g1, g_slack, step, inside, sure,
               moves, lengths, banned, g, pred, closed, shut, to_goal, repairs):  # fmt: skip
    """:meth:`ExactGridPlanner._grid_path` after the map, in one kernel: the grid nodes of
    the verified grid path from ``(s0, s1)`` to ``(g0, g1)`` [rad] (their slacks ``s_slack``,
    ``g_slack`` [m]), in order; empty: none. The same steps and floats: the free nodes near
    each end and the component test (``labels``), the nodes each end sees (``bound`` the
    map's rows' slack bounds, :attr:`~sharedtable.sim.planning.maps.GridMap.row_slack_bound`:
    the same nodes, as any lower bound gives; ``arm``, ``limits``, ``obstacles`` as
    :func:`~sharedtable.sim.planning.dense.visible_nodes` takes them) and the test again, the
    search (:func:`~sharedtable.sim.planning.search.grid_astar`; ``moves``, ``lengths``,
    the bans ``banned`` and the state ``g`` .. ``to_goal`` as it takes them, filled here:
    :func:`~sharedtable.sim.planning.search.kept_arrays`), then at most
    ``repairs`` rounds of the dense check of the path's edges (``ra`` .. ``dlim`` as
    :func:`~sharedtable.sim.planning.dense.segment_ok` takes them) and the repair of
    each clipping edge."""
    none = [0] * 0
    banned[:] = 0
    close_s = _near_free(n, axes, s0, s1, reach, cell, free)
    close_g = _near_free(n, axes, g0, g1, reach, cell, free)
    if not (len(close_s) and len(close_g) and _share_a_component(labels, close_s, close_g)):
        return none
    near_s = _seen_from(arm, limits, obstacles, s0, s1, s_slack, close_s, n, axes, bound, step,
                        inside, sure)  # fmt: skip
    near_g = _seen_from(arm, limits, obstacles, g0, g1, g_slack, close_g, n, axes, bound, step,
                        inside, sure)  # fmt: skip
    if not (len(near_s) and len(near_g) and _share_a_component(labels, near_s, near_g)):
        return none
    starts, goals = np.array(near_s), np.array(near_g)
    start_w, goal_w = _links(n, axes, starts, s0, s1), _links(n, axes, goals, g0, g1)
    one, zero = np.zeros(1, dtype=np.int64), np.zeros(1)
    _reset_search(free, g, pred, closed, shut, to_goal)
    chain = search.grid_astar(n, axes[0], axes[1], free, banned, moves, lengths, starts,
                              start_w, goals, goal_w, g0, g1, g, pred, closed, shut,
                              to_goal)  # fmt: skip
    verified = {-1}  # the edges checked valid (u * n * n + v), none yet
    for _ in range(repairs):
        if not len(chain):
            return none
        bad = [0] * 0
        for k in range(len(chain) - 1):
            u, v = chain[k], chain[k + 1]
            if u * n * n + v in verified:
                continue
            if dense.segment_ok(arm, ra, dobs, dradii, dmargins, dlim, axes[0][u // n],
                                axes[1][u % n], axes[0][v // n], axes[1][v % n], step):  # fmt: skip
                verified.add(u * n * n + v)
            else:
                bad.append(k)
        if not len(bad):
            return chain
        for r in range(len(bad) - 1, -1, -1):  # later edges first: the earlier indices stay
            k = bad[r]
            u, v = chain[k], chain[k + 1]
            m = search.move_between(n, u, v, moves)
            banned[u] |= 1 << m
            banned[v] |= 1 << (m ^ 1)  # move 2x + 1 is move 2x backwards
            one[0] = u
            goal_one = np.full(1, v)
            _reset_search(free, g, pred, closed, shut, to_goal)
            detour = search.grid_astar(n, axes[0], axes[1], free, banned, moves, lengths, one,
                                       zero, goal_one, zero, axes[0][v // n], axes[1][v % n], g,
                                       pred, closed, shut, to_goal)  # fmt: skip
            if not len(detour):
                _reset_search(free, g, pred, closed, shut, to_goal)
                chain = search.grid_astar(n, axes[0], axes[1], free, banned, moves, lengths,
                                          starts, start_w, goals, goal_w, g0, g1, g, pred,
                                          closed, shut, to_goal)  # fmt: skip
                break
            chain = chain[:k] + detour + chain[k + 2 :]
    return none


kernels.register(
    globals(), ("_reset_search", "_near_free", "_share_a_component", "_seen_from", "_links",
                "grid_chain"),
)  # fmt: skip


_RESULTS: LruCache[PlanResult] = LruCache("plan results", 4096)

_GOAL_BLOCKED, _STRAIGHT, _NOT_STRAIGHT = 0, 1, 2  # what :func:`straight_query` finds


def straight_query(arm, limits, obstacles, s0, s1, g0, g1, step) -> int:
    """The first two steps of a query in one call (a kernel): :data:`_GOAL_BLOCKED` if the
    goal ``(g0, g1)`` [rad] is not valid, else :data:`_STRAIGHT` if the segment from the
    start ``(s0, s1)`` is, else :data:`_NOT_STRAIGHT`. The checks are the checker's own,
    ``valid`` (the least slack of :func:`sharedtable.kernels.obstacles_slack`, >= 0) and
    ``segment_valid`` (:func:`sharedtable.kernels.segment_valid`, every ``step`` [rad] at
    most), on the checker's kernel arguments (``arm``, ``limits``, ``obstacles``): the same
    floats and answers (tested)."""
    if not kernels.obstacles_slack(arm, limits, obstacles, g0, g1) >= 0.0:
        return _GOAL_BLOCKED
    if kernels.segment_valid(arm, limits, obstacles, s0, s1, g0, g1, step, math.nan):
        return _STRAIGHT
    return _NOT_STRAIGHT


kernels.register(globals(), ("straight_query",))

# A segment is valid without stepping when its slack bound exceeds this [m] (round-off in the
# slacks, about 1e-15 m, aside) and its ends lie this far [rad] inside the joint limits (so
# no rounded sample falls outside).
_SURE_M = 2e-9
_INSIDE_RAD = 1e-9


class ExactGridPlanner:
    """Straight line, else grid A* + shortcut + relaxation + corner cuts (see module docstring).

    Args:
        grid: cells per joint.
        step: [rad] dense collision-check resolution along path segments.
        relax_passes: vertex-relaxation sweeps after shortcutting.
        refine_rounds: corner-cutting rounds after relaxation (:meth:`_cut_corners`; 0, the
            default, keeps the paths the simulator's recorded results were made with).
    """

    name = "exact"
    deterministic = True  # no rng drawn: a query is answered the same way every time

    # Corner-cutting fractions, largest first, and the finer resolution of its checks.
    CUTS = (0.5, 0.35, 0.25, 0.18, 0.125, 0.09, 0.0625, 0.03)
    CUT_STEP_FRACTION = 0.25
    # Clipping grid edges repaired at most this many times per query (then: no path).
    REPAIRS = 30
    # Dense checks of more samples than this test a subset first (same answer, less work).
    COARSE_FIRST = 256
    # Shortcutting tests this many farthest segments first (:meth:`_farthest_visible`).
    FARTHEST_FIRST = 4

    def __init__(
        self, grid: int = 96, step: float = 0.02, relax_passes: int = 12, refine_rounds: int = 0
    ) -> None:
        self.grid = grid
        self.step = step
        self.relax_passes = relax_passes
        self.refine_rounds = refine_rounds

    def quick_answers(self) -> QuickAnswers:
        """This planner's answers that need no search, in one call per phase query
        (:mod:`~sharedtable.sim.planning.quick`: the same answers)."""
        return QuickAnswers(self.grid, self.step)

    def plan(self, start, goal, checker: StateChecker, rng=None) -> PlanResult:
        t0 = time.perf_counter()
        start = np.asarray(start, dtype=float)
        goal = np.asarray(goal, dtype=float)
        params = (self.grid, self.step, self.relax_passes, self.refine_rounds)
        key = (params, start.tobytes(), goal.tobytes(), checker.key)
        res = _RESULTS.get(key, lambda: self._plan_readonly(start, goal, checker))
        return PlanResult(res.path, res.status, time.perf_counter() - t0)

    def _plan_readonly(self, start, goal, checker) -> PlanResult:
        """:meth:`_plan`'s answer with its path made read-only: the cached path itself is
        handed out on every hit (nothing copies it), so no caller can change it."""
        res = self._plan(start, goal, checker)
        if res.path is not None:
            res.path.flags.writeable = False
        return res

    def _plan(self, start, goal, checker) -> PlanResult:
        (s0, s1), (g0, g1) = start.tolist(), goal.tolist()  # plain floats: scalar calls
        if kernels.compiled():  # the goal's validity and the straight segment in one kernel
            ends = (checker.arm.kernel_args, checker.kernel_limits, checker.kernel_obstacles)
            status = straight_query(*ends, s0, s1, g0, g1, self.step)
            if status == _GOAL_BLOCKED:
                return PlanResult(None, "goal-blocked")
            if status == _STRAIGHT:
                return PlanResult(np.array([start, goal]), "straight")
        elif not checker.valid(g0, g1):
            return PlanResult(None, "goal-blocked")
        elif checker.segment_valid((s0, s1), (g0, g1), self.step):
            return PlanResult(np.array([start, goal]), "straight")
        path = self._grid_path(start, goal, checker)
        if path is None:
            return PlanResult(None, "no-path")
        path = self._shortcut(path, checker)
        if path is None:
            return PlanResult(None, "no-path")
        path = self._relax(path, checker)
        if self.refine_rounds:
            path = self._cut_corners(path, checker)
        return PlanResult(path, "solved")

    # ----------------------------------------------------------------- steps
    def _grid_path(self, start, goal, checker) -> np.ndarray | None:
        # Virtual start and goal nodes, linked to free grid nodes they see directly. Those lie
        # among the free nodes near each end: if no two of these share a component, or no two
        # visible ones do, the search could not reach the goal. The first test is answered
        # without the map where a wholly blocked row separates the two ends (most queries
        # without a path are so: a blocked human's retries).
        ends = (start, goal)
        key = checker.key
        if not has_grid_map(key, self.grid):
            grid = arm_grid(checker.arm, self.grid)[0]
            near = (self._close(q, grid, checker) for q in ends)
            if checker_rows_apart(checker, self.grid, *near):
                return None
        gm = grid_map(key, self.grid)
        if kernels.compiled():
            return self._grid_path_compiled(start, goal, checker, gm)
        grid = gm.grid
        close = [self._close_free(q, gm, checker) for q in ends]
        if not (close[0].size and close[1].size and gm.connected(*close)):
            return None
        near = [self._visible(q, c, gm, checker) for q, c in zip(ends, close, strict=True)]
        if not (near[0].size and near[1].size and gm.connected(*near)):
            return None
        links_w = [
            np.linalg.norm(grid.nodes[k] - q, axis=1) for k, q in zip(near, ends, strict=True)
        ]
        searcher = _GridSearch(gm)
        chain = searcher.path(near[0], links_w[0], near[1], links_w[1], goal)
        # The search checks grid edges only at their ends (the map); the path's edges are
        # checked densely here, and one that clips the obstacle is banned and replaced by the
        # shortest detour between its two ends (a search that explores only their
        # neighbourhood), itself checked the same way; without a detour, the whole search
        # runs again around the banned edges.
        nodes, verified = grid.nodes, set()
        for _ in range(self.REPAIRS):
            if not chain:
                return None
            pairs = list(zip(chain[:-1], chain[1:], strict=True))
            todo = [k for k, pair in enumerate(pairs) if pair not in verified]
            at = np.array(chain)
            ok = self._segments_valid(nodes[at[todo]], nodes[at[[k + 1 for k in todo]]], checker)
            verified.update(pairs[k] for k, good in zip(todo, ok, strict=True) if good)
            bad = [k for k, good in zip(todo, ok, strict=True) if not good]
            if not bad:
                return np.concatenate([start[None], nodes[at], goal[None]])
            for k in reversed(bad):  # later edges first: the earlier indices stay valid
                a, b = pairs[k]
                searcher.ban(a, b)
                detour = searcher.path([a], [0.0], [b], [0.0], nodes[b])
                if not detour:
                    chain = searcher.path(near[0], links_w[0], near[1], links_w[1], goal)
                    break
                chain = chain[:k] + detour + chain[k + 2 :]
        return None

    def _grid_path_compiled(self, start, goal, checker, gm: GridMap) -> np.ndarray | None:
        """:meth:`_grid_path` after the map in one kernel (:func:`grid_chain`, the same
        steps and floats)."""
        _, n, axes, cell, reach = quick.arm_tables(checker.arm, self.grid)[:5]
        (s0, s1), (g0, g1) = start.tolist(), goal.tolist()
        tables = search.move_arrays(*map(float, cell))
        chain = grid_chain(
            n, axes, cell, reach, gm.free, gm.labels, gm.row_slack_bound, checker.arm.kernel_args,
            checker.kernel_limits, checker.kernel_obstacles, *checker.dense_args,
            checker.dense_limits, s0, s1, checker.slack(s0, s1), g0, g1, checker.slack(g0, g1),
            self.step, _INSIDE_RAD, _SURE_M, *tables, *search.kept_arrays(n * n), self.REPAIRS,
        )  # fmt: skip
        if not chain:
            return None
        at = np.array(chain)
        return np.concatenate([start[None], gm.grid.nodes[at], goal[None]])

    def _close(self, q, grid: ConfigGrid, checker) -> np.ndarray:
        """Grid nodes (increasing) within two cells of ``q`` (max-norm)."""
        return grid.near(q, arm_grid(checker.arm, self.grid)[1])

    def _close_free(self, q, gm: GridMap, checker) -> np.ndarray:
        """Free grid nodes within two cells of ``q`` (max-norm)."""
        near = self._close(q, gm.grid, checker)
        return near[gm.free[near]]

    def _visible(self, q, cand, gm: GridMap, checker) -> np.ndarray:
        """The nodes ``cand`` reachable from ``q`` in a straight collision-free line, as
        :func:`~sharedtable.sim.planning.collision.segment_valid` decides.

        No point of the arm moves farther than ``L = (l1 + l2)|dq1| + l2|dq2|`` along a
        segment, so its slack is at least ``max(s_q - L t, s_n - L (1 - t))`` at ``t``, and
        all of it is valid if ``s_q + s_n - L`` is positive (by more than round-off; ``s_n``
        from the map's :attr:`~GridMap.slack_bound`), with both ends inside the joint limits:
        every sample of the stepping would be valid. Only the other candidates are stepped,
        from the start's slack computed once (compiled: all in one kernel,
        :func:`~sharedtable.sim.planning.dense.visible_nodes`, the same floats).
        """
        nodes = gm.grid.nodes[cand]
        s_q = checker.slack(float(q[0]), float(q[1]))
        if kernels.compiled():
            out = np.empty(len(cand), dtype=bool)
            ends = (checker.arm.kernel_args, checker.kernel_limits, checker.kernel_obstacles)
            bound = gm.slack_bound[cand]
            dense.visible_nodes(*ends, float(q[0]), float(q[1]), s_q, nodes, bound, self.step,
                                _INSIDE_RAD, _SURE_M, out)  # fmt: skip
            return cand[out]
        arm, lim = checker.arm, checker.arm.limits
        dq = np.abs(nodes - q)
        reach = (arm.link1 + arm.link2) * dq[:, 0] + arm.link2 * dq[:, 1]
        inside = np.all((nodes > lim[:, 0] + _INSIDE_RAD) & (nodes < lim[:, 1] - _INSIDE_RAD), 1)
        inside &= bool(np.all((q > lim[:, 0] + _INSIDE_RAD) & (q < lim[:, 1] - _INSIDE_RAD)))
        sure = inside & (s_q >= 0.0) & (s_q + gm.slack_bound[cand] - reach > _SURE_M)
        ok = [
            k
            for k, node, clear in zip(cand, nodes, sure, strict=True)
            if clear or segment_valid(checker, q, node, self.step, start_slack=s_q)
        ]
        return np.array(ok, dtype=int)

    def _segments_valid(
        self, a: np.ndarray, bs: np.ndarray, checker, step: float | None = None
    ) -> np.ndarray:
        """Validity of the segments a -> bs[k] (``a`` (2,) or one start per segment (k, 2)),
        for many k at once, checked every ``step`` [rad] (max-norm; default the planner's)
        after the start."""
        if not len(bs):
            return np.ones(0, dtype=bool)
        a = np.broadcast_to(a, bs.shape)
        if kernels.compiled():  # one pass, stopping at each segment's first invalid sample
            out = np.empty(len(bs), dtype=bool)
            arm = checker.arm.kernel_args
            dense.segments_valid(arm, *checker.dense_args, checker.dense_limits,
                                 np.ascontiguousarray(a), np.ascontiguousarray(bs),
                                 step or self.step, out)  # fmt: skip
            return out
        span = np.max(np.abs(bs - a), axis=1)
        counts = np.maximum(1, np.ceil(span / (step or self.step)).astype(int))
        owner = np.repeat(np.arange(len(bs)), counts)
        first = np.repeat(np.cumsum(counts) - counts, counts)  # each sample's segment start
        frac = ((np.arange(len(owner)) - first + 1) / counts[owner])[:, None]  # k / count
        pts = a[owner] + (bs[owner] - a[owner]) * frac
        ok = np.ones(len(bs), dtype=bool)
        if len(pts) > self.COARSE_FIRST:  # every 8th sample first: most long segments fail
            coarse = np.zeros(len(pts), dtype=bool)
            coarse[::8] = True
            ok[owner[coarse][~checker.valid_many(pts[coarse])]] = False
            rest = ~coarse & ok[owner]
            ok[owner[rest][~checker.valid_many(pts[rest])]] = False
        else:
            ok[owner[~checker.valid_many(pts)]] = False
        return ok

    def _shortcut(self, path: np.ndarray, checker) -> np.ndarray | None:
        """Greedy shortcutting: from each kept vertex, on to the farthest one it sees
        (compiled: in one kernel, :func:`~sharedtable.sim.planning.dense.shortcut_vertices`,
        the same vertices)."""
        if kernels.compiled():
            path = np.ascontiguousarray(path, dtype=float)
            keep = np.empty(len(path), dtype=np.int64)
            args = (checker.arm.kernel_args, *checker.dense_args, checker.dense_limits)
            count = dense.shortcut_vertices(*args, path, self.step, keep)
            return path[keep[:count]] if count else None
        out = [path[0]]
        i = 0
        last = len(path) - 1
        while i < last:
            j = self._farthest_visible(path, i, checker)
            if j is None:
                return None
            out.append(path[j])
            i = j
        return np.array(out)

    def _farthest_visible(self, path: np.ndarray, i: int, checker) -> int | None:
        """The largest ``j > i`` whose segment ``path[i] -> path[j]`` is valid, else None.

        Tested from the far end back, :attr:`FARTHEST_FIRST` segments at first and twice as
        many each time after, so only the segments beyond the answer and a few before it are
        checked (the visible ones, which are checked sample by sample to the end, are mostly
        before it); each segment's validity does not depend on its batch.
        """
        hi, size = len(path), self.FARTHEST_FIRST
        while hi > i + 1:
            lo = max(i + 1, hi - size)
            ok = self._segments_valid(path[i], path[lo:hi], checker)
            if ok.any():
                return lo + int(np.flatnonzero(ok)[-1])
            hi, size = lo, 2 * size
        return None

    def _relax(self, path: np.ndarray, checker) -> np.ndarray:
        """Pull each vertex towards its neighbours' midpoint (by 1, 1/2, 1/4 or 1/8 of the way:
        the first whose two segments are valid), then drop vertices whose neighbours see each
        other; repeat while something moves. The candidates of one vertex, and the drop tests
        of consecutive kept vertices, are checked in one vectorised call each (compiled: a
        pass vertex by vertex in one kernel, :func:`~sharedtable.sim.planning.dense.relax_pass`
        and :func:`~sharedtable.sim.planning.dense.needed_vertices`, the same floats and
        choices)."""
        path = path.copy()
        if kernels.compiled():
            return self._relax_compiled(np.ascontiguousarray(path, dtype=float), checker)
        for _ in range(self.relax_passes):
            moved = False
            for k in range(1, len(path) - 1):
                cand = self._pull_candidates(path[k], 0.5 * (path[k - 1] + path[k + 1]))
                if not len(cand):
                    continue
                m = len(cand)
                prev, nxt = np.repeat(path[k - 1 : k], m, 0), np.repeat(path[k + 1 : k + 2], m, 0)
                ok = self._segments_valid(
                    np.concatenate([prev, cand, path[k - 1 : k]]),
                    np.concatenate([cand, nxt, path[k - 1 : k]]),  # last: path[k - 1] itself
                    checker,
                )
                ok = ok[:m] & ok[m : 2 * m] & ok[-1]
                if ok.any():
                    path[k] = cand[int(np.argmax(ok))]
                    moved = True
            if len(path) > 2:
                path = path[self._needed(path, checker)]
            if not moved:
                break
        return path

    def _relax_compiled(self, path: np.ndarray, checker) -> np.ndarray:
        args = (checker.arm.kernel_args, *checker.dense_args, checker.dense_limits)
        for _ in range(self.relax_passes):
            moved = dense.relax_pass(*args, path, self.step)
            if len(path) > 2:
                keep = np.empty(len(path), dtype=np.int64)
                path = path[keep[: dense.needed_vertices(*args, path, self.step, keep)]]
            if not moved:
                break
        return path

    @staticmethod
    def _pull_candidates(p: np.ndarray, mid: np.ndarray) -> np.ndarray:
        """``p + alpha (mid - p)`` for alpha = 1, 1/2, 1/4, 1/8, up to the first that is
        ``numpy.allclose`` to ``p`` (excluded)."""
        out = []
        for alpha in (1.0, 0.5, 0.25, 0.125):
            cand = p + alpha * (mid - p)
            if np.all(np.abs(cand - p) <= 1e-8 + 1e-5 * np.abs(p)):  # numpy.allclose
                break
            out.append(cand)
        return np.array(out)

    def _needed(self, path: np.ndarray, checker) -> list[int]:
        """Indices of the vertices to keep: greedily, a vertex goes when the last kept one
        sees the next one. Tests of consecutive vertices (the usual case) run in one batch."""
        seen = self._segments_valid(path[:-2], path[2:], checker)  # k - 1 sees k + 1
        keep = [0]
        for k in range(1, len(path) - 1):
            if keep[-1] == k - 1:
                visible = seen[k - 1]
            else:
                visible = self._segments_valid(path[keep[-1]], path[k + 1 : k + 2], checker)[0]
            if not visible:
                keep.append(k)
        keep.append(len(path) - 1)
        return keep

    def _cut_corners(self, path: np.ndarray, checker) -> np.ndarray:
        """Shorten the path by cutting its corners where the cut stays clear.

        Each round replaces every interior vertex ``p`` (neighbours ``a``, ``b``) by the two
        points ``p + f (a - p)`` and ``p + f (b - p)`` for the largest fraction ``f`` in
        :attr:`CUTS` whose cut segment is valid; a cut can only shorten the path (triangle
        inequality), and rounds of cuts approach the curved boundary of the obstacle that a
        grid path only touches at its vertices. Cuts are checked densely at a quarter of
        ``step`` against the margin grown by the largest clearance change between two samples
        (``(l1 + 2 l2) h / 2`` for a joint step ``h``), so a cut is clear everywhere, not
        only at its samples.
        """
        arm = checker.arm
        h = self.step * self.CUT_STEP_FRACTION
        strict = checker.tightened(0.5 * (arm.link1 + 2.0 * arm.link2) * h)
        for _ in range(self.refine_rounds):
            inner = np.arange(1, len(path) - 1)
            if not inner.size:
                break
            cut_a, cut_b, done = self._corner_cuts(path, strict, h)
            if not done.any():
                break
            pieces = [path[:1]]
            for i in range(inner.size):
                pieces.append(np.array([cut_a[i], cut_b[i]]) if done[i] else path[inner[i]][None])
            pieces.append(path[-1:])
            path = np.concatenate(pieces)
        return path

    def _corner_cuts(self, path: np.ndarray, strict, h: float):
        """One round's cuts of the interior vertices of ``path``: the two ends of each
        vertex's largest valid cut (checked every ``h`` [rad] by ``strict``), (m - 2, 2)
        each, and which vertices have one. Compiled, corner by corner in one kernel
        (:func:`~sharedtable.sim.planning.dense.corner_cuts`, the same floats and choices)."""
        p = path[1:-1]
        cut_a, cut_b = p.copy(), p.copy()
        done = np.zeros(len(p), dtype=bool)
        if kernels.compiled():
            arm, lim = strict.arm.kernel_args, strict.dense_limits
            dense.corner_cuts(arm, *strict.dense_args, lim, np.ascontiguousarray(path),
                              self.CUTS, h, cut_a, cut_b, done)  # fmt: skip
            return cut_a, cut_b, done
        inner = np.arange(1, len(path) - 1)
        # The largest cut of every corner first (it usually holds after the first round), then
        # every smaller one of the corners it did not suit, in one batch (they are short: a
        # call per fraction costs more); each corner takes its largest valid cut.
        for group in (self.CUTS[:1], self.CUTS[1:]):
            todo = np.flatnonzero(~done)
            if not todo.size:
                break
            f = np.array(group)[:, None, None]
            k = inner[todo]
            a = path[k] + f * (path[k - 1] - path[k])  # (fractions, corners, 2)
            b = path[k] + f * (path[k + 1] - path[k])
            ok = self._segments_valid(a.reshape(-1, 2), b.reshape(-1, 2), strict, step=h)
            ok = ok.reshape(len(group), todo.size)
            hit = ok.any(0)
            best = np.argmax(ok, axis=0)[hit]  # the first valid fraction, largest first
            cut_a[todo[hit]] = a[best, np.flatnonzero(hit)]
            cut_b[todo[hit]] = b[best, np.flatnonzero(hit)]
            done[todo[hit]] = True
        return cut_a, cut_b, done
