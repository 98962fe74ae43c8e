"""The simulator's trajectories: the same floats as their numpy definition."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from sharedtable.sim.trajectory import Trajectory


@given(
    st.lists(st.tuples(st.floats(-4, 4), st.floats(-4, 4)), min_size=1, max_size=6),
    st.floats(0.3, 4.0),
    st.lists(st.floats(-0.5, 6.0), min_size=1, max_size=20),
)
def test_trajectory_equals_its_numpy_definition(points, speed, times):
    """Times accumulated by ``numpy.cumsum`` of ``max |dq| / speed``; positions interpolated
    on the first segment whose end time is not before ``t``."""
    p = np.array(points, dtype=float)
    traj = Trajectory(p, speed)
    seg = np.max(np.abs(np.diff(p, axis=0)), axis=1) / speed if len(p) > 1 else []
    ts = np.concatenate([[0.0], np.cumsum(seg)])
    assert traj.times.tobytes() == ts.tobytes()
    for t in [*times, *ts.tolist()]:
        if t >= ts[-1]:
            want = tuple(p[-1])
        elif t <= 0.0:
            want = tuple(p[0])
        else:
            k = 1
            while ts[k] < t:
                k += 1
            a = (t - ts[k - 1]) / (ts[k] - ts[k - 1])
            want = tuple(p[k - 1] + a * (p[k] - p[k - 1]))
        assert traj.at(t) == want


@given(
    st.lists(st.tuples(st.floats(-4, 4), st.floats(-4, 4)), min_size=1, max_size=6),
    st.floats(0.3, 4.0),
    st.floats(0.0, 1.0),
    st.floats(0.001, 0.1),
)
def test_rate_bound_bounds_every_step_from_its_time_on(points, speed, start, dt):
    """No step of ``dt`` from time ``t`` on moves ``w1 |dq1| + w2 |dq2|`` farther than
    ``rate_bound * dt`` (to round-off)."""
    traj = Trajectory(np.array(points, dtype=float), speed)
    w1, w2 = 0.74, 0.37
    t = start * traj.duration
    rate = traj.rate_bound(w1, w2, t)
    while t <= traj.duration:
        (a0, a1), (b0, b1) = traj.at(t), traj.at(t + dt)
        assert w1 * abs(b0 - a0) + w2 * abs(b1 - a1) <= rate * dt * (1 + 1e-9) + 1e-15
        t += dt
