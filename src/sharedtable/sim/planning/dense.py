"""Dense validity of straight joint segments in one compiled pass (a kernel).

The exact planner checks the segments of its paths (grid edges, shortcuts, relaxed vertices,
corner cuts) at samples every ``step`` [rad] (max-norm) after each segment's start: a segment
is valid when the arm is within its joint limits and clear of every constraint by its margin
at each sample (:meth:`ExactGridPlanner._segments_valid
<sharedtable.sim.planning.exact.ExactGridPlanner._segments_valid>`, numpy, vectorised over
all samples). :func:`segments_valid` is that check sample by sample, with the floats of the
vectorised one at every step: the samples ``a + (b - a) * (k / count)``, the forward
kinematics of :meth:`~sharedtable.sim.planning.collision.ArmObstacleChecker.clearance`, the
distances of :func:`sharedtable.kernels.segment_distance_pre` (what
:func:`~sharedtable.geometry.segment_distance_to_links` computes) and the same comparisons,
so the same mask (tested); it stops at a segment's first invalid sample. The planner uses it
when the kernels are compiled (interpreted, numpy's vectorised pass is faster).
"""

from __future__ import annotations

import math

from sharedtable import kernels


def clearance_to(arm, ra, obstacle, radius, q0, q1) -> float:
    """[m] The clearance of the arm ``arm`` (its five floats) with capsule radius ``ra`` [m]
    at ``(q0, q1)`` [rad] to one obstacle (``obstacle`` (5, 2) and ``radius`` [m], as
    :func:`config_slack` takes them): :meth:`ArmObstacleChecker.clearance
    <sharedtable.sim.planning.collision.ArmObstacleChecker.clearance>` of one configuration,
    its floats (the arithmetic of :func:`config_slack`)."""
    bx, by, h, l1, l2 = arm
    px, py, u1x, u1y, s1, ex, ey, u2x, u2y, s2 = kernels.arm_links(bx, by, h, l1, l2, q0, q1)
    d = to_links(px, py, u1x, u1y, s1, obstacle)
    x = to_links(ex, ey, u2x, u2y, s2, obstacle)
    if x < d:  # numpy.minimum of the two links' distances (no NaN here)
        d = x
    return d - ra - radius


def to_links(px, py, ux, uy, ua, o) -> float:
    """The distance [m] of one segment to the nearer of two links: one column of
    :func:`sharedtable.kernels.distances_to_links`."""
    pre = kernels.segment_distance_pre
    d = pre(px, py, ux, uy, ua, o[0, 0], o[1, 0], o[2, 0], o[3, 0], o[4, 0])
    x = pre(px, py, ux, uy, ua, o[0, 1], o[1, 1], o[2, 1], o[3, 1], o[4, 1])
    return x if x < d else d


def config_slack(bx, by, h, l1, l2, ra, obstacles, radii, margins, q0, q1) -> float:
    """The slack [m] of the arm ``(bx, by, h, l1, l2)`` [m, rad] with capsule radius ``ra``
    [m] at ``(q0, q1)`` [rad] against each obstacle ``obstacles[c]`` ((5, 2): its two links as
    :func:`~sharedtable.geometry.segment_distance_to_links` takes them, its radius
    ``radii[c]`` [m]) and margin ``margins[c]`` [m]: the least over the obstacles of
    ``d - ra - radii[c] - margins[c]`` (>= 0; ``d`` the distance the vectorised check
    compares, its floats), or ``-inf`` where some obstacle is not cleared by its margin."""
    px, py, u1x, u1y, s1, ex, ey, u2x, u2y, s2 = kernels.arm_links(bx, by, h, l1, l2, q0, q1)
    least = math.inf
    for c in range(len(margins)):
        o = obstacles[c]
        d = to_links(px, py, u1x, u1y, s1, o)
        x = to_links(ex, ey, u2x, u2y, s2, o)
        if x < d:  # numpy.minimum of the two links' distances (no NaN here)
            d = x
        clear = d - ra - radii[c]
        if not clear >= margins[c]:
            return -math.inf
        if clear - margins[c] < least:
            least = clear - margins[c]
    return least


# [m] what a proven sample's slack bound must exceed (round-off in the samples' positions and
# clearances, about 1e-15 m, aside), and the relative margin on the arm's reach per sample.
_SURE_M = 2e-9
_REACH_MARGIN = 1e-6


def segment_ok(arm, ra, obstacles, radii, margins, lim, a0, a1, b0, b1, step) -> bool:
    """Is the segment ``(a0, a1) -> (b0, b1)`` [rad] valid at ``count = max(1, ceil(span /
    step))`` samples after its start (``span`` the max-norm length)? The arguments as
    :func:`segments_valid` takes them.

    Every sample's joint limits are tested; its clearance only where the last one computed
    does not prove it: from one sample to the next no point of the arm moves farther than
    ``reach = ((l1 + l2)|d0| + l2|d1|) / count`` [m] (``d`` the segment's joint change), so a
    sample ``k`` samples after one of slack ``s`` [m] is clear while ``s - k reach`` exceeds
    :data:`_SURE_M` (with :data:`_REACH_MARGIN` on ``reach``). The verdict is the one of
    testing every sample (:func:`config_slack`), the same floats where a sample is
    computed; only fewer are."""
    bx, by, h, l1, l2 = arm
    d0, d1 = b0 - a0, b1 - a1
    count = max(1, math.ceil(max(abs(d0), abs(d1)) / step))
    reach = ((l1 + l2) * abs(d0) + l2 * abs(d1)) / count * (1.0 + _REACH_MARGIN)
    proven = 0  # the samples up to this one are clear (their slack bound exceeds _SURE_M)
    for i in range(1, count + 1):
        f = i / count
        q0, q1 = a0 + d0 * f, a1 + d1 * f
        if not (lim[0] <= q0 <= lim[1] and lim[2] <= q1 <= lim[3]):
            return False
        if i <= proven:
            continue
        slack = config_slack(bx, by, h, l1, l2, ra, obstacles, radii, margins, q0, q1)
        if slack < 0.0:
            return False
        if slack > _SURE_M:  # samples i + k with slack - k * reach > _SURE_M are clear
            ahead = (slack - _SURE_M) / reach if reach > 0.0 else math.inf
            proven = i + (count if ahead > count else max(0, math.ceil(ahead) - 1))
    return True


def segments_valid(arm, ra, obstacles, radii, margins, lim, a, b, step, out) -> None:
    """Validity of the segments ``a[k] -> b[k]`` ((m, 2) [rad] each) into ``out`` (m,) bool,
    checked at ``count = max(1, ceil(span / step))`` samples after each start (``span`` the
    max-norm length): ``arm`` the arm's five floats
    (:attr:`~sharedtable.geometry.ArmGeometry.kernel_args`), ``lim`` the joint limits widened
    by 1e-12 rad (q1 low, high, q2 low, high), the rest as :func:`config_slack` takes them."""
    for k in range(a.shape[0]):
        out[k] = segment_ok(arm, ra, obstacles, radii, margins, lim, a[k, 0], a[k, 1], b[k, 0],
                            b[k, 1], step)  # fmt: skip


def corner_cuts(arm, ra, obstacles, radii, margins, lim, path, cuts, step, cut_a, cut_b, done):
    """One round of the exact planner's corner cutting (:meth:`ExactGridPlanner._cut_corners
    <sharedtable.sim.planning.exact.ExactGridPlanner._cut_corners>`), corner by corner: for
    each interior vertex ``p = path[k]`` ((m, 2) [rad]; neighbours ``a``, ``b``), the largest
    fraction ``f`` of ``cuts`` (largest first) whose cut ``p + f (a - p) -> p + f (b - p)`` is
    valid (:func:`segment_ok`, every ``step`` [rad]) gives ``cut_a[k - 1]``, ``cut_b[k - 1]``
    and ``done[k - 1]`` (the same floats and choices as the vectorised round)."""
    for k in range(1, path.shape[0] - 1):
        p0, p1 = path[k, 0], path[k, 1]
        u0, u1 = path[k - 1, 0] - p0, path[k - 1, 1] - p1
        v0, v1 = path[k + 1, 0] - p0, path[k + 1, 1] - p1
        for f in cuts:
            a0, a1 = p0 + f * u0, p1 + f * u1
            b0, b1 = p0 + f * v0, p1 + f * v1
            if segment_ok(arm, ra, obstacles, radii, margins, lim, a0, a1, b0, b1, step):
                cut_a[k - 1, 0], cut_a[k - 1, 1] = a0, a1
                cut_b[k - 1, 0], cut_b[k - 1, 1] = b0, b1
                done[k - 1] = True
                break


def relax_pass(arm, ra, obstacles, radii, margins, lim, path, step) -> bool:
    """One pass of the exact planner's vertex relaxation (:meth:`ExactGridPlanner._relax
    <sharedtable.sim.planning.exact.ExactGridPlanner._relax>`) on ``path`` ((m, 2) [rad], in
    place), vertex by vertex: ``p = path[k]`` moves to the first of ``p + alpha (mid - p)``
    (``mid`` its neighbours' midpoint; alpha = 1, 1/2, 1/4, 1/8, up to the first
    ``numpy.allclose`` to ``p``) whose two segments are valid, if its predecessor itself is
    valid (:func:`segment_ok`, every ``step`` [rad]). Returns whether a vertex moved (the
    same floats and choices as the vectorised pass)."""
    moved = False
    for k in range(1, path.shape[0] - 1):
        x0, x1 = path[k - 1, 0], path[k - 1, 1]
        z0, z1 = path[k + 1, 0], path[k + 1, 1]
        p0, p1 = path[k, 0], path[k, 1]
        m0, m1 = 0.5 * (x0 + z0), 0.5 * (x1 + z1)
        here = -1  # is path[k - 1] valid (-1: not asked yet)
        for alpha in (1.0, 0.5, 0.25, 0.125):
            c0, c1 = p0 + alpha * (m0 - p0), p1 + alpha * (m1 - p1)
            if abs(c0 - p0) <= 1e-8 + 1e-5 * abs(p0) and abs(c1 - p1) <= 1e-8 + 1e-5 * abs(p1):
                break  # numpy.allclose to p: this and the smaller pulls are no move
            if here < 0:
                here = 1 if segment_ok(arm, ra, obstacles, radii, margins, lim, x0, x1, x0, x1,
                                       step) else 0  # fmt: skip
            if here == 0:
                break
            if segment_ok(arm, ra, obstacles, radii, margins, lim, x0, x1, c0, c1, step) and (
                segment_ok(arm, ra, obstacles, radii, margins, lim, c0, c1, z0, z1, step)
            ):
                path[k, 0], path[k, 1] = c0, c1
                moved = True
                break
    return moved


def needed_vertices(arm, ra, obstacles, radii, margins, lim, path, step, keep) -> int:
    """The vertices of ``path`` ((m, 2) [rad]) to keep, into ``keep`` (m,) int, and how many:
    greedily, a vertex goes when the last kept one sees the next one (:func:`segment_ok`,
    every ``step`` [rad]); the ends stay."""
    count, last = 1, 0
    keep[0] = 0
    for k in range(1, path.shape[0] - 1):
        a0, a1, b0, b1 = path[last, 0], path[last, 1], path[k + 1, 0], path[k + 1, 1]
        if not segment_ok(arm, ra, obstacles, radii, margins, lim, a0, a1, b0, b1, step):
            keep[count] = k
            count += 1
            last = k
    keep[count] = path.shape[0] - 1
    return count + 1


def shortcut_vertices(arm, ra, obstacles, radii, margins, lim, path, step, keep) -> int:
    """Greedy shortcutting of ``path`` ((m, 2) [rad]): from each kept vertex on to the farthest
    one it sees (:func:`segment_ok`, every ``step`` [rad]), into ``keep`` (m,) int; returns
    how many are kept, or 0 when some kept vertex sees none after it."""
    count, i, last = 1, 0, path.shape[0] - 1
    keep[0] = 0
    while i < last:
        j = last
        while j > i and not segment_ok(arm, ra, obstacles, radii, margins, lim, path[i, 0],
                                       path[i, 1], path[j, 0], path[j, 1], step):  # fmt: skip
            j -= 1
        if j == i:
            return 0
        keep[count] = j
        count += 1
        i = j
    return count


def visible_nodes(arm, limits, obstacles, q0, q1, s_q, nodes, bound, step, inside, sure, out):
    """Which of ``nodes`` ((k, 2) [rad]) the configuration ``(q0, q1)`` [rad] (slack ``s_q``
    [m]) sees in a straight valid line, into ``out`` (k,) bool: the rule of
    :meth:`ExactGridPlanner._visible <sharedtable.sim.planning.exact.ExactGridPlanner._visible>`
    with its floats (valid without stepping where both ends lie ``inside`` [rad] within the
    joint ``limits`` and ``s_q + bound[k] - L`` exceeds ``sure`` [m], ``bound`` the nodes'
    slack bounds; else by safe stepping, :func:`sharedtable.kernels.segment_valid`)."""
    lo0, hi0, lo1, hi1 = limits
    l1, l2 = arm[3], arm[4]
    q_inside = q0 > lo0 + inside and q0 < hi0 - inside and q1 > lo1 + inside and q1 < hi1 - inside
    for k in range(nodes.shape[0]):
        n0, n1 = nodes[k, 0], nodes[k, 1]
        reach = (l1 + l2) * abs(n0 - q0) + l2 * abs(n1 - q1)
        ok = (
            q_inside
            and n0 > lo0 + inside and n0 < hi0 - inside and n1 > lo1 + inside and n1 < hi1 - inside
            and s_q >= 0.0
            and s_q + bound[k] - reach > sure
        )  # fmt: skip
        out[k] = ok or kernels.segment_valid(arm, limits, obstacles, q0, q1, n0, n1, step, s_q)


kernels.register(
    globals(),
    (
        "config_slack",
        "clearance_to",
        "to_links",
        "segment_ok",
        "segments_valid",
        "corner_cuts",
        "relax_pass",
        "needed_vertices",
        "shortcut_vertices",
        "visible_nodes",
    ),
)
