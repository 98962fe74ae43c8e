"""Collision maps of the exact planner's grid, cached per obstacle pose.

A *constraint* is ``(arm, other, q_other, margin)``: the arm must stay ``margin`` [m] clear of
``other`` frozen at ``q_other`` [rad] (exact floats). Its collision map over the grid is
``node_distance(...) - radii >= margin``, computed exactly as the checker's vectorised clearance
would (bit-identical, tested), though only where the margin makes a node's distance matter
(:class:`PoseDistances`). Two caches make repeated queries cheap:

* :func:`pose_distances` per obstacle pose (the margin is applied afterwards, so the relaxed
  margins of one pose share it): the human standing still through a dwell while the robot
  re-plans, and the human's rest pose, which never moves, are computed once;
* :func:`grid_map` per set of constraints (a checker's ``key``; several are combined by AND):
  the free nodes and the connected components of the free graph, so a query with no path is
  rejected without a search, and (on first use) lower bounds of the nodes' slacks.
"""

from __future__ import annotations

import functools
from bisect import bisect_left
from dataclasses import dataclass

import numpy as np

from sharedtable import kernels
from sharedtable.geometry import ArmGeometry, segment_distance_to_links
from sharedtable.sim.planning import dense
from sharedtable.sim.planning.cache import LruCache
from sharedtable.sim.planning.grid import ConfigGrid, config_grid, grid_links

Constraint = tuple[ArmGeometry, ArmGeometry, tuple[float, float], float]

_DISTANCES: LruCache[PoseDistances] = LruCache("node distances", 128)  # <= 76 kB each
_MAPS: LruCache[GridMap] = LruCache("grid maps", 64)  # ~190 kB each

# [m] how far the row bound of :class:`PoseDistances` is lowered for round-off (the bound and
# the exact kernel's floats are each within about 1e-15 m of the true distances).
_BOUND_SLACK_M = 1e-9


class PoseDistances:
    """Centre-line distances [m] from ``arm`` at the grid nodes to ``other`` frozen at
    ``q_other``, computed row by row only where a margin needs them.

    Row ``i`` of the grid (one ``q1``) has one elbow and one link-1 segment; its link-2
    segments all start at that elbow, so none is nearer the obstacle than the elbow's distance
    minus the link-2 length. A row whose link 1 is clear by the margin and whose elbow bound
    is clear by the margin plus :data:`_BOUND_SLACK_M` is free at every node without its
    link-2 distances (most rows: the obstacle is far from most of the arm's sweep); a row
    whose link 1 is not clear is blocked at every node. Only the other rows' link-2 distances
    are computed, by the same kernel, so :meth:`free` is bit for bit
    ``node_distance - radii >= margin`` of the full computation (tested).

    Attributes:
        link1: (n,) exact link-1 distance per row [m] (the least over the obstacle's links).
        elbow_bound: (n,) lower bound of every link-2 distance of the row [m].
    """

    def __init__(
        self, arm: ArmGeometry, other: ArmGeometry, q_other: tuple[float, float], n: int
    ) -> None:
        self.arm, self.other, self.n = arm, other, n
        self._links = grid_links(arm, n)
        # The obstacle's two links (5, 2 links): start x, y, direction x, y [m] and squared
        # length [m^2], from the scalar FK (whose floats are the vectorised FK's: tested).
        pts = other.points(float(q_other[0]), float(q_other[1]))  # base, elbow, hand
        d = [(b[0] - a[0], b[1] - a[1]) for a, b in zip(pts[:2], pts[1:], strict=True)]
        rows = [[p[0] for p in pts[:2]], [p[1] for p in pts[:2]], [v[0] for v in d],
                [v[1] for v in d], [v[0] * v[0] + v[1] * v[1] for v in d]]  # fmt: skip
        self._obstacle = np.array(rows)
        self.link1 = segment_distance_to_links(*self._links.link1, self._obstacle)
        # Exact link-2 distances of the rows computed (``_done``); the others are never read, so
        # left unset (filling 74 kB cost a third of the whole set-up).
        self._link2 = np.empty((n, n))
        self._done = np.zeros(n, dtype=bool)
        self._radii = arm.radius + other.radius
        # [m] how far link 2 moves at most from a row's node to the next (and_free_nodes)
        lim = arm.q2_limits
        self._node_step_m = arm.link2 * ((lim[1] - lim[0]) / (n - 1)) * (1.0 + 1e-6)

    @functools.cached_property
    def elbow_bound(self) -> np.ndarray:
        """(n,) the rows' lower bounds of their link-2 distances [m] (on first use: a query
        answered by :func:`rows_apart` needs only :attr:`link1`)."""
        n, obstacle = self.n, self._obstacle
        (ex, ey), _, _ = self._links.link2  # link-2 starts: the elbows (2, n*n), one per row
        if kernels.compiled():  # one pass, the same floats
            out = np.empty(n)
            elbow_bounds(n, ex, ey, obstacle, self.arm.link2, _BOUND_SLACK_M, out)
            return out
        q0, d2, e = obstacle[:2, :, None], obstacle[2:4, :, None], obstacle[4][:, None]
        ex, ey = ex[::n] - q0[0], ey[::n] - q0[1]  # (2 links, n)
        t = np.clip((ex * d2[0] + ey * d2[1]) / e, 0.0, 1.0)
        elbow = np.hypot(ex - t * d2[0], ey - t * d2[1]).min(0)
        return elbow - self.arm.link2 - _BOUND_SLACK_M

    def free(self, margin: float) -> np.ndarray:
        """Mask (n*n,) of the nodes clear of the obstacle by ``margin`` [m]."""
        n, rr = self.n, self._radii
        row_clear = self.link1 - rr >= margin
        sure = row_clear & (self.elbow_bound - rr >= margin)
        doubt = row_clear & ~sure
        self._compute_rows(np.flatnonzero(doubt & ~self._done))
        free = np.repeat(sure, n).reshape(n, n)
        free[doubt] = self._link2[doubt] - rr >= margin
        return free.ravel()

    def free_into(self, margin: float, out: np.ndarray) -> None:
        """``out &= free(margin)`` (``out`` (n*n,) bool), by the compiled kernel
        :func:`and_free_nodes` (the same floats and mask as :meth:`free`)."""
        p0, d1, a = self._links.link2
        and_free_nodes(
            self.n, self.link1, self.elbow_bound, self._radii, margin, self._done, self._link2,
            p0, d1, a, self._obstacle, self._node_step_m, out,
        )  # fmt: skip

    def blocked_rows(self, margin: float) -> np.ndarray:
        """Mask (n,) of the rows whose link 1 is not clear by ``margin`` [m]: every node of
        such a row is blocked (the rule of :meth:`free`)."""
        return ~(self.link1 - self._radii >= margin)

    def lower(self) -> np.ndarray:
        """(n*n,) lower bounds [m] of the node distances, within round-off of them in the rows
        computed so far (elsewhere the elbow bound stands for link 2)."""
        link2 = np.where(self._done[:, None], self._link2, self.elbow_bound[:, None])
        return np.minimum(self.link1[:, None], link2).ravel()

    def _compute_rows(self, rows: np.ndarray) -> None:
        """Exact link-2 distances of ``rows``, as the full-grid kernel computes them."""
        if not rows.size:
            return
        n = self.n
        idx = (rows[:, None] * n + np.arange(n)).ravel()
        part = tuple(v[..., idx] for v in self._links.link2)
        self._link2[rows] = segment_distance_to_links(*part, self._obstacle).reshape(-1, n)
        self._done[rows] = True


def pose_distances(
    arm: ArmGeometry, other: ArmGeometry, q_other: tuple[float, float], n: int
) -> PoseDistances:
    """The :class:`PoseDistances` of ``arm`` to ``other`` at ``q_other`` on the ``n`` grid,
    cached per ``(arm, other, q_other, n)`` (the relaxed margins of one pose share it)."""
    key = (arm, other, (float(q_other[0]), float(q_other[1])), n)
    return _DISTANCES.get(key, lambda: PoseDistances(*key))


def free_nodes(constraint: Constraint, n: int) -> np.ndarray:
    """Mask (n*n,) of the grid nodes clear of one constraint's obstacle by its margin."""
    arm, other, q_other, margin = constraint
    return pose_distances(arm, other, q_other, n).free(margin)


@dataclass(frozen=True, eq=False)
class GridMap:
    """The free configuration space of one set of constraints, on one grid (read-only).

    Attributes:
        grid: the grid.
        free: (n*n,) nodes clear of every constraint.
        labels: (n*n,) connected component of every free node in the free graph (0: not free).
        slack_bound: (n*n,) lower bounds [m] of every node's slack, the least over the
            constraints of clearance minus margin (on first use too; round-off aside, see
            :meth:`PoseDistances.lower`).
    """

    grid: ConfigGrid
    free: np.ndarray
    labels: np.ndarray
    constraints: tuple[Constraint, ...]

    @functools.cached_property
    def slack_bound(self) -> np.ndarray:
        n = self.grid.n
        if kernels.compiled():  # one pass per constraint, the same floats
            out = np.empty(n * n)
            for k, (arm, other, q_other, margin) in enumerate(self.constraints):
                d = pose_distances(arm, other, q_other, n)
                slack_bounds_into(n, d.link1, d.elbow_bound, d._done, d._link2,
                                  arm.radius + other.radius, margin, k == 0, out)  # fmt: skip
            out.flags.writeable = False
            return out
        out = None
        for arm, other, q_other, margin in self.constraints:
            lower = pose_distances(arm, other, q_other, n).lower()
            slack = lower - (arm.radius + other.radius) - margin
            out = slack if out is None else np.minimum(out, slack)
        out.flags.writeable = False
        return out

    @functools.cached_property
    def row_slack_bound(self) -> np.ndarray:
        """(n,) per grid row a lower bound [m] of its nodes' slacks, no higher than their
        :attr:`slack_bound`: the least over the constraints of the row's link-1 distance or
        elbow bound (which bounds every link-2 distance of the row), less the radii and the
        margin (the compiled search's, :func:`~sharedtable.sim.planning.exact.grid_chain`)."""
        out = None
        for arm, other, q_other, margin in self.constraints:
            d = pose_distances(arm, other, q_other, self.grid.n)
            slack = np.minimum(d.link1, d.elbow_bound) - (arm.radius + other.radius) - margin
            out = slack if out is None else np.minimum(out, slack)
        out.flags.writeable = False
        return out

    def connected(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Does some free node of ``a`` share a connected component with some of ``b``?"""
        labels = self.labels
        return not set(labels[a].tolist()).isdisjoint(labels[b].tolist())


def _compute_grid_map(key: tuple[Constraint, ...], n: int) -> GridMap:
    arm = key[0][0]
    grid = config_grid(tuple(map(tuple, arm.limits)), n)
    # Every grid move passes through cells that link its ends by unit steps (grid.MOVES), so
    # the free graph's components are the 4-connected components of the free cells.
    # Interpreted, ndimage labels them (about 0.1 ms, ten times faster than csgraph on the unit
    # edges; its import, about 0.14 s once per process, is repaid after a few dozen episodes);
    # compiled, :func:`four_labels` (the same labels, in about half the time, no import).
    if kernels.compiled():  # one pass per constraint (the same mask), one for the labels
        free = np.ones(n * n, dtype=bool)
        for arm_, other, q_other, margin in key:
            pose_distances(arm_, other, q_other, n).free_into(margin, free)
        labels = np.empty(n * n, dtype=np.int32)
        four_labels(n, free, labels)
    else:
        free = free_nodes(key[0], n)
        for constraint in key[1:]:
            free = free & free_nodes(constraint, n)
        from scipy.ndimage import label

        labels = label(free.reshape(n, n), structure=_FOUR)[0].ravel()
    for arr in (free, labels):
        arr.flags.writeable = False
    return GridMap(grid, free, labels, key)


_FOUR = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]])  # 4-connectivity


def four_labels(n, free, out) -> int:
    """The 4-connected components of the free nodes ``free`` (n*n,) of an ``n`` x ``n`` grid
    into ``out`` (n*n,) int32, and how many (a kernel): 0 where not free, else 1, 2, ... in
    the order of each component's first node in raster order, which is how
    ``scipy.ndimage.label`` numbers them (the same labels, tested).

    By runs: each row's maximal runs of free nodes are joined with the runs of the row above
    that share a column with them (union-find, the smaller root kept); the components are
    then numbered in the order of their first runs (a component's first node in raster
    order starts its first run), and the runs written out."""
    start = np.empty(n * n // 2 + n, dtype=np.int64)  # each run's first node, raster order
    stop = np.empty(n * n // 2 + n, dtype=np.int64)  # and one past its last
    parent = np.empty(n * n // 2 + n, dtype=np.int32)
    runs = 0
    above0 = above1 = 0  # the runs of the row above: indices above0 .. above1 - 1
    for i in range(n):
        row0 = runs
        j = 0
        while j < n:
            if not free[i * n + j]:
                j += 1
                continue
            a = j
            while j < n and free[i * n + j]:
                j += 1
            start[runs], stop[runs], parent[runs] = i * n + a, i * n + j, runs
            for r in range(above0, above1):  # those above sharing a column with a .. j - 1
                ra, rb = start[r] - (i - 1) * n, stop[r] - (i - 1) * n
                if ra < j and a < rb:
                    x, y = _root(parent, r), _root(parent, runs)
                    if x < y:
                        parent[y] = x
                    elif y < x:
                        parent[x] = y
            runs += 1
        above0, above1 = row0, runs
    final = np.zeros(runs, dtype=np.int32)
    count = 0
    for r in range(runs):
        root = _root(parent, r)
        if final[root] == 0:
            count += 1
            final[root] = count
        final[r] = final[root]
    for k in range(n * n):
        out[k] = 0
    for r in range(runs):
        for k in range(start[r], stop[r]):
            out[k] = final[r]
    return count


def _root(parent, x) -> int:
    """The root of ``x`` in the union-find forest ``parent`` (halving the path)."""
    while parent[x] != x:
        parent[x] = parent[parent[x]]
        x = parent[x]
    return x


def and_free_nodes(n, link1, elbow_bound, rr, margin, done, link2, p0, d1, a, obstacle,
                   node_step_m, out):  # fmt: skip
    """:meth:`PoseDistances.free` ANDed into ``out`` (n*n,), row by row (a kernel): a row whose
    link 1 is not clear is blocked, one whose elbow bound is clear is free, and the others'
    link-2 distances decide node by node; ``rr``: the radii sum [m]; the rest as
    :class:`PoseDistances` holds them.

    Those distances are taken from ``link2`` (n, n) where computed already (``done`` (n,)),
    else traced along the row: along a row only the hand turns about the elbow, so from one
    node to the next no point of link 2 moves farther than ``node_step_m`` [m] (the link-2
    length times the grid's ``q2`` spacing, with a relative margin of 1e-6), and a node whose
    distance clears (or misses) the margin by more than ``k`` such steps (plus
    :data:`_BOUND_SLACK_M` for round-off) decides the next ``k`` nodes the same way without
    their distances: the mask the computed distances give (tested)."""
    for i in range(n):
        if not link1[i] - rr >= margin:
            for j in range(n):
                out[i * n + j] = False
        elif not elbow_bound[i] - rr >= margin:
            if done[i]:
                for j in range(n):
                    if not link2[i, j] - rr >= margin:
                        out[i * n + j] = False
                continue
            j = 0
            while j < n:
                k = i * n + j
                d = dense.to_links(p0[0, k], p0[1, k], d1[0, k], d1[1, k], a[k], obstacle)
                blocked = not d - rr >= margin
                gap = abs(d - rr - margin) - _BOUND_SLACK_M
                ahead = gap / node_step_m if gap > 0.0 else 0.0
                last = n - 1 if ahead >= n else min(n - 1, j + int(ahead))
                if blocked:
                    for m in range(j, last + 1):
                        out[i * n + m] = False
                j = last + 1


def elbow_bounds(n, ex, ey, obstacle, link2, slack, out) -> None:
    """:attr:`PoseDistances.elbow_bound` into ``out`` (n,), row by row (a kernel, the floats
    of numpy's rule): each row's elbow (``ex[i * n]``, ``ey[i * n]`` [m]) to the nearer of the
    obstacle's two links (``obstacle`` (5, 2) as :class:`PoseDistances` holds it), less the
    link-2 length and ``slack`` [m]."""
    for i in range(n):
        least = 0.0
        for k in range(2):
            x = ex[i * n] - obstacle[0, k]
            y = ey[i * n] - obstacle[1, k]
            t = (x * obstacle[2, k] + y * obstacle[3, k]) / obstacle[4, k]
            t = 1.0 if t > 1.0 else (t if t > 0.0 else 0.0)  # numpy.clip of a finite t
            d = np.hypot(x - t * obstacle[2, k], y - t * obstacle[3, k])  # the C library's
            if k == 0 or d < least:
                least = d
        out[i] = least - link2 - slack


def slack_bounds_into(n, link1, elbow_bound, done, link2, rr, margin, first, out) -> None:
    """One constraint's part of :attr:`GridMap.slack_bound` (a kernel, numpy's floats): per
    node, the lower bound of its distance (:meth:`PoseDistances.lower`) less the radii sum
    ``rr`` and ``margin`` [m], into ``out`` (n*n,) if ``first``, else the least of it and
    ``out``."""
    for i in range(n):
        for j in range(n):
            v = link2[i, j] if done[i] else elbow_bound[i]
            low = link1[i] if link1[i] < v else v
            s = low - rr - margin
            if first or s < out[i * n + j]:
                out[i * n + j] = s


kernels.register(
    globals(), ("and_free_nodes", "elbow_bounds", "slack_bounds_into", "four_labels", "_root")
)


def rows_apart(key: tuple[Constraint, ...], n: int, a: np.ndarray, b: np.ndarray) -> bool:
    """Does a blocked row of the constraints ``key`` on the ``n`` grid lie between every node
    of ``a`` and every node of ``b`` (outside the blocked rows)? Then no free node of ``a``
    shares a component with one of ``b`` (:meth:`GridMap.connected` is False), without the
    map: a row whose link 1 is not clear (:meth:`PoseDistances.blocked_rows`) is a wall
    across the grid, which no 4-connected path of free nodes crosses. (A blocked human's
    retries are mostly such queries: the robot's arm cuts the human's free space in two.)"""
    walls, wall = _WALLS.get((key, n), lambda: _walls(key, n))
    # A free row's number: how many walls lie before it (rows between the same two walls
    # share it).
    sides = [
        {bisect_left(walls, r) for r in set((x // n).tolist()) if r not in wall} for x in (a, b)
    ]
    return not sides[0] & sides[1]


_WALLS: LruCache[tuple[list[int], frozenset[int]]] = LruCache("blocked rows", 256)


def checker_rows_apart(checker, n: int, a: np.ndarray, b: np.ndarray) -> bool:
    """:func:`rows_apart` of a checker's constraints (its ``key``). Compiled, in one kernel on
    the constraints as the scalar kernels take them (:func:`walls_between`, the same rows and
    floats): no :class:`PoseDistances` is built for a query this answers (most are new
    obstacle poses: the other arm has moved)."""
    if kernels.compiled():
        p0, d1, sq = grid_links(checker.arm, n).link1
        return walls_between(n, p0, d1, sq, checker.kernel_obstacles, a, b)
    return rows_apart(checker.key, n, a, b)


def walls_between(n, p0, d1, sq, obstacles, a, b) -> bool:
    """:func:`rows_apart` as a kernel. The walls are the grid rows whose link 1 (``p0``,
    ``d1`` (2, n) [m] and ``sq`` (n,) [m^2], as :class:`~sharedtable.sim.planning.grid.GridLinks`
    holds it) is not clear of some obstacle (``obstacles``: per obstacle its two links, the
    radii sum and the margin, as :func:`sharedtable.kernels.obstacles_slack` takes them) by
    its margin: the floats and rule of :meth:`PoseDistances.blocked_rows` (the link-1
    distance of :func:`sharedtable.kernels.distances_to_links`). The nodes ``a`` and ``b``
    are apart when no free row of ``a``'s lies between the same two walls as a free row of
    ``b``'s."""
    side = np.empty(n, dtype=np.int64)
    walls = wall_sides(p0, d1, sq, obstacles, 0, n - 1, side)
    seen = np.zeros(walls + 1, dtype=np.bool_)
    for x in a:
        if side[x // n] >= 0:
            seen[side[x // n]] = True
    for x in b:
        if side[x // n] >= 0 and seen[side[x // n]]:
            return False
    return True


def wall_sides(p0, d1, sq, obstacles, lo, hi, side) -> int:
    """Into ``side`` (``hi - lo + 1``,): for each grid row ``lo .. hi`` (its link 1, as
    :func:`walls_between` takes it) -1 if it is a wall, else how many walls lie between row
    ``lo`` and it; returns how many walls there are (a kernel, the rule and floats of
    :func:`walls_between`)."""
    walls = 0
    for i in range(lo, hi + 1):
        px, py, ux, uy, ua = p0[0, i], p0[1, i], d1[0, i], d1[1, i], sq[i]
        wall = False
        for k in range(len(obstacles)):
            o = obstacles[k]
            d = kernels.segment_distance_pre(px, py, ux, uy, ua, o[0], o[1], o[2], o[3], o[4])
            x = kernels.segment_distance_pre(px, py, ux, uy, ua, o[5], o[6], o[7], o[8], o[9])
            if not (x if x < d else d) - o[10] >= o[11]:
                wall = True
        if wall:
            walls += 1
            side[i - lo] = -1
        else:
            side[i - lo] = walls
    return walls


kernels.register(globals(), ("walls_between", "wall_sides"))


def _walls(key: tuple[Constraint, ...], n: int) -> tuple[list[int], frozenset[int]]:
    """The rows of the ``n`` grid that some constraint of ``key`` blocks wholly
    (:meth:`PoseDistances.blocked_rows`), increasing, and as a set (the same rows)."""
    blocked = None
    for arm, other, q_other, margin in key:
        rows = pose_distances(arm, other, q_other, n).blocked_rows(margin)
        blocked = rows if blocked is None else blocked | rows
    walls = np.flatnonzero(blocked).tolist()
    return walls, frozenset(walls)


def grid_map(key: tuple[Constraint, ...], n: int) -> GridMap:
    """The :class:`GridMap` of the constraints ``key`` (a checker's ``key``), cached."""
    return _MAPS.get((key, n), lambda: _compute_grid_map(key, n))


def has_grid_map(key: tuple[Constraint, ...], n: int) -> bool:
    """Is the :class:`GridMap` of ``key`` on the ``n`` grid cached?"""
    return (key, n) in _MAPS
