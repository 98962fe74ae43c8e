"""The paper's motion primitive on the UR5, planned as time-parameterised joint trajectories.

Sec. VII-B: "waypoints for the robot end-effector [...] at a fixed vertical offset from the
grid", a Cartesian path to them, then "a vertical move down to either grab or drop the block
and then back up", joint speed limited to 0.314 rad/s. Here:

* the tool points straight down with a fixed yaw in the table frame (its fingers stay
  aligned with the grid), its TCP ``hover_height_m`` above the table for lateral moves and
  at ``grasp_height_m`` (the block's centre: half of 0.75 cell) to grasp or release;
* every motion is a straight Cartesian line of the TCP, sampled every ``path_step_m`` and
  solved by the analytic IK (:mod:`.ur5`) on the branch nearest the previous sample (windings
  included), so the joint path is continuous; two samples whose joints differ by more than
  ``max_joint_step_rad`` are bisected until they do not, and a line that cannot be made
  continuous (a singularity on the way) is refused;
* each line is time-parameterised from rest to rest (:mod:`.trajectory`) at
  ``max_joint_speed_rad_s`` and ``max_joint_accel_rad_s2`` (1.4 rad/s^2, URScript's default
  joint acceleration); the gripper takes ``gripper_time_s`` to close or open (0.5 s, an
  electric parallel gripper's full stroke; the paper does not state its gripper).

IK branch: the one nearest (in joints 2-5) the UR5's standard top-down posture
``(-pi/2, pi/2, -pi/2, -pi/2)``: shoulder towards the table, elbow up, wrist down. The rest
pose (home) is the TCP at hover height over the robot's edge of the grid, centred.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from sharedtable.board import Location
from sharedtable.errors import SharedTableError
from sharedtable.geometry import TableGeometry
from sharedtable.robots.placement import TablePlacement
from sharedtable.robots.trajectory import JointTrajectory, time_parameterise
from sharedtable.robots.ur5 import UR5, nearest_winding, within_limits, wrap

PAPER_JOINT_SPEED_RAD_S = 0.314  # [rad/s] Sec. VII-B
URSCRIPT_JOINT_ACCEL_RAD_S2 = 1.4  # [rad/s^2] URScript movej default
REFERENCE_POSTURE = np.array([-math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2])  # q2..q5
TOOL_DOWN = np.diag([1.0, -1.0, -1.0])  # tool axes in the table frame: z down, x along +x


@dataclass(frozen=True)
class PrimitiveConfig:
    """Parameters of the motion primitive (units in the names).

    Attributes:
        hover_height_m: [m] TCP height above the table for the lateral waypoints.
        grasp_height_m: [m] TCP height to grasp or release; None = the block's centre
            (0.75 cell / 2).
        max_joint_speed_rad_s: [rad/s] every joint's speed limit.
        max_joint_accel_rad_s2: [rad/s^2] path (leading joint) acceleration limit.
        gripper_time_s: [s] to close or open the gripper.
        path_step_m: [m] Cartesian sampling step of the lines.
        max_joint_step_rad: [rad] largest joint change allowed between two samples.
    """

    hover_height_m: float = 0.15
    grasp_height_m: float | None = None
    max_joint_speed_rad_s: float = PAPER_JOINT_SPEED_RAD_S
    max_joint_accel_rad_s2: float = URSCRIPT_JOINT_ACCEL_RAD_S2
    gripper_time_s: float = 0.5
    path_step_m: float = 0.005
    max_joint_step_rad: float = 0.02

    def __post_init__(self) -> None:
        for name in (
            "hover_height_m",
            "max_joint_speed_rad_s",
            "max_joint_accel_rad_s2",
            "path_step_m",
            "max_joint_step_rad",
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise SharedTableError(f"{name} must be a positive number, got {v!r}")
        if not (math.isfinite(self.gripper_time_s) and self.gripper_time_s >= 0):
            raise SharedTableError(f"gripper_time_s must be >= 0, got {self.gripper_time_s!r}")
        if self.max_joint_speed_rad_s > math.pi:
            raise SharedTableError(
                f"max_joint_speed_rad_s {self.max_joint_speed_rad_s} exceeds the UR5's pi rad/s"
            )


@dataclass(frozen=True)
class Step:
    """One piece of a primitive: a joint motion, or a gripper action.

    Attributes:
        kind: ``motion`` (a straight TCP line), ``gripper``, or ``joint`` (a joint-space move to
            the rest pose from an unknown pose: ``ur-rtde`` only).
        duration_s: [s].
        trajectory: the joint trajectory (motion).
        goal_m: [m] the TCP's goal in the table frame (motion).
        close: True to close, False to open (gripper).
    """

    kind: Literal["motion", "gripper", "joint"]
    duration_s: float
    trajectory: JointTrajectory | None = None
    goal_m: np.ndarray | None = None
    close: bool | None = None


class PrimitivePlanner:
    """Plans the primitive's steps for a UR5 at a table placement (see module docstring)."""

    def __init__(
        self,
        geometry: TableGeometry,
        placement: TablePlacement,
        ur5: UR5 | None = None,
        config: PrimitiveConfig | None = None,
    ) -> None:
        self.geometry = geometry
        self.placement = placement
        self.ur5 = ur5 or UR5()
        self.config = config or PrimitiveConfig()
        g = self.config.grasp_height_m
        self.grasp_height_m = 0.75 * geometry.cell_size / 2 if g is None else g
        if not (math.isfinite(self.grasp_height_m) and self.grasp_height_m >= 0):
            raise SharedTableError(f"grasp height must be >= 0 m, got {self.grasp_height_m!r}")
        if self.config.hover_height_m <= self.grasp_height_m:
            raise SharedTableError("the hover height must be above the grasp height")
        self.home_q = self.solve(self.home_point_m())

    # ------------------------------------------------------------------ points and poses
    def home_point_m(self) -> np.ndarray:
        """[m] the rest TCP position: over the robot's edge of the grid, centred."""
        return np.array([0.0, self.geometry.half_depth, self.config.hover_height_m])

    def above_m(self, location: Location, height_m: float | None = None) -> np.ndarray:
        """[m] the TCP position over a cell or slot centre (default: at hover height)."""
        xy = self.geometry.location_xy(location)
        h = self.config.hover_height_m if height_m is None else height_m
        return np.array([float(xy[0]), float(xy[1]), h])

    def tool_pose_base(self, point_m: np.ndarray) -> np.ndarray:
        """The 4 x 4 TCP pose in the base frame for a table point [m], tool down."""
        t = np.eye(4)
        t[:3, :3] = TOOL_DOWN
        t[:3, 3] = point_m
        return self.placement.pose_to_base(t)

    def tcp_m(self, q: np.ndarray) -> np.ndarray:
        """[m] the TCP's table-frame position at joint angles ``q``."""
        return self.placement.base_to_table(self.ur5.fk(q)[:3, 3])

    # ------------------------------------------------------------------ inverse kinematics
    def solve(self, point_m: np.ndarray, reference: np.ndarray | None = None) -> np.ndarray:
        """Joint angles [rad] putting the TCP at a table point, tool down.

        With ``reference``: the solution (and winding) nearest it; without: the one nearest
        the standard posture (module docstring).

        Raises:
            SharedTableError: unreachable within the joint limits.
        """
        pose = self.tool_pose_base(point_m)
        with np.errstate(over="ignore", invalid="ignore"):  # a point far off: no solution
            sols = self.ur5.ik(pose, verify=False)
        if not sols:
            xyz = ", ".join(f"{v:.3f}" if abs(v) < 1e6 else f"{v:.3g}" for v in point_m[:3])
            raise SharedTableError(
                f"table point ({xyz}) m is out of the UR5's reach at this placement"
            )
        if reference is None:
            best = wrap(
                min(sols, key=lambda q: float(np.abs(wrap(q[1:5] - REFERENCE_POSTURE)).sum()))
            )
        else:
            cands = [nearest_winding(q, reference) for q in sols]
            cands = [q for q in cands if within_limits(q)]
            if not cands:
                raise SharedTableError("no IK solution within the joint limits")
            best = min(cands, key=lambda q: float(np.abs(q - reference).max()))
        if self.ur5.pose_error(best, pose) > 1e-6:  # the analytic solution is checked by FK
            raise SharedTableError(
                f"IK failed at table point ({point_m[0]:.3f}, {point_m[1]:.3f}, "
                f"{point_m[2]:.3f}) m (numerically degenerate pose)"
            )
        return best

    def line(self, q_start: np.ndarray, goal_m: np.ndarray) -> np.ndarray:
        """A continuous joint path (N, 6) [rad] for the TCP's straight line from where it is
        at ``q_start`` to ``goal_m`` (table frame) [m].

        Raises:
            SharedTableError: unreachable, or no continuous path (a singularity on the way).
        """
        a = self.tcp_m(q_start)
        b = np.asarray(goal_m, float)
        n = max(1, math.ceil(np.linalg.norm(b - a) / self.config.path_step_m))
        path = [np.asarray(q_start, float)]
        u_prev = 0.0
        for k in range(1, n + 1):
            self._extend(path, a, b, u_prev, k / n, depth=0)
            u_prev = k / n
        return np.array(path)

    def _extend(self, path: list, a, b, u0: float, u1: float, depth: int) -> None:
        q = self.solve(a + u1 * (b - a), reference=path[-1])
        if np.abs(q - path[-1]).max() <= self.config.max_joint_step_rad:
            path.append(q)
            return
        if depth >= 12:
            p = a + u1 * (b - a)
            raise SharedTableError(
                f"no continuous joint path near ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m "
                "(a singularity on the way)"
            )
        mid = (u0 + u1) / 2
        self._extend(path, a, b, u0, mid, depth + 1)
        self._extend(path, a, b, mid, u1, depth + 1)

    # ------------------------------------------------------------------ steps
    def motion(self, q_start: np.ndarray, goal_m: np.ndarray) -> Step:
        """The time-parameterised straight move of the TCP to ``goal_m`` [m]."""
        traj = self.retime(self.line(q_start, goal_m))
        return Step("motion", traj.duration_s, trajectory=traj, goal_m=np.asarray(goal_m, float))

    def retime(self, q_path: np.ndarray) -> JointTrajectory:
        """A joint path timed from rest to rest at the configured limits."""
        c = self.config
        return time_parameterise(q_path, c.max_joint_speed_rad_s, c.max_joint_accel_rad_s2)

    def gripper(self, close: bool) -> Step:
        return Step("gripper", self.config.gripper_time_s, close=close)

    def plan_move(self, q: np.ndarray, goal_m: np.ndarray) -> list[Step]:
        """Up to hover height if below it, then straight to ``goal_m`` at hover height."""
        steps = []
        tcp = self.tcp_m(q)
        hover = self.config.hover_height_m
        if tcp[2] < hover - 1e-4:
            up = np.array([tcp[0], tcp[1], hover])
            steps.append(self.motion(q, up))
            q = steps[-1].trajectory.end
        steps.append(self.motion(q, goal_m))
        return steps

    def plan_vertical(self, q: np.ndarray, close: bool) -> list[Step]:
        """Down to the grasp height under the tool, the gripper, back up to hover height."""
        tcp = self.tcp_m(q)
        down = self.motion(q, np.array([tcp[0], tcp[1], self.grasp_height_m]))
        up = self.motion(
            down.trajectory.end, np.array([tcp[0], tcp[1], self.config.hover_height_m])
        )
        return [down, self.gripper(close), up]

    # ------------------------------------------------------------------ checks
    def reach(self, location: Location) -> dict:
        """Reachability of a cell or slot at grasp and hover height (the tests' report).

        Returns: ``ik_residual_m`` (worst FK error of the chosen solutions), ``within_limits``,
        ``self_clearance_m`` (smallest non-adjacent capsule distance), ``link_height_m``
        (lowest surface point of the moving links, tool excluded, above the table).
        """
        out = {"ik_residual_m": 0.0, "within_limits": True}
        clear, low = math.inf, math.inf
        for h in (self.grasp_height_m, self.config.hover_height_m):
            p = self.above_m(location, h)
            q = self.solve(p, reference=self.home_q)
            out["ik_residual_m"] = max(
                out["ik_residual_m"], float(np.linalg.norm(self.tcp_m(q) - p))
            )
            out["within_limits"] &= within_limits(q)
            clear = min(clear, self.ur5.self_collision_clearance(q))
            low = min(low, self.table_capsules(q).lowest_z_m(exclude=("base", "tool")))
        out["self_clearance_m"] = clear
        out["link_height_m"] = low
        return out

    def table_capsules(self, q: np.ndarray):
        """The arm's capsules in the table frame at ``q``."""
        from sharedtable.robots.capsules import Capsules

        segs, radii, names = self.ur5.capsules(q)
        return Capsules(self.placement.base_to_table(segs), radii, names)
