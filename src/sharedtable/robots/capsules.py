"""A robot's arm as capsules (segments with radii), in 3D and projected to the table plane.

The planar safety check (the perception pipeline and the ``SafetyMonitor``) measures the
glove's clearance on the table plane, so a backend reports its capsules projected to it
(:meth:`Capsules.planar`): a capsule's shadow on the plane is the capsule of the projected
segment with the same radius. The 3D capsules serve the self-collision and table checks.
Distances use the core's segment distance (Ericson's closest points, exact in 2D and 3D).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sharedtable.geometry import segment_distance


def segment_distance_3d(p0, p1, q0, q1) -> float:
    """[m] distance between segments p0-p1 and q0-q1 (3D points)."""
    return float(
        segment_distance(
            np.asarray(p0, float),
            np.asarray(p1, float),
            np.asarray(q0, float),
            np.asarray(q1, float),
        )
    )


@dataclass(frozen=True)
class Capsules:
    """Capsules in one frame.

    Attributes:
        segments: (K, 2, 3) [m] start and end points.
        radii: (K,) [m].
        names: (K,) the body each capsule belongs to.
    """

    segments: np.ndarray
    radii: np.ndarray
    names: tuple[str, ...] = ()

    def planar(self) -> tuple[np.ndarray, np.ndarray]:
        """Projection to the table plane: segments (K, 2, 2) [m] (x, y) and radii (K,) [m],
        the form :data:`sharedtable.perception.arm.RobotCapsules` takes."""
        return np.array(self.segments[:, :, :2]), np.array(self.radii)

    def lowest_z_m(self, exclude: tuple[str, ...] = ()) -> float:
        """[m] lowest surface point (z minus radius) of the capsules not in ``exclude``."""
        keep = [i for i, n in enumerate(self.names) if n not in exclude] or list(
            range(len(self.radii))
        )
        z = self.segments[keep, :, 2].min(axis=1) - self.radii[keep]
        return float(z.min())

    def clearance_to(self, other: Capsules) -> float:
        """[m] smallest surface distance to another set of capsules (<= 0: contact)."""
        if len(self.radii) == 0 or len(other.radii) == 0:
            return math.inf
        a, b = self.segments, other.segments
        d = segment_distance(a[:, None, 0], a[:, None, 1], b[None, :, 0], b[None, :, 1])
        return float((d - self.radii[:, None] - other.radii[None, :]).min())
