"""Scalar kernels of the simulator's hot paths: segment and arm distances, and safe stepping.

Each kernel is written once, in plain Python on floats and :mod:`math`, and runs interpreted
until :func:`load` compiles it with numba (the ``fast`` extra). Compiled and interpreted give
the same floats: the operations are IEEE-754 ones in the same order, numba does not reorder or
fuse them without fast-math, and the sines, cosines and square roots are the C library's in
both (tested on random inputs, ``tests/core/test_kernels.py``). So a result never depends on
whether the extra is installed; only the speed does.

Compiling pays only where a process runs many episodes: after the one-time compilation
(cached on disk), each process pays about 0.5 s to import numba and set up its compiler. So
:func:`load` is called where it pays: by the experiment runner in a worker that runs at least
:data:`MIN_RUNS_PER_PROCESS` runs, by ``bench_sim.py`` and ``bench_kernels.py``, and in every
world with ``SHAREDTABLE_JIT=1`` (:func:`requested`); ``SHAREDTABLE_JIT=0`` keeps the kernels
interpreted even then. Importing this module does not import numba. Callers reach the
kernels through this module's attributes (``kernels.arm_distance(...)``), which :func:`load`
rebinds to the compiled functions.

Units: positions and lengths [m], squared lengths [m^2], angles [rad]. An *arm* is passed as
its five floats ``bx, by, heading, l1, l2`` (:attr:`~sharedtable.geometry.ArmGeometry.kernel_args`);
a *link* as ``x, y, dx, dy, dx^2 + dy^2`` (start, direction, squared length).
"""

from __future__ import annotations

import math
import os
import warnings

_EPS = 1e-15  # [m^2] squared length below which a segment counts as a point
_LOADED = {"done": False, "compiled": False}


def segment_distance(px, py, d1x, d1y, a, qx, qy, d2x, d2y, e) -> float:
    """Distance [m] between the segments ``p + s d1`` and ``q + t d2`` (s, t in [0, 1]),
    given with their squared lengths ``a``, ``e``: the closest-points algorithm of Ericson,
    *Real-Time Collision Detection*, 5.1.9 (exact in 2D, crossing segments at distance 0)."""
    rx = px - qx
    ry = py - qy
    f = d2x * rx + d2y * ry
    if a <= _EPS and e <= _EPS:
        return math.sqrt(rx * rx + ry * ry)
    if a <= _EPS:
        s = 0.0
        t = f / e
        t = t if 0.0 < t <= 1.0 else (1.0 if t > 1.0 else 0.0)
    else:
        c = d1x * rx + d1y * ry
        if e <= _EPS:
            t = 0.0
            s = -c / a
            s = s if 0.0 < s <= 1.0 else (1.0 if s > 1.0 else 0.0)
        else:
            # Clamps to [0, 1] written out (NaN and -0.0 go to 0.0, as min(1, max(0, x))).
            b = d1x * d2x + d1y * d2y
            denom = a * e - b * b
            s = (b * f - c * e) / denom if denom > _EPS else 0.0
            s = s if 0.0 < s <= 1.0 else (1.0 if s > 1.0 else 0.0)
            t = (b * s + f) / e
            if t < 0.0:
                t = 0.0
                s = -c / a
                s = s if 0.0 < s <= 1.0 else (1.0 if s > 1.0 else 0.0)
            elif t > 1.0:
                t = 1.0
                s = (b - c) / a
                s = s if 0.0 < s <= 1.0 else (1.0 if s > 1.0 else 0.0)
    dx = px + d1x * s - qx - d2x * t
    dy = py + d1y * s - qy - d2y * t
    return math.sqrt(dx * dx + dy * dy)


def arm_links(bx, by, h, l1, l2, q1, q2):
    """An arm's two links at ``(q1, q2)`` [rad] by forward kinematics: ``x, y, dx, dy,
    dx^2 + dy^2`` of the first, then of the second (10 floats)."""
    a1 = h + q1
    ex = bx + l1 * math.cos(a1)
    ey = by + l1 * math.sin(a1)
    a2 = a1 + q2
    hx = ex + l2 * math.cos(a2)
    hy = ey + l2 * math.sin(a2)
    u1x = ex - bx
    u1y = ey - by
    u2x = hx - ex
    u2y = hy - ey
    return bx, by, u1x, u1y, u1x * u1x + u1y * u1y, ex, ey, u2x, u2y, u2x * u2x + u2y * u2y


def links_distance(ax, ay, adx, ady, aa, bx, by, bdx, bdy, ba, ox, oy, odx, ody, oa, px, py,
                   pdx, pdy, pa) -> float:  # fmt: skip
    """Distance [m] between links ``a``, ``b`` (one arm) and ``o``, ``p`` (the other): the
    least :func:`segment_distance` over the four pairs (``a`` against ``o``, then ``p``, then
    ``b``; the first least kept)."""
    d = segment_distance(ax, ay, adx, ady, aa, ox, oy, odx, ody, oa)
    x = segment_distance(ax, ay, adx, ady, aa, px, py, pdx, pdy, pa)
    if x < d:
        d = x
    x = segment_distance(bx, by, bdx, bdy, ba, ox, oy, odx, ody, oa)
    if x < d:
        d = x
    x = segment_distance(bx, by, bdx, bdy, ba, px, py, pdx, pdy, pa)
    if x < d:
        d = x
    return d


def arm_to_links_distance(bx, by, h, l1, l2, q1, q2, ox, oy, odx, ody, oa, px, py, pdx, pdy, pa):
    """Centre-line distance [m] from an arm at ``(q1, q2)`` to two links ``o`` and ``p``
    (:func:`links_distance` of its :func:`arm_links`)."""
    return links_distance(
        *arm_links(bx, by, h, l1, l2, q1, q2), ox, oy, odx, ody, oa, px, py, pdx, pdy, pa
    )


def arm_distance(bx, by, h, l1, l2, q1, q2, cx, cy, k, m1, m2, r1, r2) -> float:
    """Centre-line distance [m] between two arms: ``(bx, by, h, l1, l2)`` at ``(q1, q2)`` and
    ``(cx, cy, k, m1, m2)`` at ``(r1, r2)`` (:func:`links_distance` of their
    :func:`arm_links`)."""
    return links_distance(
        *arm_links(bx, by, h, l1, l2, q1, q2), *arm_links(cx, cy, k, m1, m2, r1, r2)
    )


def obstacles_slack(arm, limits, obstacles, q1, q2) -> float:
    """The least slack [m] of an arm at ``(q1, q2)`` over frozen obstacles: clearance minus
    margin, ``-inf`` outside the joint limits.

    Args:
        arm: the arm's five floats (tuple).
        limits: ``(q1_lo, q1_hi, q2_lo, q2_hi)`` [rad] (tuple).
        obstacles: per obstacle a tuple of 12 floats: its two links (10 floats), the sum of
            the two arms' capsule radii and the margin [m] (a tuple of tuples, which indexes
            fast interpreted and compiled alike).
    """
    if not (limits[0] <= q1 <= limits[1] and limits[2] <= q2 <= limits[3]):
        return -math.inf
    bx, by, h, l1, l2 = arm
    least = math.inf
    for i in range(len(obstacles)):
        o = obstacles[i]
        c = arm_to_links_distance(
            bx, by, h, l1, l2, q1, q2, o[0], o[1], o[2], o[3], o[4], o[5], o[6], o[7], o[8], o[9]
        )
        s = c - o[10] - o[11]
        if i == 0 or s < least:
            least = s
    return least


def segment_valid(arm, limits, obstacles, a1, a2, b1, b2, step, start_slack) -> bool:
    """Is the straight joint segment ``a -> b`` [rad] valid against ``obstacles``
    (:func:`obstacles_slack` >= 0 all along)? Exact, by safe stepping.

    No point of the arm moves farther than ``(l1 + l2) |dq1| + l2 |dq2|`` for a joint change
    ``dq``, so from a configuration with slack ``s`` the next ``s / L`` of the segment is
    certainly valid; steps are at least ``step`` [rad] (max-norm), the resolution where the
    slack is nearly zero. ``start_slack``: the slack at ``a`` (NaN: computed here).
    """
    d0 = b1 - a1
    d1 = b2 - a2
    lip = (arm[3] + arm[4]) * abs(d0) + arm[4] * abs(d1)  # [m] per unit of t
    span = max(abs(d0), abs(d1))
    sl = start_slack
    if span == 0.0 or sl != sl:  # NaN: not given
        sl = obstacles_slack(arm, limits, obstacles, a1, a2)
    if span == 0.0:
        return sl >= 0.0
    t_min = step / span
    t = 0.0
    while True:
        if sl < 0.0:
            return False
        if t >= 1.0:
            return True
        dt = sl / lip if lip > 0 else 1.0
        t += dt if dt > t_min else t_min  # t + max(t_min, dt), capped at 1 below
        t = t if t < 1.0 else 1.0
        sl = obstacles_slack(arm, limits, obstacles, a1 + t * d0, a2 + t * d1)


def _unit(x):
    """``x`` clamped to [0, 1] as ``numpy.minimum(numpy.maximum(x, 0), 1)`` clamps a finite
    ``x`` (a zero's sign aside, which cannot reach a distance)."""
    return 1.0 if x > 1.0 else (x if x > 0.0 else 0.0)


def segment_distance_pre(px, py, d1x, d1y, a, qx, qy, d2x, d2y, e) -> float:
    """:func:`sharedtable.geometry.segment_distance_pre` of one pair of segments of positive
    length, operation for operation (the same floats)."""
    rx = px - qx
    ry = py - qy
    f = d2x * rx + d2y * ry
    c = d1x * rx + d1y * ry
    b = d1x * d2x + d1y * d2y
    denom = a * e - b * b
    s = _unit((b * f - c * e) / denom) if denom > _EPS else 0.0
    t = (b * s + f) / e
    if t < 0:
        s = _unit(-c / a)
    elif t > 1:
        s = _unit((b - c) / a)
    t = _unit(t)
    dx = (px + d1x * s) - (qx + d2x * t)
    dy = (py + d1y * s) - (qy + d2y * t)
    return math.sqrt(dx * dx + dy * dy)


def distances_to_links(p0, d1, a, links, out) -> None:
    """:func:`sharedtable.geometry.segment_distance_to_links` into ``out`` (m,), one segment at
    a time (the same floats): ``p0``, ``d1`` (2, m), ``a`` (m,), ``links`` (5, 2) as there."""
    for i in range(a.shape[0]):
        px, py, ux, uy, ua = p0[0, i], p0[1, i], d1[0, i], d1[1, i], a[i]
        d = segment_distance_pre(
            px, py, ux, uy, ua, links[0, 0], links[1, 0], links[2, 0], links[3, 0], links[4, 0]
        )
        x = segment_distance_pre(
            px, py, ux, uy, ua, links[0, 1], links[1, 1], links[2, 1], links[3, 1], links[4, 1]
        )
        out[i] = x if x < d else d


def path_at(ts, xs, ys, t):
    """A time-parameterised joint path's configuration [rad] at time ``t`` [s]:
    :meth:`sharedtable.sim.trajectory.Trajectory.at` (the same floats) of waypoint times
    ``ts`` [s] and waypoints ``xs``, ``ys`` [rad]."""
    n = len(ts)
    if t >= ts[n - 1]:
        return xs[n - 1], ys[n - 1]
    if t <= 0.0:
        return xs[0], ys[0]
    lo, hi = 1, n  # bisect_left(ts, t, 1): the first waypoint time >= t
    while lo < hi:
        mid = (lo + hi) // 2
        if ts[mid] < t:
            lo = mid + 1
        else:
            hi = mid
    t0, t1 = ts[lo - 1], ts[lo]
    a = (t - t0) / (t1 - t0) if t1 > t0 else 1.0
    return xs[lo - 1] + a * (xs[lo] - xs[lo - 1]), ys[lo - 1] + a * (ys[lo] - ys[lo - 1])


def run_ahead(rarm, rpath, r_on, rclock, r_dt, r_end, rq1, rq2, harm, hpath, h_on, hclock, h_dt,
              h_end, hq1, hq2, radii, band, t, dt, until, horizon, reach, slack, spare, dev_r,
              known, min_seen, r_until, r_wait, r_then, h_then):  # fmt: skip
    """The run-ahead loop of :func:`sharedtable.sim.leap.ordinary_steps` (see there): how many
    control steps from world time ``t`` [s] are ordinary, and the state after them.

    Per arm: its five floats, its path ``(ts, xs, ys)`` (:func:`path_at`; used when ``on``; the
    rows of a (3, k) array compiled, :meth:`~sharedtable.sim.trajectory.Trajectory.kernel_path`),
    its phase clock [s], clock step [s] (0: still) and phase end [s] (minus the phase
    machine's tolerance), and its configuration [rad] as the next step's clearance sees it.
    ``radii``: the two capsule radii [m]; ``band``: the quiet interval (low, high) [m];
    ``reach``: how much the clearance changes at most per step [m]; ``slack``: the bound's
    margin over round-off [m]; ``spare``: its allowance [m] until the first exact clearance,
    ``dev_r`` [m] the robot's distance from its path at the first step; ``known``: the last
    exact clearance [m] (NaN: none); ``min_seen``: the monitor's smallest clearance so far [m].
    ``r_until``: the robot's planning retry time [s] (a step starting then or later retries);
    ``r_wait``: > 0 when such a retry fails at once and is rescheduled that much later [s] (an
    ordinary step), else a retry is an event. ``r_then``: the end [s] (minus the tolerance) of
    the dwell the robot's path runs into at its end, which is then ordinary: the robot stands
    at the path's last point, its clock from 0 (inf: it waits, its clock stopped where the path
    ended it; NaN: the path's end is an event); ``h_then``
    likewise for the human, whose step onto its path's last point has its clearance computed
    exactly (the human moves before the monitor observes).

    Returns ``(steps, t, robot clock, human clock, least clearance computed)`` (inf: none), then
    the retries passed, the robot's next retry time [s] and whether its path ended, and whether
    the human's did.
    """
    lo, hi = band
    ahead = 0
    low = math.inf
    floor = max(lo, min_seen)  # a skipped step's clearance stays above this
    steps = 0
    retries = 0
    ended = h_ended = False
    while steps < horizon and t < until:  # step ``steps + 1`` starts at ``t``
        retry = t >= r_until
        if retry and not r_wait > 0.0:
            break
        hnext = hclock + h_dt
        rnext = rclock + r_dt
        ends = rnext >= r_end
        h_ends = hnext >= h_end
        if h_ends and not (h_on and h_then == h_then):  # NaN: an event
            break
        if ends and not (r_on and r_then == r_then):
            break
        ahead += 1
        bound = ahead * reach + spare
        # Skipped: certainly quiet, and no lower than the smallest clearance so far.
        if h_ends or not (known - bound > floor and known + bound < hi):
            if r_on and steps:
                rq1, rq2 = path_at(rpath[0], rpath[1], rpath[2], rclock)
            if h_ends:  # at its path's last point (as PhaseMachine.advance puts it)
                n = len(hpath[0])
                hq1, hq2 = hpath[1][n - 1], hpath[2][n - 1]
            elif h_on:
                hq1, hq2 = path_at(hpath[0], hpath[1], hpath[2], hnext)
            d = arm_distance(
                rarm[0], rarm[1], rarm[2], rarm[3], rarm[4], rq1, rq2,
                harm[0], harm[1], harm[2], harm[3], harm[4], hq1, hq2,
            )  # fmt: skip
            c = d - radii[0] - radii[1]  # = arm_clearance
            if not lo < c < hi:
                break
            known, ahead = c, 0
            spare = slack + (dev_r if steps == 0 else 0.0)
            if c < low:
                low = c
                floor = max(lo, min(low, min_seen))
        if retry:  # the robot's step retries and fails: as PhaseMachine.retry reschedules
            retries += 1
            r_until = t + r_wait
        if ends:  # at its path's last point, into the dwell (as PhaseMachine.advance)
            n = len(rpath[0])
            rq1, rq2 = rpath[1][n - 1], rpath[2][n - 1]
            r_on, ended = False, True
            if r_then == math.inf:  # waiting: the clock stays where the path ended it
                r_dt = 0.0
            else:
                rnext = 0.0
            r_end, r_then = r_then, math.nan
        if h_ends:  # likewise the human (standing where its clearance was just computed)
            h_on, h_ended = False, True
            if h_then == math.inf:
                h_dt = 0.0
            else:
                hnext = 0.0
            h_end, h_then = h_then, math.nan
        steps += 1
        t += dt
        hclock, rclock = hnext, rnext
    return steps, t, rclock, hclock, low, retries, r_until, ended, h_ended


def path_rate(ts, xs, ys, w1, w2, t) -> float:
    """The largest ``w1 |dq1/dt| + w2 |dq2/dt|`` [m/s] on a time-parameterised joint path
    (:func:`path_at`'s arguments) from time ``t`` [s] on:
    :meth:`sharedtable.sim.trajectory.Trajectory.rate_bound` (the same floats)."""
    n = len(ts)
    lo, hi = 1, n  # bisect_left(ts, t, 1)
    while lo < hi:
        mid = (lo + hi) // 2
        if ts[mid] < t:
            lo = mid + 1
        else:
            hi = mid
    rate = 0.0
    for k in range(lo, n):
        dt = ts[k] - ts[k - 1]
        if dt > 0.0:
            x = (w1 * abs(xs[k] - xs[k - 1]) + w2 * abs(ys[k] - ys[k - 1])) / dt
            if x > rate:  # max(rate, x)
                rate = x
    return rate


def leap_ahead(rarm, rpath, r_on, rclock, r_dt, r_end, rq1, rq2, harm, hpath, h_on, hclock,
               h_dt, h_end, hq1, hq2, radii, band, t, dt, until, horizon, slack, has_last,
               known, rq1_then, rq2_then, hq1_then, hq2_then, min_seen, r_until, r_wait,
               r_then, h_then):  # fmt: skip
    """The whole arithmetic of :func:`sharedtable.sim.leap.ordinary_steps` (see there): the
    per-step reach of each arm on its path (:func:`path_rate` times ``dt`` [s], with a
    relative margin of 1e-6), how far each stands from its path's point at its clock, the
    allowance of the last measured clearance ``known`` [m] (when ``has_last``: measured with
    the arms at the ``*_then`` configurations [rad]), then :func:`run_ahead`, and the arms'
    configurations after it [rad]. Arguments otherwise as :func:`run_ahead` takes them.

    Returns ``(steps, t, robot clock, human clock, least clearance, rq1, rq2, hq1, hq2,
    retries, robot's next retry time, robot's path ended, human's path ended)``.
    """
    rw1, rw2, hw1, hw2 = rarm[3] + rarm[4], rarm[4], harm[3] + harm[4], harm[4]
    reach, dev_r, dev_h = 0.0, 0.0, 0.0
    if r_on:
        reach += path_rate(rpath[0], rpath[1], rpath[2], rw1, rw2, rclock) * dt * (1.0 + 1e-6)
        p1, p2 = path_at(rpath[0], rpath[1], rpath[2], rclock)
        dev_r = rw1 * abs(p1 - rq1) + rw2 * abs(p2 - rq2)
    if h_on:
        reach += path_rate(hpath[0], hpath[1], hpath[2], hw1, hw2, hclock) * dt * (1.0 + 1e-6)
        p1, p2 = path_at(hpath[0], hpath[1], hpath[2], hclock)
        dev_h = hw1 * abs(p1 - hq1) + hw2 * abs(p2 - hq2)
    spare = slack
    if has_last:  # the allowance for the arms' motions since ``known`` was measured
        moved_r = rw1 * abs(rq1 - rq1_then) + rw2 * abs(rq2 - rq2_then)
        moved_h = hw1 * abs(hq1 - hq1_then) + hw2 * abs(hq2 - hq2_then)
        spare += moved_r + moved_h + dev_r + dev_h
    steps, t, rclock, hclock, low, retries, r_until, ended, h_ended = run_ahead(
        rarm, rpath, r_on, rclock, r_dt, r_end, rq1, rq2, harm, hpath, h_on, hclock, h_dt,
        h_end, hq1, hq2, radii, band, t, dt, until, horizon, reach, slack, spare, dev_r, known,
        min_seen, r_until, r_wait, r_then, h_then,
    )  # fmt: skip
    if ended:
        n = len(rpath[0])
        rq1, rq2 = rpath[1][n - 1], rpath[2][n - 1]
    elif r_on:
        rq1, rq2 = path_at(rpath[0], rpath[1], rpath[2], rclock)
    if h_ended:
        n = len(hpath[0])
        hq1, hq2 = hpath[1][n - 1], hpath[2][n - 1]
    elif h_on:
        hq1, hq2 = path_at(hpath[0], hpath[1], hpath[2], hclock)
    return steps, t, rclock, hclock, low, rq1, rq2, hq1, hq2, retries, r_until, ended, h_ended


_KERNELS = ("segment_distance", "arm_links", "links_distance", "arm_to_links_distance")
_KERNELS += ("arm_distance", "obstacles_slack")
_KERNELS += ("segment_valid", "_unit", "segment_distance_pre", "distances_to_links")
_KERNELS += ("path_at", "run_ahead", "path_rate", "leap_ahead")
interpreted = {name: globals()[name] for name in _KERNELS}  # the reference functions
# Every module's kernels: (its namespace, their names); others join by :func:`register`.
_MODULES: list[tuple[dict, tuple[str, ...]]] = [(globals(), _KERNELS)]


def register(namespace: dict, names: tuple[str, ...]) -> None:
    """Add another module's kernels (the functions ``names`` of its ``namespace``, its
    ``globals()``), compiled with these by :func:`load`, at once if that has compiled them.
    They call these kernels as attributes of this module (``kernels.obstacles_slack``)."""
    interpreted.update({name: namespace[name] for name in names})
    _MODULES.append((namespace, names))
    if _LOADED["compiled"]:
        _compile(namespace, names)


def _compile(namespace: dict, names: tuple[str, ...]) -> None:
    import numba

    compiled = {n: numba.njit(cache=True, nogil=True)(namespace[n]) for n in names}
    # Rebind every name before the first call: a compiled kernel resolves the kernels it
    # calls by name, when it is compiled.
    namespace.update(compiled)


def load() -> bool:
    """Compile the kernels with numba (from its on-disk cache after the first time), once per
    process, unless numba is missing or ``SHAREDTABLE_JIT=0``; True if they are compiled."""
    if _LOADED["done"]:
        return _LOADED["compiled"]
    _LOADED["done"] = True
    if os.environ.get("SHAREDTABLE_JIT", "1") == "0":
        return False
    # Intel's SVML would vectorise the kernels' loops with its own sines and cosines, which are
    # not the C library's: the same floats compiled and interpreted need it off.
    os.environ.setdefault("NUMBA_DISABLE_INTEL_SVML", "1")
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    try:
        for namespace, names in _MODULES:
            _compile(namespace, names)
    except RuntimeError as exc:  # e.g. nowhere to write numba's cache: stay interpreted
        for namespace, names in _MODULES:
            namespace.update({name: interpreted[name] for name in names})
        warnings.warn(f"sharedtable kernels stay interpreted: {exc}", stacklevel=2)
        return False
    _LOADED["compiled"] = True
    return True


def requested() -> bool:
    """Does ``SHAREDTABLE_JIT=1`` ask every world to compile the kernels?"""
    return os.environ.get("SHAREDTABLE_JIT") == "1"


# Runs per process from which the experiment runner compiles the kernels: compiling costs a
# process about 0.5 s (after the one-time compilation) and saves about 24 ms per run of the
# paper's experiment with the stochastic human, 12 ms with the closest-first one, so it pays
# from about 22 and 44 runs (``benchmarks/bench_kernels.py [--human closest]``;
# docs/simulation.md, *Compiled kernels*).
MIN_RUNS_PER_PROCESS = 50


def compiled() -> bool:
    """Are the kernels compiled (after :func:`load`)?"""
    return _LOADED["compiled"]


def obstacle_row(links, radii: float, margin: float) -> tuple[float, ...]:
    """One obstacle as :func:`obstacles_slack` takes it: its two links (``((x, y, dx, dy, a),
    (x, y, dx, dy, a))`` [m, m^2]), the radii sum and the margin [m], as 12 floats."""
    return tuple(float(v) for v in (*links[0], *links[1], radii, margin))
