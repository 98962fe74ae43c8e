"""The exact planner's grid search: A* over the free grid that stops at the goal (a kernel).

The graph is the configuration-space grid of :mod:`~sharedtable.sim.planning.grid` (16
moves; a move is usable when its end cells and the cells it passes through are free, and it
is not banned) with a virtual start linked to some nodes and a virtual goal linked to others;
edge lengths are joint-space lengths [rad]. :func:`grid_astar` returns a shortest path from
the virtual start to the virtual goal, or none.

Order among equally short paths (documented, tested): nodes leave the open list in increasing
``(f, h, node)`` (``f = g + h``; ``h`` is the straight joint-space distance to the goal, which
never overestimates the rest of a path; ties: nearer the goal first, then the lower node number
``i * n + j``); a node is reached from the virtual start through its linked nodes in the order
given, and from an expanded node through the 16 moves in the order of
:data:`~sharedtable.sim.planning.grid.MOVES`, each forward then backward; a node's predecessor
changes only for a strictly shorter path. The search stops when the virtual goal leaves the
open list: a search between two nearby nodes (the planner's repair of one edge) explores only
their neighbourhood.

:func:`grid_astar` is plain Python on sequences and floats, compiled by
:func:`sharedtable.kernels.load` with the other kernels; it gives the same answer either way
(tested), on lists interpreted and numpy arrays compiled (each indexes fastest there).
"""

from __future__ import annotations

import functools
import heapq
import math
import threading

import numpy as np

from sharedtable import kernels
from sharedtable.sim.planning.grid import MOVES


@functools.lru_cache(maxsize=8)
def move_table(cell0: float, cell1: float) -> tuple[tuple[tuple[int, ...], ...], tuple[float, ...]]:
    """The 16 moves as :func:`grid_astar` takes them: six rows of 16 cell offsets (``di``,
    ``dj``, and the two cells a move passes through relative to its start, the start itself
    where it passes through none; move ``2k + 1`` is move ``2k`` backwards) and their 16
    lengths [rad] (the grid's edge lengths, the same floats) for cells of ``cell0`` x
    ``cell1`` [rad]."""
    rows, lengths = [], []
    for (di, dj), via in MOVES.items():
        cells = [*via, (0, 0), (0, 0)][:2]
        w = float(np.hypot(di * cell0, dj * cell1))
        rows.append((di, dj, *cells[0], *cells[1]))
        back = [(ci - di, cj - dj) for ci, cj in cells]  # the same cells, seen from the end
        rows.append((-di, -dj, *back[0], *back[1]))
        lengths += [w, w]
    return tuple(zip(*rows, strict=True)), tuple(lengths)


@functools.lru_cache(maxsize=8)
def move_arrays(cell0: float, cell1: float) -> tuple[tuple[np.ndarray, ...], np.ndarray]:
    """:func:`move_table` as the compiled :func:`grid_astar` takes it: six int64 arrays of 16
    offsets and the 16 lengths [rad], made once per cell size (shared: never written; left
    writable, as read-only arrays would compile the search once more for their type)."""
    rows, lengths = move_table(cell0, cell1)
    return tuple(np.array(r, dtype=np.int64) for r in rows), np.array(lengths)


def no_bans(nn: int) -> np.ndarray:
    """A zeroed ban mask (``nn``,) int64 for one query's searches (:func:`grid_astar`'s
    ``banned``): the same array on every call of a thread for a size, zeroed again (a query's
    bans end with it)."""
    banned = _kept(("bans", nn), lambda: np.empty(nn, dtype=np.int64))
    banned.fill(0)
    return banned


def move_between(n: int, a: int, b: int, moves) -> int:
    """The move (0-15 of :func:`move_table`'s ``moves``) from grid node ``a`` to node ``b`` of
    an ``n`` x ``n`` grid, else -1."""
    di, dj = b // n - a // n, b % n - a % n
    for m in range(16):
        if moves[0][m] == di and moves[1][m] == dj:
            return m
    return -1


def work_space(free, arrays: bool) -> tuple:
    """The search state :func:`grid_astar` fills, initialised for the free nodes ``free``
    (n*n,): the path lengths ``g`` [rad] (inf) and predecessors (-1) of the ``n*n + 2`` nodes,
    which are closed (False), the nodes no move enters (``shut``: those not free) and the
    lengths [rad] of their links to the virtual goal (inf); numpy arrays (``arrays``: for the
    compiled kernel, where they are several times faster to make and use than lists) or lists
    (interpreted, where they index fastest).

    The arrays are the same ones on every call of a thread for a grid size, filled anew: a
    search's state is dead when it returns, and filling arrays still in the CPU's caches
    costs a fifth of allocating five new ones of 9,218 items (about 20 against 90-100 us in
    an episode)."""
    nn = len(free)
    if arrays:
        work = kept_arrays(nn)[1:]
        g, pred, closed, shut, to_goal = work
        g.fill(math.inf)
        pred.fill(-1)
        closed.fill(False)
        np.logical_not(free, out=shut)
        to_goal.fill(math.inf)
        return work
    return ([math.inf] * (nn + 2), [-1] * (nn + 2), [False] * (nn + 2),
            [not f for f in free], [math.inf] * nn)  # fmt: skip


def kept_arrays(nn: int) -> tuple[np.ndarray, ...]:
    """The ban mask and the search state of :func:`work_space` (arrays) for ``nn`` grid
    nodes, as kept for this thread, *not* filled: for a kernel that fills them itself
    (:func:`~sharedtable.sim.planning.exact.grid_chain`)."""
    banned = _kept(("bans", nn), lambda: np.empty(nn, dtype=np.int64))
    work = _kept(nn, lambda: (np.empty(nn + 2), np.empty(nn + 2, dtype=np.int64),
                              np.empty(nn + 2, dtype=np.bool_), np.empty(nn, dtype=np.bool_),
                              np.empty(nn)))  # fmt: skip
    return (banned, *work)


_WORK = threading.local()  # per thread, by grid size: the arrays of :func:`work_space`, the bans


def _kept(key, make):
    """This thread's kept value under ``key`` (``make()`` on first use)."""
    kept = _WORK.__dict__
    value = kept.get(key)
    if value is None:
        value = kept[key] = make()
    return value


def grid_astar(n, ax0, ax1, free, banned, moves, lengths, starts, start_w, goals, goal_w, goal0,
               goal1, g, pred, closed, shut, to_goal):  # fmt: skip
    """The grid nodes of a shortest path from the virtual start to the virtual goal, in order
    (a list; empty: none), by the rules of the module docstring.

    Args:
        n: nodes per joint; ``ax0``, ``ax1`` (n,) the joint values [rad].
        free: (n*n,) the free nodes.
        banned: (n*n,) per node a bit mask of the moves not to take from it (bit ``m``: move
            ``m``; an edge is banned both ways).
        moves, lengths: :func:`move_table`.
        starts, start_w: the nodes linked to the virtual start and the links' lengths [rad];
            ``goals``, ``goal_w`` likewise for the goal, which lies at ``(goal0, goal1)``
            [rad].
        g, pred, closed, shut, to_goal: the search's state, as :func:`work_space` makes it
            (filled here: ``shut`` marks the nodes not free or closed, which no move enters).
    """
    nn = n * n
    start, goal = nn, nn + 1
    for k in range(len(goals)):
        to_goal[goals[k]] = goal_w[k]
    mdi, mdj, mai, maj, mbi, mbj = moves
    heap = [(0.0, 0.0, start)]
    heapq.heappop(heap)  # typed by its first item
    for k in range(len(starts)):
        v = starts[k]
        if start_w[k] < g[v]:
            g[v] = start_w[k]
            pred[v] = start
            dx, dy = ax0[v // n] - goal0, ax1[v % n] - goal1
            h = math.sqrt(dx * dx + dy * dy)
            heapq.heappush(heap, (g[v] + h, h, v))
    while len(heap):
        u = heapq.heappop(heap)[2]
        if closed[u]:
            continue
        closed[u] = True
        if u == goal:
            break
        shut[u] = True
        gu = g[u]
        if to_goal[u] < math.inf and gu + to_goal[u] < g[goal]:
            g[goal] = gu + to_goal[u]
            pred[goal] = u
            heapq.heappush(heap, (g[goal], 0.0, goal))
        ui, uj = u // n, u % n
        ban = banned[u]
        for m in range(16):
            vi, vj = ui + mdi[m], uj + mdj[m]
            if not (0 <= vi < n and 0 <= vj < n):
                continue
            v = vi * n + vj
            gv = gu + lengths[m]
            if shut[v] or gv >= g[v] or (ban and (ban >> m) & 1):
                continue
            if not free[(ui + mai[m]) * n + uj + maj[m]]:
                continue
            if not free[(ui + mbi[m]) * n + uj + mbj[m]]:
                continue
            g[v] = gv
            pred[v] = u
            dx, dy = ax0[vi] - goal0, ax1[vj] - goal1
            h = math.sqrt(dx * dx + dy * dy)
            heapq.heappush(heap, (gv + h, h, v))
    chain = [0] * 0
    if closed[goal]:
        v = pred[goal]
        while v != start:
            chain.append(v)
            v = pred[v]
        chain.reverse()
    return chain


kernels.register(globals(), ("grid_astar", "move_between"))
