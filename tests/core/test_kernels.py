"""The scalar kernels: the same floats compiled (numba, the ``fast`` extra) and interpreted,
the same floats as the geometry they replace, and the same episodes either way."""

import json
import math
import os
import subprocess
import sys

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sharedtable import kernels
from sharedtable.board import Owner
from sharedtable.geometry import arm_links, links_distance, segment_distance_to_links

PY = kernels.interpreted  # the reference functions, never compiled


def _bits(x: float) -> int:
    return int(np.float64(x).view(np.int64))


def _segment_distance_with_builtins(px, py, d1x, d1y, a, qx, qy, d2x, d2y, e):
    """The scalar closest-points distance as first written, clamping with min and max."""
    rx, ry = px - qx, py - qy
    f = d2x * rx + d2y * ry
    eps = 1e-15
    if a <= eps and e <= eps:
        return math.sqrt(rx * rx + ry * ry)
    if a <= eps:
        s, t = 0.0, min(1.0, max(0.0, f / e))
    else:
        c = d1x * rx + d1y * ry
        if e <= eps:
            t, s = 0.0, min(1.0, max(0.0, -c / a))
        else:
            b = d1x * d2x + d1y * d2y
            denom = a * e - b * b
            s = min(1.0, max(0.0, (b * f - c * e) / denom)) if denom > eps else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                t, s = 0.0, min(1.0, max(0.0, -c / a))
            elif t > 1.0:
                t, s = 1.0, min(1.0, max(0.0, (b - c) / a))
    dx = px + d1x * s - qx - d2x * t
    dy = py + d1y * s - qy - d2y * t
    return math.sqrt(dx * dx + dy * dy)


def _segments(v, degenerate):
    px, py, d1x, d1y, qx, qy, d2x, d2y = v
    if degenerate == "parallel":
        d2x, d2y = 2.0 * d1x, 2.0 * d1y
    elif degenerate == "first point":
        d1x = d1y = 0.0
    elif degenerate == "second point":
        d2x = d2y = 0.0
    return (px, py, d1x, d1y, d1x * d1x + d1y * d1y, qx, qy, d2x, d2y, d2x * d2x + d2y * d2y)


CASES = st.sampled_from(["none", "parallel", "first point", "second point"])


@settings(max_examples=500)
@given(st.lists(st.floats(-1.0, 1.0), min_size=8, max_size=8), CASES)
def test_written_out_clamps_give_the_builtin_clamps_floats(v, degenerate):
    args = _segments(v, degenerate)
    assert PY["segment_distance"](*args) == _segment_distance_with_builtins(*args)


@settings(max_examples=500, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=8, max_size=8), CASES)
def test_compiled_segment_distance_gives_the_interpreted_floats(compiled, v, degenerate):
    args = _segments(v, degenerate)
    assert _bits(compiled.segment_distance(*args)) == _bits(PY["segment_distance"](*args))


def _random_configuration(rng, arm):
    lim = arm.limits
    return tuple(float(x) for x in lim[:, 0] + rng.random(2) * (lim[:, 1] - lim[:, 0]))


def test_arm_distance_is_links_distance_of_the_arms_points(layouts):
    g = layouts["hard"].geometry
    rob, hum = g.arm(Owner.ROBOT), g.arm(Owner.HUMAN)
    rng = np.random.default_rng(20)
    for _ in range(2000):
        qa, qb = _random_configuration(rng, rob), _random_configuration(rng, hum)
        expected = links_distance(arm_links(rob.points(*qa)), arm_links(hum.points(*qb)))
        assert PY["arm_distance"](*rob.kernel_args, *qa, *hum.kernel_args, *qb) == expected


def test_compiled_arm_and_obstacle_kernels_give_the_interpreted_floats(compiled, layouts):
    g = layouts["hard"].geometry
    rob, hum = g.arm(Owner.ROBOT), g.arm(Owner.HUMAN)
    lim = (*rob.q1_limits, *rob.q2_limits)
    rng = np.random.default_rng(21)
    for _ in range(3000):
        qa, qb, qc = (_random_configuration(rng, a) for a in (rob, hum, hum))
        args = (*rob.kernel_args, *qa, *hum.kernel_args, *qb)
        assert _bits(compiled.arm_distance(*args)) == _bits(PY["arm_distance"](*args))
        obstacles = tuple(
            kernels.obstacle_row(arm_links(hum.points(*q)), rob.radius + hum.radius, m)
            for q, m in ((qb, 0.05), (qc, 0.0))
        )
        q = (float(rng.uniform(-6, 6)), float(rng.uniform(-1, 7)))  # limits crossed too
        for obs in (obstacles[:1], obstacles):
            got = compiled.obstacles_slack(rob.kernel_args, lim, obs, *q)
            assert _bits(got) == _bits(PY["obstacles_slack"](rob.kernel_args, lim, obs, *q))
            seg = (*qa, *_random_configuration(rng, rob), 0.02, math.nan)
            assert compiled.segment_valid(rob.kernel_args, lim, obs, *seg) == PY["segment_valid"](
                rob.kernel_args, lim, obs, *seg
            )


def test_compiled_distances_to_links_give_numpys_floats(compiled):
    """The maps' kernel, compiled, against :func:`segment_distance_to_links` run by numpy
    (random segments, half of them parallel to a link in some rounds)."""
    rng = np.random.default_rng(22)
    for trial in range(30):
        m = 2000
        p0 = rng.normal(size=(2, m))
        d1 = rng.normal(size=(2, m)) * rng.uniform(0.01, 2.0, size=m)
        q0, d2 = rng.normal(size=(2, 2)), rng.normal(size=(2, 2))
        if trial % 3 == 0:
            d1[:, : m // 2] = d2[:, :1] * rng.uniform(-2.0, 2.0, size=m // 2)
        a = d1[0] * d1[0] + d1[1] * d1[1]
        links = np.concatenate([q0, d2, (d2[0] * d2[0] + d2[1] * d2[1])[None]])
        out = np.empty(m)
        compiled.distances_to_links(p0, d1, a, links, out)
        kernels._LOADED["compiled"] = False  # the numpy path of the same function
        try:
            reference = segment_distance_to_links(p0, d1, a, links)
        finally:
            kernels._LOADED["compiled"] = True
        assert np.array_equal(out.view(np.int64), reference.view(np.int64))


EPISODES = r"""
import hashlib, json, sys
from sharedtable import kernels
from sharedtable.layout import load_layout
from sharedtable.sim.motion import MotionPlanner
from sharedtable.sim.world import simulate_episode

paths = hashlib.sha256()
plan = MotionPlanner.path_around
def recorded(self, *args):
    path, margin = plan(self, *args)
    # Compiled, the leap may run over failing retries, and over the retreats of length 0
    # that a standing human's failing retries plan: neither is recorded.
    if path is not None and (path[0] != path[-1]).any():
        paths.update(repr(margin).encode() + path.tobytes())
    return path, margin
MotionPlanner.path_around = recorded
kernels.load()  # compiles unless SHAREDTABLE_JIT=0
out = {}
for lay, robot, human, seed in [("hard", "task-oriented", "closest", 6),
                                ("hard", "supportive", "stochastic", 1),
                                ("random-2-3", "task-oriented", "stochastic", 0)]:
    world, ep = simulate_episode(load_layout(lay), robot, human, "exact", seed)
    m = ep.metrics.as_dict()
    out[f"{lay}/{robot}/{human}/{seed}"] = {
        k: repr(v) for k, v in m.items() if k not in ("planning_time_s", "wall_time_s")
    } | {"replans": world.motion.replans}
print(json.dumps({"compiled": kernels.compiled(), "paths": paths.hexdigest(), "metrics": out}))
"""


def _episodes(jit: str) -> dict:
    env = {**os.environ, "SHAREDTABLE_JIT": jit}
    done = subprocess.run(
        [sys.executable, "-c", EPISODES], env=env, capture_output=True, text=True, check=True
    )
    line = next(ln for ln in done.stdout.splitlines() if ln.startswith("{"))
    return json.loads(line)


def test_episodes_are_the_same_compiled_and_interpreted(compiled):
    """Seeded episodes (a solved detour, the supportive robot with the stochastic human, a
    random layout) give the same metrics and every planned path that moves (with its query's
    relaxed margin) the same bytes. (Failed queries are not compared one by one: compiled,
    the leap runs over retries that find no path, and a standing human's retreats of length
    0 after them; the replans count them.)"""
    fast, slow = _episodes("1"), _episodes("0")
    assert fast["compiled"] and not slow["compiled"]
    assert fast["metrics"] == slow["metrics"]
    assert fast["paths"] == slow["paths"]


def test_the_kernels_stay_interpreted_when_told():
    code = "from sharedtable import kernels; print(kernels.load(), kernels.compiled())"
    env = {**os.environ, "SHAREDTABLE_JIT": "0"}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert done.stdout.split() == ["False", "False"]


def test_path_at_is_trajectory_at(compiled):
    """The leap's kernel follows a path as :meth:`Trajectory.at` does, interpreted on the
    lists and compiled on the arrays of :meth:`Trajectory.kernel_path`, to the bit."""
    from sharedtable.sim.trajectory import Trajectory

    rng = np.random.default_rng(23)
    for k in range(200):
        path = rng.uniform(-3.0, 3.0, size=(int(rng.integers(2, 9)), 2))
        if k % 4 == 0:
            path[2 % len(path)] = path[1]  # a zero-length segment
        traj = Trajectory(path, 1.3)
        arrays = traj.kernel_path()
        lists = (traj._t, [p[0] for p in traj._p], [p[1] for p in traj._p])
        for t in [*rng.uniform(-0.1, traj.duration + 0.1, size=20), 0.0, *traj.times]:
            expected = traj.at(float(t))
            assert PY["path_at"](*lists, float(t)) == expected
            got = compiled.path_at(*arrays, float(t))
            assert tuple(_bits(v) for v in got) == tuple(_bits(v) for v in expected)


def test_path_rate_is_trajectory_rate_bound(compiled):
    """The leap's kernel bounds an arm's speed along a path as :meth:`Trajectory.rate_bound`
    does, interpreted on the lists and compiled on the arrays, to the bit."""
    from sharedtable.sim.trajectory import Trajectory

    rng = np.random.default_rng(24)
    for k in range(200):
        path = rng.uniform(-3.0, 3.0, size=(int(rng.integers(2, 9)), 2))
        if k % 4 == 0:
            path[2 % len(path)] = path[1]  # a zero-length segment
        traj = Trajectory(path, 1.3)
        arrays = traj.kernel_path()
        lists = (traj._t, [p[0] for p in traj._p], [p[1] for p in traj._p])
        w1, w2 = rng.uniform(0.1, 1.0, size=2)
        for t in [*rng.uniform(-0.1, traj.duration + 0.1, size=20), 0.0, *traj.times]:
            expected = traj.rate_bound(float(w1), float(w2), float(t))
            assert PY["path_rate"](*lists, float(w1), float(w2), float(t)) == expected
            got = compiled.path_rate(*arrays, float(w1), float(w2), float(t))
            assert _bits(got) == _bits(expected)


def test_a_numba_that_cannot_cache_leaves_the_kernels_interpreted():
    """``numba.njit(cache=True)`` raises RuntimeError when it finds nowhere to write its
    cache; the simulator then runs interpreted, with a warning, instead of failing."""
    code = (
        "import sys, types, warnings\n"
        "fake = types.ModuleType('numba')\n"
        "def njit(**options):\n"
        "    raise RuntimeError('cannot cache function: no locator available')\n"
        "fake.njit = njit\n"
        "sys.modules['numba'] = fake\n"
        "from sharedtable import kernels\n"
        "with warnings.catch_warnings(record=True) as seen:\n"
        "    warnings.simplefilter('always')\n"
        "    print(kernels.load(), kernels.compiled(), len(seen), seen[0].message)\n"
        "print(kernels.segment_distance is kernels.interpreted['segment_distance'])\n"
    )
    env = {**os.environ, "SHAREDTABLE_JIT": "1"}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    first, second = done.stdout.splitlines()
    assert first.startswith("False False 1 sharedtable kernels stay interpreted: cannot cache")
    assert second == "True"
