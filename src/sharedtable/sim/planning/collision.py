"""Collision checking of one arm against the other arm frozen in place (capsules, inflated).

A checker is a pure function of its :attr:`~ArmObstacleChecker.key` (the arms, the obstacle's
configuration and the margin, exact floats): the exact planner caches collision maps and
results by it (:mod:`sharedtable.sim.planning.maps`).
"""

from __future__ import annotations

import functools
import math
from typing import Protocol, runtime_checkable

import numpy as np

from sharedtable import kernels
from sharedtable.geometry import ArmGeometry, arm_links, segment_distance_to_links
from sharedtable.sim.planning import dense
from sharedtable.sim.planning.cache import LruCache
from sharedtable.sim.planning.maps import Constraint

# [m] bound on the difference between the scalar and the vectorised clearance (both exact to
# about 1e-16 m): a start this far beyond the margin is beyond it in both.
_ROUND_OFF_M = 1e-9


@runtime_checkable
class StateChecker(Protocol):
    """What every state-validity checker provides to the planners and the simulator (one arm's
    configurations against an obstacle; :class:`ArmObstacleChecker` and :class:`AllOf`)."""

    arm: ArmGeometry
    margin: float  # [m] required clearance
    kernel_obstacles: tuple  # the constraints as :mod:`sharedtable.kernels` takes them
    kernel_limits: tuple[float, float, float, float]  # [rad] the arm's joint limits
    dense_args: tuple  # the constraints as :mod:`sharedtable.sim.planning.dense` takes them
    dense_limits: tuple[float, float, float, float]  # [rad] the limits of :meth:`valid_many`

    def key(self) -> tuple:
        """Hashable identity of the constraint (the planners' cache key)."""

    def relaxed_for(self, q_start: np.ndarray) -> StateChecker:
        """The checker with its margin relaxed to a start configuration's clearance."""

    def clearance(self, q: np.ndarray) -> np.ndarray:
        """[m] clearance of configurations (..., 2)."""

    def valid_many(self, q: np.ndarray) -> np.ndarray:
        """Mask of valid configurations (..., 2)."""

    def slack(self, q0: float, q1: float) -> float:
        """[m] clearance minus margin at one configuration (>= 0: valid)."""

    def valid(self, q0: float, q1: float) -> bool:
        """Is one configuration valid?"""

    def path_valid(self, path: np.ndarray, step: float) -> bool:
        """Is a piecewise-linear joint path valid, checked every ``step`` [rad]?"""

    def segment_valid(self, qa: np.ndarray, qb: np.ndarray, step: float) -> bool:
        """Is the straight joint segment ``qa -> qb`` valid (exact, by safe stepping)?"""


class ArmObstacleChecker:
    """Is a configuration of ``arm`` clear of ``other`` (at ``q_other``) by ``margin`` [m]?

    Clearance is surface to surface between the link capsules. A start configuration that is
    already closer than ``margin`` is handled by :meth:`relaxed_for`.
    """

    def __init__(self, arm: ArmGeometry, other: ArmGeometry, q_other: np.ndarray, margin: float):
        self.arm = arm
        self.other = other
        self.q_other = np.asarray(q_other, dtype=float)
        self.margin = float(margin)
        q0, q1 = self.q_other.tolist()  # plain floats
        # The obstacle's base, elbow and hand [m] by the scalar FK (the same floats as
        # ``other.fk``, whose cosines are the C library's: tested).
        pts = other.points(q0, q1)
        self._obs_links = arm_links(pts)  # the obstacle's links, plain floats
        self._obs_flat = (*self._obs_links[0], *self._obs_links[1])
        self._arm_args = arm.kernel_args
        self._rr = arm.radius + other.radius
        (lo0, hi0), (lo1, hi1) = arm.q1_limits, arm.q2_limits
        self._lim = (float(lo0), float(hi0), float(lo1), float(hi1))
        self._key = ((arm, other, (q0, q1), self.margin),)
        # Scalar clearances [m] computed so far, by configuration: a query evaluates its start
        # and goal more than once (relaxing the margin, testing the goal, stepping the
        # straight line from the start, once per goal), and its relaxed or tightened twins
        # share them (the clearance does not depend on the margin).
        self._clearances: dict[tuple[float, float], float] = {}
        # Its twins by margin [m] (:meth:`_with_margin`), which share those clearances.
        self._twins: dict[float, ArmObstacleChecker] = {}

    _CLEARANCES_KEPT = 64  # scalar clearances remembered per obstacle pose at most
    _TWINS_KEPT = 64  # twins by margin remembered per checker at most

    @property
    def key(self) -> tuple[Constraint, ...]:
        """The constraints this checker enforces: ``((arm, other, q_other, margin),)``."""
        return self._key

    @functools.cached_property
    def _lim_tol(self) -> tuple[np.ndarray, np.ndarray]:
        """The bounds [rad] :meth:`~sharedtable.geometry.ArmGeometry.within_limits` compares
        with: the joint limits widened by 1e-12 rad."""
        lim = self.arm.limits
        return lim[:, 0] - 1e-12, lim[:, 1] + 1e-12

    @functools.cached_property
    def kernel_obstacles(self) -> tuple[tuple[float, ...], ...]:
        """The constraint as :func:`sharedtable.kernels.obstacles_slack` takes it (made on
        first use; then an instance attribute)."""
        return (kernels.obstacle_row(self._obs_links, self._rr, self.margin),)

    @property
    def kernel_limits(self) -> tuple[float, float, float, float]:
        """The joint limits [rad] as the kernels take them: q1 low, high, q2 low, high."""
        return self._lim

    @functools.cached_property
    def _obs_np(self) -> np.ndarray:
        """The obstacle's two links for :func:`segment_distance_to_links`, (5, 2 links): start x,
        y [m], direction x, y [m] and squared length [m^2] (the scalar links' floats, which
        are those of the vectorised FK and ``numpy.sum`` of the squared directions: tested)."""
        return np.array([list(column) for column in zip(*self._obs_links, strict=True)])

    @functools.cached_property
    def dense_args(self) -> tuple:
        """The constraint as :func:`sharedtable.sim.planning.dense.segments_valid` takes it:
        the arm's radius, the obstacle's links (1, 5, 2), its radius (1,) and the margin (1,)
        [m]."""
        return (self.arm.radius, self._obs_np[None], np.array([self.other.radius]),
                np.array([self.margin]))  # fmt: skip

    @functools.cached_property
    def dense_limits(self) -> tuple[float, float, float, float]:
        """The joint limits [rad] :meth:`valid_many` compares with, as the kernels take them."""
        lo, hi = self._lim_tol
        return (float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1]))

    def relaxed_for(self, q_start: np.ndarray) -> ArmObstacleChecker:
        """The documented start rule: if the start is closer than the margin, the margin shrinks
        to the start's own clearance (minus 1 mm, not below 0), so the arm may move anywhere
        that is no closer than it already is.

        A start clear of the margin by more than round-off is recognised by the scalar
        :meth:`clearance_at`; only a start near or inside the margin pays for the vectorised
        :meth:`clearance`, which sets the relaxed margin exactly as it always did.
        """
        q0, q1 = float(q_start[0]), float(q_start[1])
        if self.clearance_at(q0, q1) >= self.margin + _ROUND_OFF_M:
            return self
        c = self._clearance_of(q0, q1)
        if c >= self.margin:
            return self
        return self._with_margin(max(0.0, c - 1e-3))

    def tightened(self, delta: float) -> ArmObstacleChecker:
        """The same constraint with the margin grown by ``delta`` [m]."""
        return self._with_margin(self.margin + delta)

    def _with_margin(self, margin: float) -> ArmObstacleChecker:
        """The same obstacle with another margin [m], sharing the clearances computed; made
        once per margin (a checker is a pure function of its key)."""
        twin = self._twins.get(margin)
        if twin is None:
            twin = ArmObstacleChecker(self.arm, self.other, self.q_other, margin)
            twin._clearances = self._clearances
            if len(self._twins) < self._TWINS_KEPT:
                self._twins[margin] = twin
        return twin

    def clearance(self, q: np.ndarray) -> np.ndarray:
        """Clearance [m] for configurations (..., 2) (vectorised): exactly
        :func:`~sharedtable.geometry.capsule_clearance` against the obstacle (tested), by the
        precomputed-segment kernel with the obstacle's links prepared once and the arm's
        links written coordinate first straight from its forward kinematics (the operations
        of :meth:`~sharedtable.geometry.ArmGeometry.fk`, so the same floats)."""
        q = np.asarray(q, dtype=float)
        flat = q.reshape(-1, 2)
        k = len(flat)
        arm = self.arm
        a1 = arm.heading + flat[:, 0]
        a2 = a1 + flat[:, 1]
        # Starts and directions (2 xy, 2 links, k) [m] of the arm's links, as (2, 2k).
        p0 = np.empty((2, 2, k))
        d1 = np.empty((2, 2, k))
        for c, (b, trig) in enumerate(zip(arm.base_xy, (np.cos, np.sin), strict=True)):
            elbow = b + arm.link1 * trig(a1)
            hand = elbow + arm.link2 * trig(a2)
            p0[c, 0] = b
            p0[c, 1] = elbow
            d1[c, 0] = elbow - b
            d1[c, 1] = hand - elbow
        p0, d1 = p0.reshape(2, 2 * k), d1.reshape(2, 2 * k)
        a = d1[0] * d1[0] + d1[1] * d1[1]
        dist = segment_distance_to_links(p0, d1, a, self._obs_np)
        dist = np.minimum(dist[:k], dist[k:])  # the nearer of the arm's two links
        return (dist - arm.radius - self.other.radius).reshape(q.shape[:-1])

    def _clearance_of(self, q0: float, q1: float) -> float:
        """:meth:`clearance` [m] of one configuration, its floats (compiled: in one kernel,
        :func:`~sharedtable.sim.planning.dense.clearance_to`, tested)."""
        if kernels.compiled():
            return dense.clearance_to(self._arm_args, self.arm.radius, self._obs_np,
                                      self.other.radius, q0, q1)  # fmt: skip
        return float(self.clearance(np.array([q0, q1])))

    def clearance_at(self, q0: float, q1: float) -> float:
        """Clearance [m] of one configuration, in plain Python: the scalar twin of
        :meth:`clearance` (equal to round-off, about 1e-16 m)."""
        known = self._clearances.get((q0, q1))
        if known is not None:
            return known
        c = kernels.arm_to_links_distance(*self._arm_args, q0, q1, *self._obs_flat) - self._rr
        if len(self._clearances) < self._CLEARANCES_KEPT:
            self._clearances[(q0, q1)] = c
        return c

    def valid_many(self, q: np.ndarray) -> np.ndarray:
        """Mask of configurations (..., 2) inside the limits and clear by ``margin``
        (:meth:`~sharedtable.geometry.ArmGeometry.within_limits`, its bounds prepared once)."""
        q = np.asarray(q, dtype=float)
        lo, hi = self._lim_tol
        return np.all((q >= lo) & (q <= hi), axis=-1) & (self.clearance(q) >= self.margin)

    def slack(self, q0: float, q1: float) -> float:
        """Clearance minus margin [m] at one configuration, in plain Python (>= 0: valid);
        -inf outside the joint limits."""
        lo0, hi0, lo1, hi1 = self._lim
        if not (lo0 <= q0 <= hi0 and lo1 <= q1 <= hi1):
            return -math.inf
        return self.clearance_at(q0, q1) - self.margin

    def valid(self, q0: float, q1: float) -> bool:
        """Scalar validity (fast for OMPL callbacks)."""
        return self.slack(q0, q1) >= 0.0

    def path_valid(self, path: np.ndarray, step: float) -> bool:
        """True when every straight joint-space segment of ``path`` is valid, checked every
        ``step`` [rad] (max-norm)."""
        return bool(np.all(self.valid_many(densify(path, step))))

    def segment_valid(self, qa: np.ndarray, qb: np.ndarray, step: float) -> bool:
        """True when the straight segment qa -> qb is valid; see :func:`segment_valid`."""
        return segment_valid(self, qa, qb, step)


_CHECKERS: LruCache[ArmObstacleChecker] = LruCache("obstacle checkers", 256)


def obstacle_checker(
    arm: ArmGeometry, other: ArmGeometry, q_other: tuple[float, float], margin: float
) -> ArmObstacleChecker:
    """The :class:`ArmObstacleChecker` of ``arm`` against ``other`` at ``q_other`` [rad] by
    ``margin`` [m], cached by that key: a checker is a pure function of it, and one pose is
    asked about again and again (the robot re-plans every ``replan_wait_s`` while the human
    dwells; the human backs off from a robot held by its monitor), so its prepared obstacle
    and remembered clearances are reused."""
    key = (arm, other, (float(q_other[0]), float(q_other[1])), float(margin))
    return _CHECKERS.get(key, lambda: ArmObstacleChecker(arm, other, np.array(key[2]), margin))


class AllOf:
    """Several obstacle constraints at once (same arm): valid only where all are.

    Used for the robot's keep-out of the human's rest pose: the robot never plans a motion that
    its own safety monitor would stop against a human at rest (no deadlock by construction).
    """

    def __init__(self, checkers: list[ArmObstacleChecker]) -> None:
        self.checkers = checkers
        self.arm = checkers[0].arm
        self.margin = checkers[0].margin
        self._key = tuple(k for c in checkers for k in c.key)

    @property
    def key(self) -> tuple[Constraint, ...]:
        """Every member's constraints, in order (see :attr:`ArmObstacleChecker.key`)."""
        return self._key

    @functools.cached_property
    def kernel_obstacles(self) -> tuple[tuple[float, ...], ...]:
        """Every member's constraint, in order, for :func:`sharedtable.kernels.obstacles_slack`
        (made on first use, as :attr:`ArmObstacleChecker.kernel_obstacles`)."""
        return tuple(row for c in self.checkers for row in c.kernel_obstacles)

    @property
    def kernel_limits(self) -> tuple[float, float, float, float]:
        return self.checkers[0].kernel_limits

    @functools.cached_property
    def dense_args(self) -> tuple:
        """Every member's constraint, in order (see :attr:`ArmObstacleChecker.dense_args`)."""
        parts = [c.dense_args for c in self.checkers]
        return (parts[0][0], *(np.concatenate([p[k] for p in parts]) for k in (1, 2, 3)))

    @property
    def dense_limits(self) -> tuple[float, float, float, float]:
        return self.checkers[0].dense_limits

    def relaxed_for(self, q_start: np.ndarray) -> AllOf:
        """Every member relaxed for ``q_start``; this checker itself when none changes."""
        relaxed = [c.relaxed_for(q_start) for c in self.checkers]
        if relaxed == self.checkers:  # members compare by identity: none changed
            return self
        return all_of(relaxed)

    def tightened(self, delta: float) -> AllOf:
        return all_of([c.tightened(delta) for c in self.checkers])

    def clearance(self, q: np.ndarray) -> np.ndarray:
        return self.checkers[0].clearance(q)

    def valid_many(self, q: np.ndarray) -> np.ndarray:
        """Each member checks only the configurations the ones before it found valid (the
        same mask: every configuration's validity is its own)."""
        q = np.asarray(q, dtype=float)
        flat = q.reshape(-1, 2)
        out = self.checkers[0].valid_many(flat)
        for c in self.checkers[1:]:
            todo = np.flatnonzero(out)
            if not todo.size:
                break
            out[todo] = c.valid_many(flat[todo])
        return out.reshape(q.shape[:-1])

    def slack(self, q0: float, q1: float) -> float:
        """The least member slack [m] (kept first when equal, as ``min`` does)."""
        first, *rest = self.checkers
        least = first.slack(q0, q1)
        for c in rest:
            s = c.slack(q0, q1)
            if s < least:
                least = s
        return least

    def valid(self, q0: float, q1: float) -> bool:
        return self.slack(q0, q1) >= 0.0

    def path_valid(self, path: np.ndarray, step: float) -> bool:
        return bool(np.all(self.valid_many(densify(path, step))))

    def segment_valid(self, qa: np.ndarray, qb: np.ndarray, step: float) -> bool:
        return segment_valid(self, qa, qb, step)


_ALL_OF: LruCache[AllOf] = LruCache("combined checkers", 256)


def all_of(checkers: list[ArmObstacleChecker]) -> AllOf:
    """The :class:`AllOf` of ``checkers``, one per list of member objects (cached by their
    identities, which the cached value keeps alive): its prepared kernel arguments are
    reused while the members are (:func:`obstacle_checker` caches those)."""
    return _ALL_OF.get(tuple(map(id, checkers)), lambda: AllOf(list(checkers)))


def segment_valid(
    checker, qa: np.ndarray, qb: np.ndarray, step: float, start_slack: float | None = None
) -> bool:
    """Is the straight joint segment qa -> qb valid? Exact, by safe stepping
    (:func:`sharedtable.kernels.segment_valid`: from a configuration with slack ``s``, the
    next ``s / L`` of the segment is certainly valid; steps of at least ``step`` [rad]).
    ``start_slack``: ``checker.slack`` at ``qa``, if the caller has it (segments from one
    start)."""
    return kernels.segment_valid(
        checker.arm.kernel_args,
        checker.kernel_limits,
        checker.kernel_obstacles,
        float(qa[0]),
        float(qa[1]),
        float(qb[0]),
        float(qb[1]),
        step,
        math.nan if start_slack is None else start_slack,
    )


def densify(path: np.ndarray, step: float) -> np.ndarray:
    """Points along a piecewise-linear joint path, at most ``step`` [rad] apart (max-norm)."""
    path = np.asarray(path, dtype=float)
    if len(path) < 2:
        return path
    out = [path[:1]]
    for a, b in zip(path[:-1], path[1:], strict=True):
        n = max(1, math.ceil(float(np.max(np.abs(b - a))) / step))
        t = np.arange(1, n + 1)[:, None] / n
        out.append(a + (b - a) * t)
    return np.concatenate(out)


def path_cost(path: np.ndarray) -> float:
    """Joint-space path length [rad] (Euclidean; the cost all planners minimise)."""
    path = np.asarray(path, dtype=float)
    if len(path) < 2:
        return 0.0
    return float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
