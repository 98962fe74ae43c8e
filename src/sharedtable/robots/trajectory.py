"""Time-parameterised joint trajectories under a joint speed and acceleration limit.

A dense joint path ``q_0 .. q_N`` (rad) is parameterised by its max-norm arc length
``s`` (``ds = max_j |dq_j|``), so that ``|dq_j / ds| <= 1`` on every segment and a path speed
``s' <= v_max`` keeps every joint at or below ``v_max`` [rad/s]. The path speed profile is the
time-optimal one for ``|s''| <= a_max`` [rad/s^2] starting and ending at rest, found by the
classic forward-backward pass on the nodes (``v_{k+1}^2 <= v_k^2 + 2 a_max ds_k`` both ways,
``v_k <= v_max``); each segment is then traversed at constant path acceleration, taking
``dt_k = 2 ds_k / (v_k + v_{k+1})``. The acceleration bound applies to the path parameter, so
to the leading joint; the curvature term of the other joints is neglected (the paths here are
dense samples of straight Cartesian lines, whose joint directions change slowly).

Between nodes the trajectory is interpolated linearly, so a segment's joint speed is its mean
``|dq_j| / dt_k <= v_max``: the limit holds on every sample (``tests/robots/``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sharedtable.errors import SharedTableError


@dataclass(frozen=True)
class JointTrajectory:
    """Joint positions at times.

    Attributes:
        t_s: (N,) [s] non-decreasing, from 0.
        q_rad: (N, J) [rad].
    """

    t_s: np.ndarray
    q_rad: np.ndarray

    @property
    def duration_s(self) -> float:
        """[s] time from the first to the last node."""
        return float(self.t_s[-1]) if len(self.t_s) else 0.0

    @property
    def start(self) -> np.ndarray:
        return self.q_rad[0]

    @property
    def end(self) -> np.ndarray:
        return self.q_rad[-1]

    def sample(self, t_s: float) -> np.ndarray:
        """[rad] joint positions at time ``t_s`` (clamped to the trajectory's span)."""
        if t_s <= 0 or len(self.t_s) == 1:
            return self.q_rad[0].copy()
        if t_s >= self.duration_s:
            return self.q_rad[-1].copy()
        k = int(np.searchsorted(self.t_s, t_s, side="right")) - 1
        dt = self.t_s[k + 1] - self.t_s[k]
        u = 0.0 if dt <= 0 else (t_s - self.t_s[k]) / dt
        return self.q_rad[k] + u * (self.q_rad[k + 1] - self.q_rad[k])

    def remaining_path(self, t_s: float) -> np.ndarray:
        """The path still to go from time ``t_s``: the position then, and every later node."""
        k = int(np.searchsorted(self.t_s, t_s, side="right"))
        return np.vstack([self.sample(t_s)[None], self.q_rad[k:]])

    def joint_speeds(self) -> np.ndarray:
        """(N-1, J) [rad/s] mean joint speed on each segment (0 on zero-time segments)."""
        dq = np.abs(np.diff(self.q_rad, axis=0))
        dt = np.diff(self.t_s)[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(dt > 0, dq / np.where(dt > 0, dt, 1.0), 0.0)


def time_parameterise(
    q_path: np.ndarray, max_speed_rad_s: float, max_accel_rad_s2: float
) -> JointTrajectory:
    """The time-optimal trajectory along ``q_path`` (N, J) [rad], from rest to rest.

    Raises:
        SharedTableError: a non-positive or non-finite limit.
    """
    if not (math.isfinite(max_speed_rad_s) and max_speed_rad_s > 0):
        raise SharedTableError(f"joint speed limit must be positive, got {max_speed_rad_s!r}")
    if not (math.isfinite(max_accel_rad_s2) and max_accel_rad_s2 > 0):
        raise SharedTableError(
            f"joint acceleration limit must be positive, got {max_accel_rad_s2!r}"
        )
    q = np.asarray(q_path, float)
    n = len(q)
    if n < 2:
        return JointTrajectory(np.zeros(max(n, 1)), q.reshape(max(n, 1), -1))
    ds = np.abs(np.diff(q, axis=0)).max(axis=1)
    v = np.full(n, max_speed_rad_s)
    v[0] = v[-1] = 0.0
    for k in range(n - 1):  # forward: accelerate from rest
        v[k + 1] = min(v[k + 1], math.sqrt(v[k] ** 2 + 2 * max_accel_rad_s2 * ds[k]))
    for k in range(n - 2, -1, -1):  # backward: decelerate to rest
        v[k] = min(v[k], math.sqrt(v[k + 1] ** 2 + 2 * max_accel_rad_s2 * ds[k]))
    vsum = v[:-1] + v[1:]
    with np.errstate(divide="ignore", invalid="ignore"):
        dt = np.where(ds > 0, 2 * ds / np.where(vsum > 0, vsum, 1.0), 0.0)
    # A segment between two rest nodes (only when the whole path is one segment) takes the
    # rest-to-rest time: trapezoidal, or triangular (2 sqrt(ds / a)) when too short to cruise.
    lone = (ds > 0) & (vsum == 0)
    a, vm = max_accel_rad_s2, max_speed_rad_s
    dt[lone] = np.where(ds[lone] >= vm * vm / a, ds[lone] / vm + vm / a, 2 * np.sqrt(ds[lone] / a))
    return JointTrajectory(np.concatenate([[0.0], np.cumsum(dt)]), q)
