"""Time parameterisation of joint-space paths under a joint speed limit.

Each straight joint-space segment is traversed at constant joint velocity, with the duration
set by the joint that has farthest to go: ``T = max_i |dq_i| / omega_max``. Acceleration is
not modelled (documented in ``docs/simulation.md``): arms start and stop instantly.
"""

from __future__ import annotations

import math
from bisect import bisect_left

import numpy as np

from sharedtable import kernels


class Trajectory:
    """A piecewise-linear joint path with times.

    The waypoint times are accumulated in plain floats, segment after segment, which is what
    ``numpy.cumsum`` of the segment durations gives (it adds in order).

    Args:
        path: waypoints (k, 2) [rad].
        speed: [rad/s] joint speed limit (same for both joints).
    """

    def __init__(self, path: np.ndarray, speed: float) -> None:
        self.path = np.asarray(path, dtype=float)
        self.speed = speed
        self._p = ps = list(map(tuple, self.path.tolist()))
        t, ts = 0.0, [0.0]
        a0, a1 = ps[0]
        for b0, b1 in ps[1:]:
            t += max(abs(b0 - a0), abs(b1 - a1)) / speed
            ts.append(t)
            a0, a1 = b0, b1
        self._t = ts
        self._kernel_path: tuple | None = None

    @property
    def times(self) -> np.ndarray:
        """[s] the time of each waypoint (k,)."""
        return np.array(self._t)

    @property
    def duration(self) -> float:
        """[s] time to run the whole path."""
        return self._t[-1]

    def at(self, t: float) -> tuple[float, float]:
        """Configuration [rad] at time ``t`` [s] (clamped to the ends)."""
        ts, ps = self._t, self._p
        if t >= ts[-1]:
            return ps[-1]
        if t <= 0.0:
            return ps[0]
        k = bisect_left(ts, t, 1)  # the first waypoint time >= t
        t0, t1 = ts[k - 1], ts[k]
        a = (t - t0) / (t1 - t0) if t1 > t0 else 1.0
        p0, p1 = ps[k - 1], ps[k]
        return (p0[0] + a * (p1[0] - p0[0]), p0[1] + a * (p1[1] - p0[1]))

    def kernel_path(self) -> np.ndarray | tuple:
        """The path as :func:`sharedtable.kernels.path_at` takes it: waypoint times [s] and
        the two joints' waypoints [rad], one row each: a (3, k) array when the kernels are
        compiled (one argument to pass a kernel: less dispatch than three), else a tuple of
        lists of floats (which index fast interpreted)."""
        compiled = kernels.compiled()
        if self._kernel_path is None or self._kernel_path[0] is not compiled:
            if compiled:  # the times and the waypoints' own floats
                path = np.empty((3, len(self._t)))
                path[0] = self._t
                path[1:] = self.path.T
            else:
                path = (self._t, [p[0] for p in self._p], [p[1] for p in self._p])
            self._kernel_path = (compiled, path)
        return self._kernel_path[1]

    def rate_bound(self, w1: float, w2: float, t: float, until: float = math.inf) -> float:
        """The largest ``w1 |dq1/dt| + w2 |dq2/dt|`` on the path from time ``t`` [s] on, up to
        time ``until`` [s] (0 once it has ended): with ``w1 = l1 + l2`` and ``w2 = l2`` [m],
        how fast [m/s] any point of a 2-link arm may move along it."""
        ts, ps = self._t, self._p
        rate = 0.0
        for k in range(max(1, bisect_left(ts, t, 1)), len(ts)):
            if ts[k - 1] >= until:
                break
            dt = ts[k] - ts[k - 1]
            if dt > 0.0:
                (a0, a1), (b0, b1) = ps[k - 1], ps[k]
                rate = max(rate, (w1 * abs(b0 - a0) + w2 * abs(b1 - a1)) / dt)
        return rate
