"""Time parameterisation: speed and acceleration limits, rest to rest, analytic durations."""

import numpy as np
import pytest

from sharedtable.errors import SharedTableError
from sharedtable.robots.trajectory import time_parameterise

V, A = 0.314, 1.4


def test_straight_joint_path_takes_the_trapezoid_time():
    # One joint from 0 to 1 rad: accelerate, cruise at V, decelerate: 1/V + V/A.
    path = np.zeros((2001, 6))
    path[:, 2] = np.linspace(0.0, 1.0, 2001)
    traj = time_parameterise(path, V, A)
    assert traj.duration_s == pytest.approx(1 / V + V / A, rel=1e-3)
    # A short path never reaches V: triangular profile, 2 sqrt(d / A).
    short = path[:41] * 1.0
    short_t = time_parameterise(short, V, A).duration_s
    assert short_t == pytest.approx(2 * np.sqrt(short[-1, 2] / A), rel=1e-2)


def test_speed_limit_holds_on_every_segment_of_a_curved_path():
    s = np.linspace(0, 1, 800)[:, None]
    rng = np.random.default_rng(3)
    amp, freq = rng.uniform(0.2, 1.5, 6), rng.uniform(0.5, 3.0, 6)
    path = amp * np.sin(2 * np.pi * freq * s)
    traj = time_parameterise(path, V, A)
    speeds = traj.joint_speeds()
    assert speeds.max() <= V * (1 + 1e-9)
    assert speeds.max() > 0.9 * V  # and it does go at the limit somewhere
    # Leading-joint acceleration between consecutive segments stays within A.
    lead = np.abs(np.diff(path, axis=0)).max(axis=1)
    dt = np.diff(traj.t_s)
    v = lead / dt
    mid_dt = (dt[1:] + dt[:-1]) / 2
    assert (np.abs(np.diff(v)) / mid_dt).max() <= A * 1.05


def test_rest_to_rest_and_sampling():
    path = np.linspace(np.zeros(6), np.ones(6) * 0.5, 300)
    traj = time_parameterise(path, V, A)
    np.testing.assert_allclose(traj.sample(0.0), path[0])
    np.testing.assert_allclose(traj.sample(traj.duration_s + 1), path[-1])
    mid = traj.sample(traj.duration_s / 2)
    np.testing.assert_allclose(mid, path[-1] / 2, atol=1e-3)  # symmetric profile
    # From rest: the first segment's mean speed is half of sqrt(2 A ds); likewise the last.
    ds = 0.5 / 299
    first, last = traj.joint_speeds()[0].max(), traj.joint_speeds()[-1].max()
    assert first == pytest.approx(np.sqrt(2 * A * ds) / 2)
    assert last == pytest.approx(np.sqrt(2 * A * ds) / 2)
    rest = traj.remaining_path(traj.duration_s / 2)
    np.testing.assert_allclose(rest[0], mid)
    np.testing.assert_allclose(rest[-1], path[-1])


def test_lone_segment_and_bad_limits():
    two = np.array([np.zeros(6), np.full(6, 2.0)])
    assert time_parameterise(two, V, A).duration_s == pytest.approx(2 / V + V / A)
    for v, a in ((0, A), (V, -1), (float("nan"), A)):
        with pytest.raises(SharedTableError):
            time_parameterise(two, v, a)
