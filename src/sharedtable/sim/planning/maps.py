"""Collision maps of the exact planner's grid, cached per obstacle pose.

A *constraint* is ``(arm, other, q_other, margin)``: the arm must stay ``margin`` [m] clear of
``other`` frozen at ``q_other`` [rad] (exact floats). Its collision map over the grid is
``node_distance(...) - radii >= margin``, computed exactly as the checker's vectorised clearance
would (bit-identical, tested). Two caches make repeated queries cheap:

* :func:`node_distances` per obstacle pose (the margin is applied afterwards, so the relaxed
  margins of one pose share it): the human standing still through a dwell while the robot
  re-plans, and the human's rest pose, which never moves, are computed once;
* :func:`grid_map` per set of constraints (a checker's ``key``; several are combined by AND):
  the free nodes, the free edges, the CSR row pointers of the free graph and its connected
  components, so a query with no path is rejected without a search.
"""

from __future__ import annotations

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
        keep: (E,) grid edges between free nodes, passing only through free nodes.
        indptr: (n*n + 1,) CSR row pointers of the kept edges.
        labels: (n*n,) connected component of every node in the free graph.
    """

    grid: ConfigGrid
    free: np.ndarray
    keep: np.ndarray
    indptr: np.ndarray
    labels: np.ndarray

    def connected(self, a: np.ndarray, b: np.ndarray) -> bool:
        """Does some node of ``a`` share a connected component with some node of ``b``?"""
        return bool(np.intersect1d(self.labels[a], self.labels[b]).size)


def _compute_grid_map(key: tuple[Constraint, ...], n: int) -> GridMap:
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    arm = key[0][0]
    grid = config_grid(tuple(map(tuple, arm.limits)), n)
    free = free_nodes(key[0], n)
    for constraint in key[1:]:
        free = free & free_nodes(constraint, n)
    keep = grid.edges_free(free)
    size = n * n
    indptr = grid.indptr(keep)
    graph = csr_matrix((grid.ew[keep], grid.ej[keep], indptr), shape=(size, size))
    _, labels = connected_components(graph, directed=False)
    for arr in (free, keep, indptr, labels):
        arr.flags.writeable = False
    return GridMap(grid, free, keep, indptr, labels)


def grid_map(key: tuple[Constraint, ...], n: int) -> GridMap:
    """The :class:`GridMap` of the constraints ``key`` (a checker's ``key``), cached."""
    return _MAPS.get((key, n), lambda: _compute_grid_map(key, n))
