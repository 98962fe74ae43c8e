"""Collision maps of the exact planner's grid, cached per obstacle pose.

A *constraint* is ``(arm, other, q_other, margin)``: the arm must stay ``margin`` [m] clear of
``other`` frozen at ``q_other`` [rad] (exact floats). Its collision map over the grid is
``node_distance(...) - radii >= margin``, computed exactly as the checker's vectorised clearance
would (bit-identical, tested). Two caches make repeated queries cheap:

* :func:`node_distances` per obstacle pose (the margin is applied afterwards, so the relaxed
  margins of one pose share it): the human standing still through a dwell while the robot
  re-plans, and the human's rest pose, which never moves, are computed once;
* :func:`grid_map` per set of constraints (a checker's ``key``; several are combined by AND):
  the free nodes and the connected components of the free graph, so a query with no path is
  rejected without a search, and (on first use) the free edges and the CSR row pointers.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from sharedtable.geometry import ArmGeometry, segment_distance_pre
from sharedtable.sim.planning.cache import LruCache
from sharedtable.sim.planning.grid import ConfigGrid, config_grid, grid_links

Constraint = tuple[ArmGeometry, ArmGeometry, tuple[float, float], float]

_DISTANCES: LruCache[np.ndarray] = LruCache("node distances", 128)  # 74 kB each
_MAPS: LruCache[GridMap] = LruCache("grid maps", 64)  # ~190 kB each


def _compute_node_distances(
    arm: ArmGeometry, other: ArmGeometry, q_other: tuple[float, float], n: int
) -> np.ndarray:
    links = grid_links(arm, n)
    seg_s, seg_e = other.segments(np.asarray(q_other, dtype=float))
    out = None
    for q0, q1 in zip(seg_s, seg_e, strict=True):  # the obstacle's two links
        d2 = q1 - q0
        e = np.sum(d2 * d2)
        per_row = segment_distance_pre(*links.link1, q0, d2, e)
        d = np.minimum(np.repeat(per_row, n), segment_distance_pre(*links.link2, q0, d2, e))
        out = d if out is None else np.minimum(out, d)
    out.flags.writeable = False
    return out


def node_distances(
    arm: ArmGeometry, other: ArmGeometry, q_other: tuple[float, float], n: int
) -> np.ndarray:
    """Centre-line distance [m] from ``arm`` at every grid node to ``other`` at ``q_other``.

    (n*n,) read-only, cached per ``(arm, other, q_other, n)``; subtract both capsule radii for
    the clearance.
    """
    key = (arm, other, (float(q_other[0]), float(q_other[1])), n)
    return _DISTANCES.get(key, lambda: _compute_node_distances(*key))


def free_nodes(constraint: Constraint, n: int) -> np.ndarray:
    """Mask (n*n,) of the grid nodes clear of one constraint's obstacle by its margin."""
    arm, other, q_other, margin = constraint
    return node_distances(arm, other, q_other, n) - (arm.radius + other.radius) >= margin


@dataclass(frozen=True, eq=False)
class GridMap:
    """The free configuration space of one set of constraints, on one grid (read-only).

    Attributes:
        grid: the grid.
        free: (n*n,) nodes clear of every constraint.
        labels: (n*n,) connected component of every free node in the free graph (0: not free).
        keep: (E,) grid edges between free nodes, passing only through free nodes (computed
            on first use: only a query that gets past the component test searches).
        indptr: (n*n + 1,) CSR row pointers of the kept edges (on first use too).
    """

    grid: ConfigGrid
    free: np.ndarray
    labels: np.ndarray

    @functools.cached_property
    def keep(self) -> np.ndarray:
        keep = self.grid.edges_free(self.free)
        keep.flags.writeable = False
        return keep

    @functools.cached_property
    def indptr(self) -> np.ndarray:
        indptr = self.grid.indptr(self.keep)
        indptr.flags.writeable = False
        return indptr

    def connected(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Does some free node of ``a`` share a connected component with some of ``b``?"""
        return bool(np.intersect1d(self.labels[a], self.labels[b]).size)


def _compute_grid_map(key: tuple[Constraint, ...], n: int) -> GridMap:
    from scipy.ndimage import label

    arm = key[0][0]
    grid = config_grid(tuple(map(tuple, arm.limits)), n)
    free = free_nodes(key[0], n)
    for constraint in key[1:]:
        free = free & free_nodes(constraint, n)
    # Every grid move passes through cells that link its ends by unit steps (grid.MOVES), so
    # the free graph's components are the 4-connected components of the free cells. (ndimage
    # labels them in 0.05 ms, ten times faster than csgraph on the unit edges; its import,
    # about 0.14 s once per process, is repaid after a few dozen episodes.)
    labels = label(free.reshape(n, n), structure=[[0, 1, 0], [1, 1, 1], [0, 1, 0]])[0].ravel()
    for arr in (free, labels):
        arr.flags.writeable = False
    return GridMap(grid, free, labels)


def grid_map(key: tuple[Constraint, ...], n: int) -> GridMap:
    """The :class:`GridMap` of the constraints ``key`` (a checker's ``key``), cached."""
    return _MAPS.get((key, n), lambda: _compute_grid_map(key, n))
