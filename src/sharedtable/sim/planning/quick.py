"""The exact planner's answers that need no search, for one planar arm against the other, in
one compiled call per phase query.

Most of a simulated episode's planning queries are answered before any grid search: a goal
inside the obstacle (``goal-blocked``), a straight segment that is free (``straight``), or a
wholly blocked grid row between the two ends (``no-path``, :func:`~sharedtable.sim.planning.
maps.walls_between`). With the stochastic human nearly every one of them is asked about a new
obstacle pose (the human has moved), so the results cache cannot serve them, and building the
checkers and cache keys costs more Python than the answer. :func:`first_answer` gives, for a
phase's goals in order, the first goal that is straight, or the first that needs the search,
or that every goal fails without one: the exact planner's own answers (its kernels, the same
floats: tested query by query against :class:`~sharedtable.sim.planning.exact.
ExactGridPlanner`), with the obstacles' links, their margins relaxed for the start
(:meth:`~sharedtable.sim.planning.collision.ArmObstacleChecker.relaxed_for`) and the row
test computed in the kernel. Only a goal that needs the search goes the planner's way, with
its checkers and caches (:class:`QuickAnswers`).

Why a blocked row decides a goal without the map, whichever way the planner would take: a
row whose link 1 is not clear is a wall across the grid, so ends apart by walls lie in
different 4-connected components of the free grid, which the planner's map test rejects
too (:func:`~sharedtable.sim.planning.maps.rows_apart`). Only the rows between the ends'
nearest and farthest rows are computed: the others change no end's side of a wall.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from sharedtable import kernels
from sharedtable.sim.planning import dense, maps
from sharedtable.sim.planning.grid import arm_grid, grid_links

NO_GOAL, STRAIGHT, SEARCH = 0, 1, 2  # what :func:`first_answer` finds
_ROUND_OFF_M = 1e-9  # as :mod:`~sharedtable.sim.planning.collision` relaxes a start
_RELAX_M = 1e-3  # [m] a relaxed margin's distance below the start's clearance


def relaxed_margin(arm, radius, links, other_radius, margin, s0, s1) -> float:
    """[m] ``margin`` relaxed for the start ``(s0, s1)`` [rad], as
    :meth:`~sharedtable.sim.planning.collision.ArmObstacleChecker.relaxed_for` relaxes it:
    unchanged if the start is clear of it (by the scalar clearance, beyond round-off, else by
    the vectorised one's floats), else the start's clearance less 1 mm, not below 0.
    ``links``: the obstacle's two links (10 floats, :func:`sharedtable.kernels.arm_links`)."""
    bx, by, h, l1, l2 = arm
    rr = radius + other_radius
    c = kernels.arm_to_links_distance(
        bx, by, h, l1, l2, s0, s1, links[0], links[1], links[2], links[3], links[4],
        links[5], links[6], links[7], links[8], links[9],
    ) - rr  # fmt: skip
    if c >= margin + _ROUND_OFF_M:
        return margin
    obstacle = np.empty((5, 2))
    for r in range(5):
        obstacle[r, 0] = links[r]
        obstacle[r, 1] = links[5 + r]
    c = dense.clearance_to(arm, radius, obstacle, other_radius, s0, s1)
    if c >= margin:
        return margin
    c -= _RELAX_M
    return c if c > 0.0 else 0.0  # max(0.0, c)


def near_rows(axis, x, reach, cell, n):
    """The first and last index (inclusive; ``last < first``: none) of ``axis``'s values
    within ``reach`` [rad] of ``x`` [rad]: the nodes :meth:`~sharedtable.sim.planning.grid.
    ConfigGrid.near` finds along one joint (its window and its test, the same floats). The
    axis increases, so they are consecutive."""
    lo = axis[0]
    if not (abs(x) < 1e6 and reach < 1e6):
        first, last = 0, n
    else:
        first = max(0, math.floor((x - reach - lo) / cell) - 1)
        last = min(n, math.ceil((x + reach - lo) / cell) + 2)
    a, b = n, -1
    for m in range(first, last):
        if abs(axis[m] - x) <= reach:
            if m < a:
                a = m
            b = m
    return a, b


def ends_apart(n, p0, d1, sq, obstacles, a0, a1, b0, b1) -> bool:
    """:func:`~sharedtable.sim.planning.maps.walls_between` of two ends' near rows
    (``a0..a1``, ``b0..b1``, inclusive; empty when the last is below the first, or when the
    end has no near node along the other joint): does no free row near one end lie between
    the same two walls as a free row near the other? Only the rows from the first to the last
    of them are tested for walls (the same floats and rule)."""
    if a1 < a0 or b1 < b0:
        return True
    lo = a0 if a0 < b0 else b0
    hi = a1 if a1 > b1 else b1
    side = np.empty(hi - lo + 1, dtype=np.int64)  # a free row's walls before it; -1: a wall
    walls = maps.wall_sides(p0, d1, sq, obstacles, lo, hi, side)
    seen = np.zeros(walls + 1, dtype=np.bool_)
    for i in range(a0, a1 + 1):
        if side[i - lo] >= 0:
            seen[side[i - lo]] = True
    for i in range(b0, b1 + 1):
        if side[i - lo] >= 0 and seen[side[i - lo]]:
            return False
    return True


def first_answer(arm, radius, limits, s0, s1, other, other_radius, o0, o1, margin, keep_out,
                 k0, k1, keep_margin, goals, step, n, axes, cell, reach, p0, d1, sq):  # fmt: skip
    """The exact planner's first answer without a search, for ``goals`` in order.

    Args:
        arm: the planning arm's five floats; ``radius`` its capsule radius [m]; ``limits``
            its joint limits ``(q1_lo, q1_hi, q2_lo, q2_hi)`` [rad]; ``(s0, s1)`` its start.
        other: the obstacle arm's five floats, ``other_radius`` [m], at ``(o0, o1)`` [rad],
            to be cleared by ``margin`` [m]; with ``keep_out`` also at ``(k0, k1)`` [rad] by
            ``keep_margin`` [m] (the robot's keep-out of the human at rest).
        goals: (k, 2) [rad]; ``step`` [rad] the planner's dense-check resolution.
        n: grid nodes per joint; ``axes`` (2, n) their values [rad]; ``cell``, ``reach``
            the grid's spacing and its ends' reach per joint [rad]; ``p0``, ``d1``, ``sq`` the
            grid rows' link 1 (:class:`~sharedtable.sim.planning.grid.GridLinks`).

    Returns:
        ``(kind, index, margin)``: :data:`STRAIGHT` and the first goal whose straight segment
        is free, :data:`SEARCH` and the first goal the planner must search for (every goal
        before either is ``goal-blocked`` or ``no-path``), or :data:`NO_GOAL` and -1; and the
        margin of the first constraint, relaxed for the start [m].
    """
    count = 2 if keep_out else 1
    obstacles = np.empty((count, 12))
    for k in range(count):
        q0, q1, m = (o0, o1, margin) if k == 0 else (k0, k1, keep_margin)
        links = kernels.arm_links(other[0], other[1], other[2], other[3], other[4], q0, q1)
        m = relaxed_margin(arm, radius, links, other_radius, m, s0, s1)
        for r in range(10):
            obstacles[k, r] = links[r]
        obstacles[k, 10] = radius + other_radius
        obstacles[k, 11] = m
    a0, a1 = near_rows(axes[0], s0, reach[0], cell[0], n)
    c0, c1 = near_rows(axes[1], s1, reach[1], cell[1], n)
    if c1 < c0:  # no near node along q2: none at all
        a0, a1 = n, -1
    for i in range(len(goals)):
        g0, g1 = goals[i, 0], goals[i, 1]
        if not kernels.obstacles_slack(arm, limits, obstacles, g0, g1) >= 0.0:
            continue
        if kernels.segment_valid(arm, limits, obstacles, s0, s1, g0, g1, step, math.nan):
            return STRAIGHT, i, obstacles[0, 11]
        b0, b1 = near_rows(axes[0], g0, reach[0], cell[0], n)
        c0, c1 = near_rows(axes[1], g1, reach[1], cell[1], n)
        if c1 < c0:
            b0, b1 = n, -1
        if ends_apart(n, p0, d1, sq, obstacles, a0, a1, b0, b1):
            continue
        return SEARCH, i, obstacles[0, 11]
    return NO_GOAL, -1, obstacles[0, 11]


kernels.register(globals(), ("relaxed_margin", "near_rows", "ends_apart", "first_answer"))


class QuickAnswers:
    """:func:`first_answer` for one :class:`~sharedtable.sim.planning.exact.ExactGridPlanner`
    (its grid and dense-check step), with each arm's grid tables prepared once."""

    def __init__(self, grid: int, step: float) -> None:
        self.grid = grid
        self.step = step

    def first(self, arm, q, other, q_other, margin, goals, keep_q=None, keep_margin=0.0):
        """:func:`first_answer` for ``arm`` from ``q`` [rad] against ``other`` at ``q_other``
        by ``margin`` [m] (and at ``keep_q`` by ``keep_margin``, if given), for ``goals``
        ((k, 2) [rad])."""
        return answer(self.query(arm, q, other, margin, goals, keep_q, keep_margin), *q_other)

    def query(self, arm, q, other, margin, goals, keep_q=None, keep_margin=0.0) -> tuple:
        """:meth:`first`'s query with the obstacle's configuration left open: the arguments
        :func:`answer` takes (a tuple the kernels index)."""
        limits, n, axes, cell, reach, p0, d1, sq = arm_tables(arm, self.grid)
        keep = keep_q is not None
        k0, k1 = keep_q if keep else (0.0, 0.0)
        return (arm.kernel_args, arm.radius, limits, q[0], q[1], other.kernel_args,
                other.radius, margin, keep, k0, k1, keep_margin, goals, self.step, n, axes,
                cell, reach, p0, d1, sq)  # fmt: skip


def answer(query, o0, o1):
    """:func:`first_answer` of a :meth:`QuickAnswers.query` with the obstacle arm at
    ``(o0, o1)`` [rad]."""
    return first_answer(
        query[0], query[1], query[2], query[3], query[4], query[5], query[6], o0, o1, query[7],
        query[8], query[9], query[10], query[11], query[12], query[13], query[14], query[15],
        query[16], query[17], query[18], query[19], query[20],
    )  # fmt: skip


kernels.register(globals(), ("answer",))


@functools.lru_cache(maxsize=16)
def arm_tables(arm, n: int) -> tuple:
    """An arm's joint limits [rad] and its ``n`` grid's tables as :func:`first_answer` takes
    them (read-only arrays, made once per process)."""
    g, reach = arm_grid(arm, n)  # the planner's own grid and near reach
    axes = np.ascontiguousarray(np.stack(g.axes))
    cell = g.cell.copy()
    for arr in (axes, cell):
        arr.flags.writeable = False
    (lo0, hi0), (lo1, hi1) = arm.q1_limits, arm.q2_limits
    limits = (float(lo0), float(hi0), float(lo1), float(hi1))
    return (limits, n, axes, cell, reach, *grid_links(arm, n).link1)
