"""The exact planner's configuration-space grid: nodes, 16-connected edges, link segments.

Node ``i * n + j`` is the configuration ``(q1_i, q2_j)`` [rad] of ``n`` evenly spaced values per
joint over the joint limits. Edges are stored once per unordered pair, sorted by (source,
destination); the exact planner's search (:mod:`~sharedtable.sim.planning.search`) walks the
same 16 moves from each node.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from sharedtable.geometry import ArmGeometry

# 16-connected moves (unit, diagonal, knight), each with the cells it passes through: an edge
# is used only when its end cells and those intermediate cells are free (no corner cutting).
# Start, passed-through cells and end are always linked by unit steps (tested), so the free
# graph's connected components are those of the free cells under 4-connectivity.
MOVES = {
    (1, 0): [],
    (0, 1): [],
    (1, 1): [(1, 0), (0, 1)],
    (1, -1): [(1, 0), (0, -1)],
    (2, 1): [(1, 0), (1, 1)],
    (1, 2): [(0, 1), (1, 1)],
    (2, -1): [(1, 0), (1, -1)],
    (1, -2): [(0, -1), (1, -1)],
}


@dataclass(frozen=True, eq=False)
class ConfigGrid:
    """Nodes and edges of an ``n`` x ``n`` grid over the joint limits (arrays read-only).

    Attributes:
        n: cells per joint.
        nodes: (n*n, 2) configurations [rad].
        cell: (2,) grid spacing per joint [rad].
        ei, ej: (E,) edge end nodes, sorted by (ei, ej).
        ew: (E,) edge lengths [rad].
        via: (E, 2) nodes an edge passes through (padded with ``ei``).
        axes: the ``n`` values of each joint [rad] (``nodes[i * n + j] == (axes[0][i],
            axes[1][j])``).
        order: (E,) for each edge, its position in generation order (move by move, row-major).
    """

    n: int
    nodes: np.ndarray
    cell: np.ndarray
    ei: np.ndarray
    ej: np.ndarray
    ew: np.ndarray
    via: np.ndarray
    axes: tuple[np.ndarray, np.ndarray]
    order: np.ndarray

    def near(self, q: np.ndarray, reach: np.ndarray) -> np.ndarray:
        """The nodes (increasing) within ``reach`` (2,) [rad] of ``q`` along each joint
        (read-only; remembered per ``(q, reach)``: the planner asks about the same ends again
        and again, once per goal and per retry)."""
        key = (float(q[0]), float(q[1]), float(reach[0]), float(reach[1]))
        memo = self._near_memo
        nodes = memo.get(key)
        if nodes is None:
            i, j = self._within(0, key[0], key[2]), self._within(1, key[1], key[3])
            nodes = np.array([a * self.n + b for a in i for b in j], dtype=np.intp)
            nodes.flags.writeable = False
            if len(memo) >= self._NEAR_KEPT:
                memo.clear()
            memo[key] = nodes
        return nodes

    _NEAR_KEPT = 4096  # answers of :meth:`near` remembered at most (then forgotten at once)

    @functools.cached_property
    def _near_memo(self) -> dict[tuple[float, float, float, float], np.ndarray]:
        return {}

    def _within(self, k: int, x: float, reach: float) -> list[int]:
        """The indices of the values of joint ``k``'s axis within ``reach`` [rad] of ``x``:
        ``abs(value - x) <= reach`` (the floats of numpy's elementwise test), tested only
        in the window of indices that the grid's spacing allows, plus one on either side."""
        axis, lo, cell = self._axes_lists[k], self._axes_lists[k][0], float(self.cell[k])
        if not (abs(x) < 1e6 and reach < 1e6):  # far off, or not finite: test every value
            first, last = 0, self.n
        else:
            first = max(0, math.floor((x - reach - lo) / cell) - 1)
            last = min(self.n, math.ceil((x + reach - lo) / cell) + 2)
        return [m for m in range(first, last) if abs(axis[m] - x) <= reach]

    @functools.cached_property
    def _axes_lists(self) -> tuple[list[float], list[float]]:
        return self.axes[0].tolist(), self.axes[1].tolist()

    def edges_free(self, free: np.ndarray) -> np.ndarray:
        """Mask (E,) of edges whose ends and passed-through nodes are all free.

        Computed move by move on shifted views of the (n, n) free image, then put in the
        edges' order (the same mask as indexing ``free`` at ``ei``, ``ej`` and ``via``, tested).
        """
        img = free.reshape(self.n, self.n)
        parts = []
        for (di, dj), mids in MOVES.items():
            i0, j0 = max(0, -di), max(0, -dj)
            ni, nj = self.n - abs(di), self.n - abs(dj)

            def view(oi: int, oj: int, i0=i0, j0=j0, ni=ni, nj=nj) -> np.ndarray:
                return img[i0 + oi : i0 + oi + ni, j0 + oj : j0 + oj + nj]

            mask = view(0, 0) & view(di, dj)
            for mi, mj in mids:
                mask = mask & view(mi, mj)
            parts.append(mask.ravel())
        return np.concatenate(parts)[self.order]


@functools.lru_cache(maxsize=8)
def config_grid(limits: tuple[tuple[float, float], tuple[float, float]], n: int) -> ConfigGrid:
    """The grid of ``n`` nodes per joint over ``limits`` ((lo, hi) per joint [rad])."""
    (lo0, hi0), (lo1, hi1) = limits
    a = np.linspace(lo0, hi0, n)
    b = np.linspace(lo1, hi1, n)
    nodes = np.stack(np.meshgrid(a, b, indexing="ij"), -1).reshape(-1, 2)
    idx = np.arange(n * n).reshape(n, n)
    ii, jj, ww, via = [], [], [], []
    for (di, dj), mids in MOVES.items():
        i0 = np.arange(max(0, -di), n - max(0, di))
        j0 = np.arange(max(0, -dj), n - max(0, dj))
        src = idx[np.ix_(i0, j0)].ravel()
        dst = idx[np.ix_(i0 + di, j0 + dj)].ravel()
        w = float(np.hypot(di * (a[1] - a[0]), dj * (b[1] - b[0])))
        m = [idx[np.ix_(i0 + mi, j0 + mj)].ravel() for mi, mj in mids]
        m += [src] * (2 - len(m))  # pad: the source itself is always checked
        ii.append(src)
        jj.append(dst)
        ww.append(np.full(src.shape, w))
        via.append(np.stack(m, 1))
    ei, ej = np.concatenate(ii), np.concatenate(jj)
    order = np.lexsort((ej, ei))
    arrays = (nodes, ei[order], ej[order], np.concatenate(ww)[order], np.concatenate(via)[order])
    for arr in (*arrays, a, b, order):
        arr.flags.writeable = False
    cell = np.array([a[1] - a[0], b[1] - b[0]])
    return ConfigGrid(n, arrays[0], cell, *arrays[1:], (a, b), order)


@functools.lru_cache(maxsize=8)
def arm_grid(arm: ArmGeometry, n: int) -> tuple[ConfigGrid, np.ndarray]:
    """The ``n`` grid over ``arm``'s joint limits, and how far [rad] along each joint the exact
    planner's search ends look for grid nodes: two cells (and a little; read-only)."""
    lim = arm.limits
    reach = 2.01 * ((lim[:, 1] - lim[:, 0]) / (n - 1))
    reach.flags.writeable = False
    return config_grid(tuple(map(tuple, lim)), n), reach


@dataclass(frozen=True, eq=False)
class GridLinks:
    """An arm's link segments at every grid node, split by what they depend on.

    Link 1 depends on ``q1`` only, so it is kept once per grid row (``n`` segments, repeated
    over the ``n`` values of ``q2``); link 2 at every node (``n*n`` segments). Each is given as
    :func:`~sharedtable.geometry.segment_distance_pre` takes it: start ``p0`` (2, k) [m],
    direction ``d`` (2, k) [m] (coordinate first, contiguous) and squared length ``a`` (k,)
    [m^2].
    """

    n: int
    link1: tuple[np.ndarray, np.ndarray, np.ndarray]
    link2: tuple[np.ndarray, np.ndarray, np.ndarray]


@functools.lru_cache(maxsize=8)
def grid_links(arm: ArmGeometry, n: int) -> GridLinks:
    """The link segments of ``arm`` at the nodes of its ``n`` x ``n`` grid."""
    nodes = config_grid(tuple(map(tuple, arm.limits)), n).nodes
    starts, ends = arm.segments(nodes)  # (n*n, 2 links, 2)
    d = ends - starts
    a = np.sum(d * d, -1)
    link1 = tuple(np.ascontiguousarray(v[::n, 0].T) for v in (starts, d, a))
    link2 = tuple(np.ascontiguousarray(v[:, 1].T) for v in (starts, d, a))
    for arr in (*link1, *link2):
        arr.flags.writeable = False
    return GridLinks(n, link1, link2)
