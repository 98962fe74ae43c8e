"""The two planar arms as capsules, their held blocks and the robot's safety zone.

Each link is drawn as a true capsule in data units (a stadium polygon of the arm's capsule
radius [m] around the link segment), so the picture shows exactly the shapes the simulator's
clearance is measured between.

**Safety-zone convention.** The zone is drawn around the *robot's* capsules: a translucent
band of width ``stop_distance_m`` outside the robot's links (so its outline is at
``radius + stop_distance_m`` from the link axes). The safety monitor halts the robot exactly
when the human's capsule enters this band (capsule clearance < ``stop_distance_m``), and the
band turns red while the robot is halted. A dashed outline at ``radius + resume_distance_m``
shows where the human must withdraw to for the robot to resume.

All functions are pure functions of their arguments; matplotlib is imported inside them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np

from sharedtable.board import Block, Owner
from sharedtable.geometry import ArmGeometry
from sharedtable.viz import palette

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes


@lru_cache(maxsize=4)
def _half_circle(n: int) -> np.ndarray:
    """``n + 1`` unit vectors from -90 to +90 degrees, as (n + 1, 2)."""
    t = np.linspace(-math.pi / 2, math.pi / 2, n + 1)
    return np.stack([np.cos(t), np.sin(t)], -1)


def capsule_polygon(p0: Sequence[float], p1: Sequence[float], radius: float, n: int = 16) -> Any:
    """Vertices (2 n + 2, 2) [m] of the capsule of ``radius`` [m] around segment p0-p1.

    The polygon runs counter-clockwise (so that several capsules in one compound path fill
    their union with the non-zero winding rule).
    """
    return capsule_polygons((p0, p1), radius, n)[0]


def capsule_polygons(points: Sequence[Sequence[float]], radius: float, n: int = 16) -> Any:
    """:func:`capsule_polygon` of each link of the polyline ``points`` (k, 2) [m]: an array
    (k - 1, 2 n + 2, 2) [m], computed at once."""
    p = np.asarray(points, dtype=float)
    d = p[1:] - p[:-1]
    a = np.where(np.hypot(d[:, 0], d[:, 1]) > 1e-12, np.arctan2(d[:, 1], d[:, 0]), 0.0)
    c, s = np.cos(a)[:, None], np.sin(a)[:, None]
    u = _half_circle(n)
    rot = radius * np.stack([c * u[:, 0] - s * u[:, 1], s * u[:, 0] + c * u[:, 1]], -1)
    return np.concatenate([rot + p[1:, None], p[:-1, None] - rot], axis=1)


def capsules_path(points: np.ndarray, radius: float) -> Any:
    """A compound matplotlib Path: one capsule of ``radius`` [m] per link of ``points`` (3, 2).

    Both capsules are counter-clockwise, so a filled patch covers their union once (no darker
    overlap at the elbow, even when translucent).
    """
    from matplotlib.path import Path as MplPath

    verts, codes = [], []
    for i in range(len(points) - 1):
        poly = capsule_polygon(points[i], points[i + 1], radius)
        verts += [*poly, poly[0]]
        codes += [MplPath.MOVETO] + [MplPath.LINETO] * (len(poly) - 1) + [MplPath.CLOSEPOLY]
    return MplPath(np.asarray(verts), codes)


def arm_color(owner: Owner) -> str:
    """The colour of ``owner``'s arm."""
    return palette.ROBOT_ARM if owner is Owner.ROBOT else palette.HUMAN_ARM


def zone_color(step: Mapping[str, Any]) -> str:
    """The safety zone's colour for a logged step: red while ``step['stopped']``, else blue."""
    return palette.ZONE_STOPPED if step.get("stopped") else palette.ZONE_OK


def zone_alpha(step: Mapping[str, Any]) -> float:
    """The safety zone's opacity for a logged step (more opaque while stopped)."""
    return palette.ZONE_STOPPED_ALPHA if step.get("stopped") else palette.ZONE_ALPHA


def draw_arm(
    ax: Axes,
    arm: ArmGeometry,
    q: Sequence[float],
    owner: Owner,
    label: str | None = None,
    zorder: float = 5,
) -> list:
    """Draw one arm at joint angles ``q`` [rad] as capsules, with its base and joints marked.

    Args:
        ax: the axes (table frame, metres).
        arm: the arm's geometry (base [m], links [m], capsule radius [m]).
        q: joint angles ``(q1, q2)`` [rad].
        owner: whose arm (sets the colour).
        label: text written beside the base (e.g. ``"robot"``), or None.
        zorder: drawing order of the links.

    Returns:
        The artists added.
    """
    from matplotlib.patches import Circle, PathPatch, Rectangle

    pts = arm.fk(np.asarray(q, dtype=float))
    color = arm_color(owner)
    out: list = [
        ax.add_patch(
            PathPatch(
                capsules_path(pts, arm.radius),
                facecolor=color,
                edgecolor=palette.ARM_EDGE,
                linewidth=0.8,
                alpha=0.85,
                zorder=zorder,
            )
        )
    ]
    r = arm.radius
    bx, by = arm.base_xy
    out.append(
        ax.add_patch(
            Rectangle(
                (bx - 1.3 * r, by - 1.3 * r),
                2.6 * r,
                2.6 * r,
                facecolor=palette.ARM_EDGE,
                edgecolor=palette.ARM_EDGE,
                zorder=zorder + 0.2,
            )
        )
    )
    for p, rr in ((pts[1], 0.45 * r), (pts[2], 0.35 * r)):  # elbow, hand
        out.append(
            ax.add_patch(
                Circle(
                    p,
                    rr,
                    facecolor="white",
                    edgecolor=palette.ARM_EDGE,
                    lw=0.6,
                    zorder=zorder + 0.2,
                )
            )
        )
    if label:
        outward = -1.0 if by < 0 else 1.0  # away from the table
        out.append(
            ax.text(
                bx,
                by + outward * 1.6 * r,
                label,
                ha="center",
                va="top" if outward < 0 else "bottom",
                fontsize=7,
                color=palette.ARM_EDGE,
                zorder=zorder + 0.3,
            )
        )
    return out


def draw_safety_zone(
    ax: Axes,
    robot_arm: ArmGeometry,
    q_robot: Sequence[float],
    stop_distance_m: float,
    resume_distance_m: float | None = None,
    stopped: bool = False,
    zorder: float = 2,
) -> list:
    """Draw the robot's safety zone (see the module docstring for the convention).

    Args:
        ax: the axes (table frame, metres).
        robot_arm: the robot's arm geometry.
        q_robot: the robot's joint angles [rad].
        stop_distance_m: band width beyond the robot's capsules [m] (the stop threshold).
        resume_distance_m: if given, a dashed outline this far beyond the capsules [m].
        stopped: colour the band red (robot halted by the safety monitor).
        zorder: drawing order.

    Returns:
        The artists added (the band first).
    """
    from matplotlib.patches import PathPatch

    pts = robot_arm.fk(np.asarray(q_robot, dtype=float))
    step = {"stopped": stopped}
    out = [
        ax.add_patch(
            PathPatch(
                capsules_path(pts, robot_arm.radius + stop_distance_m),
                facecolor=zone_color(step),
                edgecolor="none",
                alpha=zone_alpha(step),
                zorder=zorder,
            )
        )
    ]
    if resume_distance_m is not None:
        out.append(
            ax.add_patch(
                PathPatch(
                    capsules_path(pts, robot_arm.radius + resume_distance_m),
                    fill=False,
                    edgecolor=zone_color(step),
                    linewidth=0.7,
                    linestyle=(0, (3, 2)),
                    alpha=0.8,
                    zorder=zorder,
                )
            )
        )
    return out


def draw_held_block(
    ax: Axes, arm: ArmGeometry, q: Sequence[float], block: Block, cell_size: float
) -> list:
    """Draw ``block`` at the hand of ``arm`` (joint angles ``q`` [rad]); returns the artists."""
    from sharedtable.viz.board import draw_block

    hand = arm.hand(np.asarray(q, dtype=float))
    return draw_block(ax, hand, block, cell_size, zorder=6)


__all__ = [
    "arm_color",
    "capsule_polygon",
    "capsule_polygons",
    "capsules_path",
    "draw_arm",
    "draw_held_block",
    "draw_safety_zone",
    "zone_alpha",
    "zone_color",
]
