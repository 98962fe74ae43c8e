"""IK goals of a moving phase, with everything that depends only on (arm, hand position)
computed once per process.

A phase's goals are every joint-space representative of a hand position: each IK branch
(:meth:`~sharedtable.geometry.ArmGeometry.ik`) with its windings
(:meth:`~sharedtable.geometry.ArmGeometry.ik_variants`), ordered by a rule that depends on the
arm's current configuration. The IK solutions, their windings, their elbow depths and which of
them coincide are pure functions of the arm and the hand position, so they are cached
(:func:`ik_table`); only the ordering is computed per query, in plain floats with the same
arithmetic as the numpy rule it replaces, so the goals are the same arrays in the same order
(tested against :func:`reference_goals` and :func:`reference_rest_goals`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from sharedtable import kernels
from sharedtable.geometry import ArmGeometry
from sharedtable.sim.planning.cache import LruCache

CHOOSE_TOLERANCE_M = 0.05  # [m] ``ArmGeometry.choose_ik``'s default elbow-depth tolerance
_ATOL, _RTOL = 1e-8, 1e-5  # numpy.allclose's defaults


@dataclass(frozen=True)
class IkTable:
    """The IK of one hand position for one arm, prepared for ordering."""

    sols: tuple[tuple[float, float], ...]  # IK branches, as ``ArmGeometry.ik`` returns them
    depth_choice: int | None  # branch chosen by elbow depth alone (None: ask the reference)
    others: tuple[tuple[int, ...], ...]  # per branch i: the branches not allclose to it
    variants: tuple[tuple[tuple[float, float], ...], ...]  # per branch: its windings


def _allclose(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """``numpy.allclose(a, b)`` of two finite 2-vectors."""
    return all(abs(x - y) <= _ATOL + _RTOL * abs(y) for x, y in zip(a, b, strict=True))


@functools.lru_cache(maxsize=4096)
def ik_table(arm: ArmGeometry, x: float, y: float) -> IkTable:
    """The cached IK table of hand position ``(x, y)`` [m] for ``arm``."""
    arrays = arm.ik((x, y))
    sols = tuple((float(q[0]), float(q[1])) for q in arrays)
    choice = None
    if len(sols) == 1:
        choice = 0
    elif len(sols) == 2:
        d0, d1 = (arm.elbow_depth(q) for q in arrays)
        if abs(d0 - d1) >= CHOOSE_TOLERANCE_M:
            choice = 0 if d0 < d1 else 1
    others = tuple(
        tuple(j for j in range(len(sols)) if not _allclose(sols[j], sols[i]))
        for i in range(len(sols))
    )
    variants = tuple(tuple((float(v[0]), float(v[1])) for v in arm.ik_variants(q)) for q in arrays)
    return IkTable(sols, choice, others, variants)


def _nearest(sols, indices, ref: tuple[float, float]) -> int:
    """The first of ``indices`` nearest ``ref`` (``min`` by ``numpy.sum((q - ref) ** 2)``)."""
    best, best_d = -1, 0.0
    for i in indices:
        a, b = sols[i][0] - ref[0], sols[i][1] - ref[1]
        d = a * a + b * b
        if best < 0 or d < best_d:
            best, best_d = i, d
    return best


def phase_goals(arm: ArmGeometry, xy: np.ndarray, q_now: tuple[float, float]) -> list[np.ndarray]:
    """The goals of a reach or carry to hand position ``xy`` [m] from ``q_now`` [rad]: the
    preferred branch (:meth:`ArmGeometry.choose_ik` with ``q_now`` as reference) first, then the
    other; within each branch its windings, the one nearest the current ``q1`` first.

    The goals are read-only arrays, remembered per ``(arm, xy, q_now)``: an arm that waits
    for a blocked motion asks for the same goals again on every retry."""
    return list(phase_goal_rows(arm, float(xy[0]), float(xy[1]), q_now))


def phase_goal_rows(arm: ArmGeometry, x: float, y: float, q_now: tuple[float, float]) -> np.ndarray:
    """:func:`phase_goals` of the hand position ``(x, y)`` [m] as one read-only (k, 2) array
    [rad], a goal per row (the planners' input), remembered likewise."""
    key = (arm, x, y, float(q_now[0]), float(q_now[1]))
    return _GOALS.get(key, lambda: _readonly(_phase_goals(arm, x, y, q_now)))


# phase_goals' answers (a planning cache: cleared with the others, counted by cache_stats)
_GOALS: LruCache[np.ndarray] = LruCache("phase goals", 4096)


def _readonly(goals: list) -> np.ndarray:
    rows = np.array(goals, dtype=float).reshape(len(goals), 2)
    rows.flags.writeable = False
    return rows


def _phase_goals(arm: ArmGeometry, x: float, y: float, q_now) -> list:
    """:func:`phase_goals` computed, for the hand position ``(x, y)`` [m]: each goal a pair
    of floats (or an array, out of reach) [rad]."""
    table = ik_table(arm, x, y)
    if not table.sols:  # out of reach: fails as it always did
        return reference_goals(arm, np.array([x, y]), q_now)
    pref = table.depth_choice
    if pref is None:
        pref = _nearest(table.sols, range(len(table.sols)), q_now)
    goals = []
    q1 = q_now[0]
    for i in (pref, *table.others[pref]):
        goals += sorted(table.variants[i], key=lambda v: abs(v[0] - q1))
    return goals


@functools.lru_cache(maxsize=256)
def _rest_variants(arm: ArmGeometry, rest: tuple[float, float]) -> tuple[tuple[float, ...], ...]:
    hand = arm.hand(np.array(rest))
    return tuple((float(v[0]), float(v[1])) for s in arm.ik(hand) for v in arm.ik_variants(s))


def rest_goals(
    arm: ArmGeometry, rest: tuple[float, float], q_now: tuple[float, float]
) -> list[np.ndarray]:
    """The rest hand position on every branch and winding, nearest ``q_now`` first (squared
    joint distance; ties keep the IK order)."""
    return list(rest_goal_rows(arm, rest, q_now))


def rest_goal_rows(
    arm: ArmGeometry, rest: tuple[float, float], q_now: tuple[float, float]
) -> np.ndarray:
    """:func:`rest_goals` as one (k, 2) array [rad], a goal per row."""

    def d2(v):
        a, b = v[0] - q_now[0], v[1] - q_now[1]
        return a * a + b * b

    return np.array(sorted(_rest_variants(arm, rest), key=d2), dtype=float).reshape(-1, 2)


def clear_rows(arm, q1, q2, radius, other, other_radius, goals, clear_m, out) -> None:
    """Into ``out`` (k,): is ``other`` (its five floats, capsule radius ``other_radius`` [m])
    at each row of ``goals`` (k, 2) [rad] clear of ``arm`` at ``(q1, q2)`` by more than
    ``clear_m`` [m]? (A kernel: :func:`~sharedtable.geometry.arm_clearance`'s floats.)"""
    for i in range(len(goals)):
        d = kernels.arm_distance(arm[0], arm[1], arm[2], arm[3], arm[4], q1, q2, other[0],
                                 other[1], other[2], other[3], other[4], goals[i, 0],
                                 goals[i, 1])  # fmt: skip
        out[i] = d - radius - other_radius > clear_m


kernels.register(globals(), ("clear_rows",))


# ----------------------------------------------------------- the rules as first written
def reference_goals(
    arm: ArmGeometry, xy: np.ndarray, q_now: tuple[float, float]
) -> list[np.ndarray]:
    """:func:`phase_goals` computed from scratch with numpy (the reference it is tested on)."""
    q = np.array(q_now)
    pref = arm.choose_ik(xy, reference=q)
    sols = [pref] + [s for s in arm.ik(xy) if not np.allclose(s, pref)]
    goals = []
    for s in sols:
        goals += sorted(arm.ik_variants(s), key=lambda v: abs(v[0] - q[0]))
    return goals


def reference_rest_goals(
    arm: ArmGeometry, rest: tuple[float, float], q_now: tuple[float, float]
) -> list[np.ndarray]:
    """:func:`rest_goals` computed from scratch with numpy (the reference it is tested on)."""
    q = np.array(q_now)
    hand = arm.hand(np.array(rest))
    goals = [v for s in arm.ik(hand) for v in arm.ik_variants(s)]
    return sorted(goals, key=lambda v: float(np.sum((v - q) ** 2)))
