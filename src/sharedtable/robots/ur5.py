"""The UR5: standard DH kinematics, the analytic inverse kinematics, link capsules, limits.

Frames and parameters are Universal Robots' published standard Denavit-Hartenberg model of
the UR5 (CB-series): ``A_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``, lengths in metres, angles
in radians, the base frame z up through joint 1. The tool centre point (TCP) is
``tool_length_m`` along the flange's z axis.

Inverse kinematics is the closed form of K. P. Hawkins, "Analytic inverse kinematics for the
Universal Robots UR-5/UR-10 arms" (Georgia Tech, 2013): joint 1 from the wrist-2 position,
joint 5 from the flange position, joint 6 from the orientation, joints 2-4 from the planar
3-link problem. Up to 8 solutions (shoulder left/right x wrist up/down x elbow up/down); every
solution is checked by forward kinematics before it is returned.

Joint limits: +/-2 pi on every joint (the UR5's working range, +/-360 deg); maximum joint
speed pi rad/s (180 deg/s), of which the paper's 0.314 rad/s is a tenth.

Link capsules (:func:`link_capsules`) follow the arm's physical offsets along the shoulder,
elbow and wrist axes (0.13585 m and 0.01615 m, UR's published link offsets); the radii are
those of the UR5's housings, rounded up (base 0.075 m, upper arm 0.06 m, forearm 0.045 m,
wrist 0.045 m) and a gripper radius for the tool.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

TWO_PI = 2.0 * math.pi

# Standard DH parameters of the UR5 [m, rad] (Universal Robots).
D1 = 0.089159
A2 = -0.425
A3 = -0.39225
D4 = 0.10915
D5 = 0.09465
D6 = 0.0823
DH_A = (0.0, A2, A3, 0.0, 0.0, 0.0)
DH_D = (D1, 0.0, 0.0, D4, D5, D6)
DH_ALPHA = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)

JOINT_LIMIT_RAD = TWO_PI  # [rad] |q_i| <= 2 pi on every joint
MAX_JOINT_SPEED_RAD_S = math.pi  # [rad/s] the UR5's own joint speed limit
SHOULDER_OFFSET_M = 0.13585  # [m] upper arm's offset along the shoulder axis
ELBOW_OFFSET_M = 0.01615  # [m] forearm's offset along the elbow axis (0.13585 - 0.1197)

# Capsule bodies for the self-collision check, in chain order.
BODIES = ("base", "upper_arm", "forearm", "wrist", "tool")
BODY_RADIUS_M = {"base": 0.075, "upper_arm": 0.06, "forearm": 0.045, "wrist": 0.045}


def dh(q: float, d: float, a: float, alpha: float) -> np.ndarray:
    """One standard DH transform ``Rz(q) Tz(d) Tx(a) Rx(alpha)`` (4 x 4)."""
    cq, sq = math.cos(q), math.sin(q)
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array(
        [
            [cq, -sq * ca, sq * sa, a * cq],
            [sq, cq * ca, -cq * sa, a * sq],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def _inv(t: np.ndarray) -> np.ndarray:
    r, p = t[:3, :3], t[:3, 3]
    out = np.eye(4)
    out[:3, :3] = r.T
    out[:3, 3] = -r.T @ p
    return out


def wrap(q: np.ndarray) -> np.ndarray:
    """Angles [rad] wrapped to (-pi, pi]."""
    return -((-np.asarray(q, float) + math.pi) % TWO_PI - math.pi)


@dataclass(frozen=True)
class UR5:
    """The UR5 arm with a tool.

    Attributes:
        tool_length_m: [m] TCP distance from the flange along its z axis (gripper length).
        tool_radius_m: [m] radius of the tool's capsule (flange to TCP).
    """

    tool_length_m: float = 0.15
    tool_radius_m: float = 0.045

    # ------------------------------------------------------------------ forward
    def frames(self, q: np.ndarray) -> list[np.ndarray]:
        """Base-frame poses (4 x 4) of frames 0..6 and the TCP (8 transforms)."""
        t = np.eye(4)
        out = [t]
        for i in range(6):
            t = t @ dh(float(q[i]), DH_D[i], DH_A[i], DH_ALPHA[i])
            out.append(t)
        tcp = t.copy()
        tcp[:3, 3] = t[:3, 3] + self.tool_length_m * t[:3, 2]
        out.append(tcp)
        return out

    def fk(self, q: np.ndarray) -> np.ndarray:
        """TCP pose (4 x 4) in the base frame for joint angles ``q`` (6,) [rad]."""
        return self.frames(q)[-1]

    def flange_from_tcp(self, tcp: np.ndarray) -> np.ndarray:
        """The flange pose (frame 6) that puts the TCP at ``tcp`` (4 x 4)."""
        t = np.array(tcp, float)
        t[:3, 3] = t[:3, 3] - self.tool_length_m * t[:3, 2]
        return t

    # ------------------------------------------------------------------ inverse
    def ik(self, tcp: np.ndarray, tol_m: float = 1e-6, verify: bool = True) -> list[np.ndarray]:
        """All inverse-kinematics solutions (each (6,) [rad], in (-pi, pi]) for a TCP pose.

        Hawkins' closed form; with ``verify``, solutions whose forward kinematics miss ``tcp``
        by more than ``tol_m`` [m] (or 1e-6 in rotation) are dropped (without, the caller
        checks the one it picks with :meth:`pose_error`). At the wrist singularity
        (``sin q5 = 0``) joint 6 is set to 0. Windings ``q_i +- 2 pi`` are equivalent; see
        :func:`nearest_winding`.
        """
        t06 = self.flange_from_tcp(tcp)
        p05 = t06 @ np.array([0.0, 0.0, -D6, 1.0])
        r = math.hypot(p05[0], p05[1])
        if r < D4 - 1e-12:
            return []
        psi = math.atan2(p05[1], p05[0])
        phi = math.acos(min(1.0, D4 / r))
        out = []
        p06 = t06[:3, 3]
        rot = t06[:3, :3]
        for q1 in (psi + phi + math.pi / 2, psi - phi + math.pi / 2):
            s1, c1 = math.sin(q1), math.cos(q1)
            c5 = (p06[0] * s1 - p06[1] * c1 - D4) / D6
            if abs(c5) > 1.0 + 1e-9:
                continue
            a5 = math.acos(max(-1.0, min(1.0, c5)))
            for q5 in (a5, -a5):
                s5 = math.sin(q5)
                if abs(s5) < 1e-10:
                    q6 = 0.0
                else:
                    # Rows 0 and 1 of R06 are frame 0's x and y axes seen from frame 6.
                    q6 = math.atan2(
                        (-rot[0, 1] * s1 + rot[1, 1] * c1) / s5,
                        (rot[0, 0] * s1 - rot[1, 0] * c1) / s5,
                    )
                t01 = dh(q1, DH_D[0], DH_A[0], DH_ALPHA[0])
                t45 = dh(q5, DH_D[4], DH_A[4], DH_ALPHA[4])
                t56 = dh(q6, DH_D[5], DH_A[5], DH_ALPHA[5])
                t14 = _inv(t01) @ t06 @ _inv(t56) @ _inv(t45)
                p13 = t14 @ np.array([0.0, -D4, 0.0, 1.0]) - np.array([0.0, 0.0, 0.0, 1.0])
                n13 = float(np.linalg.norm(p13[:3]))
                c3 = (n13 * n13 - A2 * A2 - A3 * A3) / (2.0 * A2 * A3)
                if abs(c3) > 1.0 + 1e-9:
                    continue
                a3 = math.acos(max(-1.0, min(1.0, c3)))
                for q3 in (a3, -a3):
                    q2 = -math.atan2(p13[1], -p13[0]) + math.asin(
                        max(-1.0, min(1.0, A3 * math.sin(q3) / n13))
                    )
                    t12 = dh(q2, DH_D[1], DH_A[1], DH_ALPHA[1])
                    t23 = dh(q3, DH_D[2], DH_A[2], DH_ALPHA[2])
                    t34 = _inv(t12 @ t23) @ t14
                    q4 = math.atan2(t34[1, 0], t34[0, 0])
                    q = wrap(np.array([q1, q2, q3, q4, q5, q6]))
                    if not verify or self.pose_error(q, tcp) <= tol_m:
                        out.append(q)
        return _unique(out)

    def pose_error(self, q: np.ndarray, tcp: np.ndarray) -> float:
        """[m] TCP position error of ``q`` against ``tcp`` (inf if the rotation differs by
        more than 1e-6)."""
        t = self.fk(q)
        if np.abs(t[:3, :3] - np.asarray(tcp)[:3, :3]).max() > 1e-6:
            return math.inf
        return float(np.linalg.norm(t[:3, 3] - np.asarray(tcp)[:3, 3]))

    # ------------------------------------------------------------------ geometry
    def capsules(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
        """The arm's link capsules: segments (K, 2, 3) [m] in the base frame, radii (K,) [m],
        and each capsule's body name (:data:`BODIES`)."""
        return link_capsules(self.frames(q), self.tool_radius_m)

    def self_collision_clearance(self, q: np.ndarray) -> float:
        """[m] smallest surface distance between capsules of non-adjacent bodies."""
        segs, radii, names = self.capsules(q)
        return non_adjacent_clearance(segs, radii, names)


def link_capsules(
    frames: list[np.ndarray], tool_radius_m: float
) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """Capsules of the UR5 from its frames (see the module docstring for the offsets)."""
    o = [f[:3, 3] for f in frames]
    z = [f[:3, 2] for f in frames]
    shoulder = o[1] + SHOULDER_OFFSET_M * z[1]
    elbow_a = o[2] + SHOULDER_OFFSET_M * z[2]
    elbow_b = o[2] + ELBOW_OFFSET_M * z[2]
    wrist1 = o[3] + ELBOW_OFFSET_M * z[3]
    pieces = [
        ("base", o[0], o[1]),
        ("base", o[1], shoulder),
        ("upper_arm", shoulder, elbow_a),
        ("forearm", elbow_b, wrist1),
        ("wrist", wrist1, o[4]),
        ("wrist", o[4], o[5]),
        ("tool", o[5], o[7]),
    ]
    segs = np.array([[a, b] for _, a, b in pieces])
    names = tuple(n for n, _, _ in pieces)
    radii = np.array([BODY_RADIUS_M.get(n, tool_radius_m) for n in names])
    return segs, radii, names


def non_adjacent_clearance(segs: np.ndarray, radii: np.ndarray, names: tuple[str, ...]) -> float:
    """[m] smallest surface distance between capsules whose bodies are two or more apart in
    the chain :data:`BODIES` (adjacent bodies share a joint and always touch)."""
    from sharedtable.robots.capsules import segment_distance_3d

    idx = [BODIES.index(n) for n in names]
    best = math.inf
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            if abs(idx[i] - idx[j]) < 2:
                continue
            d = segment_distance_3d(segs[i, 0], segs[i, 1], segs[j, 0], segs[j, 1])
            best = min(best, d - radii[i] - radii[j])
    return best


def pose_vector(pose: np.ndarray) -> list[float]:
    """A 4 x 4 pose -> the UR controllers' ``[x, y, z, rx, ry, rz]`` (m, rotation vector in rad)."""
    r = np.asarray(pose, float)[:3, :3]
    angle = math.acos(max(-1.0, min(1.0, (np.trace(r) - 1.0) / 2.0)))
    if angle < 1e-9:
        axis = np.zeros(3)
    elif math.pi - angle < 1e-6:  # near a half turn: axis from the diagonal
        axis = np.sqrt(np.maximum((np.diag(r) + 1.0) / 2.0, 0.0))
        i = int(np.argmax(axis))
        for j in range(3):
            if j != i:
                axis[j] = math.copysign(axis[j], r[i, j] + r[j, i])
        axis = axis / np.linalg.norm(axis) * angle
    else:
        axis = (
            np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
            / (2.0 * math.sin(angle))
            * angle
        )
    return [*(float(v) for v in np.asarray(pose)[:3, 3]), *(float(v) for v in axis)]


def pose_matrix(vector: list[float]) -> np.ndarray:
    """UR's ``[x, y, z, rx, ry, rz]`` -> a 4 x 4 pose (Rodrigues' formula)."""
    v = np.asarray(vector, float)
    rv = v[3:]
    angle = float(np.linalg.norm(rv))
    t = np.eye(4)
    if angle > 1e-12:
        k = rv / angle
        kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
        t[:3, :3] = np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * (kx @ kx)
    t[:3, 3] = v[:3]
    return t


def within_limits(q: np.ndarray) -> bool:
    """True when every joint is within +/-2 pi."""
    return bool(np.all(np.abs(np.asarray(q, float)) <= JOINT_LIMIT_RAD + 1e-12))


def nearest_winding(q: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """``q`` with each joint shifted by a multiple of 2 pi to lie nearest ``reference``,
    kept within the joint limits."""
    q = np.asarray(q, float)
    ref = np.asarray(reference, float)
    out = q + TWO_PI * np.round((ref - q) / TWO_PI)
    out -= TWO_PI * np.ceil(np.maximum(out - JOINT_LIMIT_RAD, 0.0) / TWO_PI)
    out += TWO_PI * np.ceil(np.maximum(-JOINT_LIMIT_RAD - out, 0.0) / TWO_PI)
    return out


def _unique(sols: list[np.ndarray]) -> list[np.ndarray]:
    out: list[np.ndarray] = []
    for s in sols:
        if all(np.abs(wrap(s - u)).max() > 1e-9 for u in out):
            out.append(s)
    return out
