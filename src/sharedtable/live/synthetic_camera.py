"""The synthetic camera source: the project's synthetic camera rendering a simulated table.

The table to render comes from a provider called once per frame (a simulated table drives
the camera); see :class:`SyntheticCamera`. Frames are a video of one table under one light
(:class:`~sharedtable.live.video_render.VideoRenderer`: the lighting is drawn once per camera,
the noise per frame). Part of :mod:`sharedtable.live.cameras`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from sharedtable.board import BoardState
from sharedtable.errors import SharedTableError
from sharedtable.geometry import TableGeometry
from sharedtable.live.cameras import DEFAULT_FPS, Frame, _Source, check_fps, check_resolution

if TYPE_CHECKING:
    from sharedtable.perception.arm import RobotCapsules
    from sharedtable.perception.synthetic import CameraPose, RenderOptions


@dataclass(frozen=True)
class TableSnapshot:
    """What a simulated table looks like now (what the synthetic camera renders).

    Attributes:
        board: the blocks, drawn in their cells and slots (the slots lie beside the grid, in
            the camera's view).
        human_q: [rad] the planar human arm's joint angles (the glove follows it), or None
            (no arm in view).
        robot_q: [rad] the planar robot arm's joint angles; None = at rest.
        robot_capsules: another robot's arm on the table plane (segments (K, 2, 2) [m],
            radii (K,) [m], e.g. ``backend.planar_capsules()``), drawn instead of the planar arm.
        carried: block id -> [m] table point where a carried block is drawn instead of its
            cell (a block in a hand); ids missing here are drawn at their location.
    """

    board: BoardState
    human_q: tuple[float, float] | None = None
    robot_q: tuple[float, float] | None = None
    robot_capsules: RobotCapsules | None = None
    carried: Mapping[str, tuple[float, float]] = field(default_factory=dict)


class SyntheticCamera(_Source):
    """The project's synthetic overhead camera rendering a simulated table, frame by frame.

    Args:
        provider: called once per frame; returns the :class:`TableSnapshot` to render (the
            simulated table's state at this frame's time ``index / fps``).
        geometry: the table.
        rng: draws the rendering noise and each block's fixed placement jitter.
        fps: [1/s] frame rate (timestamps only).
        resolution: [px] image size; the default camera fits about 1.25 m of table across.
        camera: the camera pose (default: 1.2 m above the grid centre, looking down).
        options: image degradations (default :class:`RenderOptions`).
        max_frames: end the stream after this many frames (None: endless).
        jitter_cells: each block sits up to this fraction of a cell off its cell centre, and
            turned up to 0.1 rad, drawn once per block and location (blocks do not shake).
        glove_radius_m: [m] half the width of the gloved arm (the simulated table uses its
            planar human arm's radius, so that the glove's clearance is the arms' clearance).
    """

    name = "synthetic"

    def __init__(
        self,
        provider: Callable[[], TableSnapshot],
        geometry: TableGeometry,
        rng: np.random.Generator,
        *,
        fps: float | None = None,
        resolution: tuple[int, int] | None = None,
        camera: CameraPose | None = None,
        options: RenderOptions | None = None,
        max_frames: int | None = None,
        jitter_cells: float = 0.04,
        glove_radius_m: float = 0.03,
    ) -> None:
        from sharedtable.perception.synthetic import CameraPose, RenderOptions

        self.provider = provider
        self.geometry = geometry
        self.rng = rng
        self._fps = check_fps(fps) or DEFAULT_FPS
        size = check_resolution(resolution) or (camera.image_size if camera else (640, 480))
        if camera is None:
            camera = CameraPose(focal_px=620.0 * size[0] / 640.0, image_size=size)
        elif camera.image_size != size:
            raise SharedTableError(
                f"camera image size {camera.image_size} differs from the resolution {size}"
            )
        self.camera = camera
        self._resolution = size
        self.options = options or RenderOptions()
        from sharedtable.live.video_render import VideoRenderer

        self.renderer = VideoRenderer(camera, geometry, rng, self.options)
        self.max_frames = max_frames
        self.jitter_cells = jitter_cells
        self.glove_radius_m = glove_radius_m
        self._jitter: dict[tuple[str, str], tuple[float, float, float]] = {}
        self._index = 0

    @classmethod
    def from_spec(cls, target: str, **kwargs: Any) -> SyntheticCamera:
        """Open from a spec: needs ``provider``, ``geometry`` and ``rng`` keyword arguments."""
        missing = [k for k in ("provider", "geometry", "rng") if kwargs.get(k) is None]
        if missing:
            raise SharedTableError(
                "the synthetic camera renders a simulated table: it needs "
                + ", ".join(missing)
                + " (the live engine provides them)"
            )
        return cls(**kwargs)

    def empty_image(self) -> np.ndarray:
        """The empty table seen by this camera (to calibrate the pipeline on)."""
        from sharedtable.perception.synthetic import Scene

        return self.renderer.render(Scene())[0]

    def scene(self, snap: TableSnapshot):
        """The renderer's :class:`~sharedtable.perception.synthetic.Scene` of a snapshot."""
        from sharedtable.perception.synthetic import Scene, SceneBlock

        blocks = []
        cs = self.geometry.cell_size
        for b in snap.board.blocks:
            carried = snap.carried.get(b.id)
            key = (b.id, str(b.location) if carried is None else "carried")
            if key not in self._jitter:
                dx, dy = self.rng.uniform(-self.jitter_cells, self.jitter_cells, 2) * cs
                self._jitter[key] = (float(dx), float(dy), float(self.rng.uniform(-0.1, 0.1)))
            dx, dy, ang = self._jitter[key]
            if carried is None:
                xy = self.geometry.location_xy(b.location) + (dx, dy)
            else:
                xy = np.asarray(carried, float)
            blocks.append(SceneBlock(b.id, b.owner, (float(xy[0]), float(xy[1])), ang, 0.75 * cs))
        return Scene(
            tuple(blocks),
            human_q=snap.human_q,
            robot_q=snap.robot_q,
            robot_capsules=snap.robot_capsules,
            glove_radius=self.glove_radius_m,
        )

    def read(self) -> Frame | None:
        if self.max_frames is not None and self._index >= self.max_frames:
            return None
        scene = self.scene(self.provider())
        image, truth = self.renderer.render(scene)
        frame = Frame(image, self._index, self._index / self._fps, truth)
        self._index += 1
        return frame
