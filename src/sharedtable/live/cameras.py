"""Camera sources behind one interface: synthetic, video file, image folder or file, device.

Every source implements :class:`CameraSource`: ``read()`` returns the next :class:`Frame`
(a BGR ``uint8`` image of ``resolution``, its index and timestamp [s]) or ``None`` at the end
of a finite stream; ``close()`` releases it. Sources are iterable and context managers.

Options shared by all sources:

* ``fps`` [1/s]: the frame rate delivered. A video file or a device faster than ``fps`` is
  decimated by timestamp (a frame is kept when its timestamp reaches the next tick of
  ``1/fps``); a rate above a video's own is refused. Image folders and the synthetic camera
  stamp frame ``i`` at ``i / fps``. Sources never sleep: pacing is the caller's job.
* ``resolution`` (width, height) [px]: frames of another size are resized (``INTER_AREA``),
  so every frame of a stream has one size (the calibration's).

Registry :data:`CAMERAS` (``synthetic``, ``video``, ``folder``, ``image``, ``device``);
:func:`open_camera` opens a spec string (``KIND:TARGET``, or a path / device index whose kind is
inferred). OpenCV and the renderer are imported when a source is opened, not with this module.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import numpy as np

from sharedtable.board import BoardState, Cell
from sharedtable.errors import SharedTableError
from sharedtable.geometry import TableGeometry
from sharedtable.registry import Registry

if TYPE_CHECKING:
    from sharedtable.perception.arm import RobotCapsules
    from sharedtable.perception.synthetic import CameraPose, GroundTruth, RenderOptions

DEFAULT_FPS = 30.0  # [1/s] when neither the option nor the source gives a rate
MAX_FPS = 1000.0  # [1/s]
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp", ".pgm", ".ppm")


@dataclass(frozen=True)
class Frame:
    """One camera frame.

    Attributes:
        image: BGR uint8 image (height, width, 3).
        index: frame number in the delivered stream, from 0.
        t_s: [s] timestamp: the video position, ``index / fps`` (folders, synthetic), or the
            device's monotonic time since it was opened.
        truth: the renderer's ground truth (synthetic camera only; never for perception).
    """

    image: np.ndarray
    index: int
    t_s: float
    truth: GroundTruth | None = None


@runtime_checkable
class CameraSource(Protocol):
    """What every camera source provides."""

    name: str

    @property
    def fps(self) -> float:
        """[1/s] nominal frame rate of the delivered stream."""
        ...

    @property
    def resolution(self) -> tuple[int, int]:
        """[px] (width, height) of every delivered frame."""
        ...

    def read(self) -> Frame | None:
        """The next frame, or None at the end of a finite stream.

        Raises:
            SharedTableError: the source failed (unreadable file, device gone).
        """
        ...

    def close(self) -> None:
        """Release the source (idempotent)."""
        ...


# --------------------------------------------------------------------------- options
def check_fps(fps: float | None) -> float | None:
    """``fps`` [1/s] if finite and in (0, MAX_FPS], else a one-line error."""
    if fps is None:
        return None
    if not (math.isfinite(fps) and 0 < fps <= MAX_FPS):
        raise SharedTableError(f"frame rate must be in (0, {MAX_FPS:g}] fps, got {fps!r}")
    return float(fps)


def check_resolution(resolution: tuple[int, int] | None) -> tuple[int, int] | None:
    """``(width, height)`` [px] within the image size limits, else a one-line error."""
    if resolution is None:
        return None
    from sharedtable.perception.sources import MAX_IMAGE_PIXELS, MIN_IMAGE_SIDE_PX

    w, h = (int(v) for v in resolution)
    if min(w, h) < MIN_IMAGE_SIDE_PX or w * h > MAX_IMAGE_PIXELS:
        raise SharedTableError(
            f"resolution {w}x{h} px out of range: each side at least {MIN_IMAGE_SIDE_PX} px, "
            f"at most {MAX_IMAGE_PIXELS / 1e6:.1f} megapixels"
        )
    return w, h


def parse_resolution(text: str) -> tuple[int, int]:
    """Parse ``"640x480"`` into ``(640, 480)`` [px]."""
    try:
        w, h = (int(v) for v in str(text).lower().split("x"))
    except ValueError:
        raise SharedTableError(
            f"bad resolution {text!r}: expected WIDTHxHEIGHT, e.g. 640x480"
        ) from None
    return check_resolution((w, h))  # type: ignore[return-value]


def _open_capture(factory: Callable[[Any], Any] | None, target: Any) -> Any:
    """``factory(target)`` (default ``cv2.VideoCapture``) with OpenCV's own warnings muted:
    a failure to open is reported as one ``error:`` line by the caller."""
    if factory is not None:
        return factory(target)
    import cv2
    from cv2.utils import logging as cv_log

    level = cv_log.getLogLevel()
    cv_log.setLogLevel(cv_log.LOG_LEVEL_SILENT)
    try:
        return cv2.VideoCapture(target)
    finally:
        cv_log.setLogLevel(level)


def _fit(image: np.ndarray, resolution: tuple[int, int] | None) -> np.ndarray:
    if resolution is None or (image.shape[1], image.shape[0]) == resolution:
        return image
    import cv2

    return cv2.resize(image, resolution, interpolation=cv2.INTER_AREA)


class _Decimator:
    """Keeps a frame when its timestamp [s] reaches the next tick of ``1 / fps``."""

    def __init__(self, fps: float) -> None:
        self.period_s = 1.0 / fps
        self.next_s: float | None = None

    def keep(self, t_s: float) -> bool:
        if self.next_s is None:
            self.next_s = t_s
        if t_s + 1e-9 < self.next_s:
            return False
        while self.next_s <= t_s + 1e-9:
            self.next_s += self.period_s
        return True


class _Source:
    """Iteration and context-manager support shared by the sources."""

    name = "source"
    _fps: float = DEFAULT_FPS
    _resolution: tuple[int, int] = (0, 0)

    @property
    def fps(self) -> float:
        return self._fps

    @property
    def resolution(self) -> tuple[int, int]:
        return self._resolution

    def read(self) -> Frame | None:  # pragma: no cover - every source overrides it
        raise NotImplementedError

    def close(self) -> None:
        pass

    def __iter__(self) -> Iterator[Frame]:
        while (frame := self.read()) is not None:
            yield frame

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# --------------------------------------------------------------------------- synthetic
@dataclass(frozen=True)
class TableSnapshot:
    """What a simulated table looks like now (what the synthetic camera renders).

    Attributes:
        board: the blocks; blocks in a cell are drawn there, blocks in a slot are not (the
            slots lie off the grid).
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
        self.max_frames = max_frames
        self.jitter_cells = jitter_cells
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
        from sharedtable.perception.synthetic import render_empty

        return render_empty(self.camera, self.geometry, self.rng, self.options)[0]

    def scene(self, snap: TableSnapshot):
        """The renderer's :class:`~sharedtable.perception.synthetic.Scene` of a snapshot."""
        from sharedtable.perception.synthetic import Scene, SceneBlock

        blocks = []
        cs = self.geometry.cell_size
        for b in snap.board.blocks:
            carried = snap.carried.get(b.id)
            if carried is None and not isinstance(b.location, Cell):
                continue
            key = (b.id, str(b.location) if carried is None else "carried")
            if key not in self._jitter:
                dx, dy = self.rng.uniform(-self.jitter_cells, self.jitter_cells, 2) * cs
                self._jitter[key] = (float(dx), float(dy), float(self.rng.uniform(-0.1, 0.1)))
            dx, dy, ang = self._jitter[key]
            if carried is None:
                xy = self.geometry.cell_xy(b.location) + (dx, dy)
            else:
                xy = np.asarray(carried, float)
            blocks.append(SceneBlock(b.id, b.owner, (float(xy[0]), float(xy[1])), ang, 0.75 * cs))
        return Scene(
            tuple(blocks),
            human_q=snap.human_q,
            robot_q=snap.robot_q,
            robot_capsules=snap.robot_capsules,
        )

    def read(self) -> Frame | None:
        from sharedtable.perception.synthetic import render

        if self.max_frames is not None and self._index >= self.max_frames:
            return None
        scene = self.scene(self.provider())
        image, truth = render(scene, self.camera, self.geometry, self.rng, self.options)
        frame = Frame(image, self._index, self._index / self._fps, truth)
        self._index += 1
        return frame


# --------------------------------------------------------------------------- files
class ImageFolderCamera(_Source):
    """The images of a folder (sorted by name), or a given list of image files, as a stream.

    Args:
        paths: a folder, or image files in stream order.
        fps: [1/s] frame ``i`` is stamped ``i / fps`` (default 30).
        resolution: [px] frames are resized to it (default: the first image's size; then an
            image of another size is an error).
    """

    name = "folder"

    def __init__(
        self,
        paths: str | Path | list[Path],
        *,
        fps: float | None = None,
        resolution: tuple[int, int] | None = None,
    ) -> None:
        if isinstance(paths, (str, Path)):
            folder = Path(paths)
            if not folder.is_dir():
                raise SharedTableError(f"image folder not found: {folder}")
            files = sorted(
                p for p in folder.iterdir() if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES
            )
            if not files:
                raise SharedTableError(f"no images ({', '.join(IMAGE_SUFFIXES)}) in {folder}")
        else:
            files = [Path(p) for p in paths]
        self.files = files
        self._fps = check_fps(fps) or DEFAULT_FPS
        self._fixed = check_resolution(resolution)
        self._resolution = self._fixed or (0, 0)
        self._index = 0

    @classmethod
    def from_spec(cls, target: str, **kwargs: Any) -> ImageFolderCamera:
        return cls(Path(target), fps=kwargs.get("fps"), resolution=kwargs.get("resolution"))

    def read(self) -> Frame | None:
        from sharedtable.perception.sources import read_image

        if self._index >= len(self.files):
            return None
        path = self.files[self._index]
        image = read_image(path)
        if self._fixed is None:
            size = (image.shape[1], image.shape[0])
            if self._index == 0:
                self._resolution = size
            elif size != self._resolution:
                w, h = self._resolution
                raise SharedTableError(
                    f"{path} is {size[0]}x{size[1]} px, the stream is {w}x{h} px "
                    "(give a resolution to resize)"
                )
        frame = Frame(_fit(image, self._fixed), self._index, self._index / self._fps)
        self._index += 1
        return frame


class ImageFileCamera(ImageFolderCamera):
    """One image file as a one-frame stream."""

    name = "image"

    def __init__(
        self,
        path: str | Path,
        *,
        fps: float | None = None,
        resolution: tuple[int, int] | None = None,
    ) -> None:
        super().__init__([Path(path)], fps=fps, resolution=resolution)

    @classmethod
    def from_spec(cls, target: str, **kwargs: Any) -> ImageFileCamera:
        return cls(target, fps=kwargs.get("fps"), resolution=kwargs.get("resolution"))


class _CaptureSource(_Source):
    """A stream read through an OpenCV ``VideoCapture`` (or a double with its interface)."""

    def __init__(self, cap, label: str, fps: float, resolution: tuple[int, int] | None) -> None:
        self.cap = cap
        self.label = label
        self._fps = fps
        self._fixed = resolution
        self._resolution = resolution or self._capture_size()
        self._decimator = _Decimator(fps)
        self._index = 0
        self._closed = False

    def _capture_size(self) -> tuple[int, int]:
        import cv2

        return (
            int(self.cap.get(cv2.CAP_PROP_FRAME_WIDTH)),
            int(self.cap.get(cv2.CAP_PROP_FRAME_HEIGHT)),
        )

    def _deliver(self, image: np.ndarray, t_s: float) -> Frame:
        image = _fit(image, self._fixed)
        if self._fixed is None and self._index == 0:
            self._resolution = (image.shape[1], image.shape[0])
        frame = Frame(image, self._index, t_s)
        self._index += 1
        return frame

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self.cap.release()


class VideoFileCamera(_CaptureSource):
    """A video file, frame by frame (``cv2.VideoCapture``).

    Args:
        path: the video file.
        fps: [1/s] deliver at most this rate (decimating by timestamp); default the file's own
            rate (30 when the file does not state one). A rate above the file's is refused.
        resolution: [px] resize frames to it (default: the file's size).
        capture_factory: builds the capture from the path (default ``cv2.VideoCapture``).
    """

    name = "video"

    def __init__(
        self,
        path: str | Path,
        *,
        fps: float | None = None,
        resolution: tuple[int, int] | None = None,
        capture_factory: Callable[[str], Any] | None = None,
    ) -> None:
        import cv2

        p = Path(path)
        if not p.is_file():
            raise SharedTableError(f"video not found: {p}")
        cap = _open_capture(capture_factory, str(p))
        if not cap.isOpened():
            raise SharedTableError(f"cannot open video {p} (corrupt or unsupported format)")
        native = float(cap.get(cv2.CAP_PROP_FPS) or 0.0)
        self.native_fps = native if math.isfinite(native) and native > 0 else None
        rate = check_fps(fps)
        if rate is not None and self.native_fps and rate > self.native_fps * (1 + 1e-6):
            cap.release()
            raise SharedTableError(
                f"{p} has {self.native_fps:g} fps; cannot deliver {rate:g} fps (at most its own)"
            )
        super().__init__(cap, str(p), rate or self.native_fps or DEFAULT_FPS, resolution)
        self._native_index = 0

    @classmethod
    def from_spec(cls, target: str, **kwargs: Any) -> VideoFileCamera:
        return cls(
            target,
            fps=kwargs.get("fps"),
            resolution=check_resolution(kwargs.get("resolution")),
            capture_factory=kwargs.get("capture_factory"),
        )

    def read(self) -> Frame | None:
        while True:
            ok, image = self.cap.read() if not self._closed else (False, None)
            if not ok or image is None:
                if self._index == 0 and self._native_index == 0:
                    raise SharedTableError(f"no frames could be read from {self.label}")
                return None
            t_s = self._native_index / (self.native_fps or self._fps)
            self._native_index += 1
            if self._decimator.keep(t_s):
                return self._deliver(image, t_s)


class DeviceCamera(_CaptureSource):
    """A live camera (``cv2.VideoCapture(index)``).

    The requested ``fps`` and ``resolution`` are asked of the driver; a driver that delivers
    faster is decimated by timestamp, and frames of another size are resized, so the stream
    has the requested rate (at most) and size whatever the driver does.

    Args:
        index: the device index (``0`` for the first camera).
        fps: [1/s] frame rate (default: the driver's, or 30).
        resolution: [px] frame size (default: the driver's).
        capture_factory: builds the capture from the index (default ``cv2.VideoCapture``).
        clock: monotonic time source [s] for the timestamps.
        max_failures: consecutive failed grabs before the device is declared gone.
    """

    name = "device"

    def __init__(
        self,
        index: int,
        *,
        fps: float | None = None,
        resolution: tuple[int, int] | None = None,
        capture_factory: Callable[[int], Any] | None = None,
        clock: Callable[[], float] = time.monotonic,
        max_failures: int = 30,
    ) -> None:
        import cv2

        rate = check_fps(fps)
        size = check_resolution(resolution)
        cap = _open_capture(capture_factory, int(index))
        if not cap.isOpened():
            raise SharedTableError(f"cannot open camera {index}")
        if size is not None:
            cap.set(cv2.CAP_PROP_FRAME_WIDTH, size[0])
            cap.set(cv2.CAP_PROP_FRAME_HEIGHT, size[1])
        if rate is not None:
            cap.set(cv2.CAP_PROP_FPS, rate)
        driver = float(cap.get(cv2.CAP_PROP_FPS) or 0.0)
        driver_fps = driver if math.isfinite(driver) and driver > 0 else None
        super().__init__(cap, f"camera {index}", rate or driver_fps or DEFAULT_FPS, size)
        self.native_resolution = self._capture_size()
        self.clock = clock
        self.max_failures = max_failures
        self._t0 = clock()

    @classmethod
    def from_spec(cls, target: str, **kwargs: Any) -> DeviceCamera:
        if not target.isdigit():
            raise SharedTableError(f"bad camera device {target!r}: expected an index, e.g. 0")
        opts = {k: kwargs[k] for k in ("fps", "resolution", "capture_factory") if k in kwargs}
        return cls(int(target), **opts)

    def read(self) -> Frame:
        if self._closed:
            raise SharedTableError(f"{self.label} is closed")
        failures = 0
        while True:
            ok, image = self.cap.read()
            if not ok or image is None:
                failures += 1
                if failures >= self.max_failures:
                    raise SharedTableError(
                        f"{self.label} delivered no frame in {failures} attempts (unplugged?)"
                    )
                continue
            failures = 0
            t_s = self.clock() - self._t0
            if self._decimator.keep(t_s):
                return self._deliver(image, t_s)


# --------------------------------------------------------------------------- registry
CAMERAS: Registry[type] = Registry("camera source")
CAMERAS.register("synthetic", SyntheticCamera, help="synthetic camera over a simulated table")
CAMERAS.register("video", VideoFileCamera, help="a video file")
CAMERAS.register("folder", ImageFolderCamera, help="a folder of images, sorted by name")
CAMERAS.register("image", ImageFileCamera, help="one image file")
CAMERAS.register("device", DeviceCamera, help="a live camera by index (OpenCV VideoCapture)")


def parse_camera_spec(spec: str) -> tuple[str, str]:
    """``(kind, target)`` of a spec: ``KIND:TARGET``, ``synthetic``, a device index, a
    folder, an image file or a video file."""
    text = str(spec).strip()
    kind, sep, target = text.partition(":")
    if sep and kind in CAMERAS:
        return kind, target
    if text == "synthetic":
        return "synthetic", ""
    if text.isdigit():
        return "device", text
    p = Path(text)
    if p.is_dir():
        return "folder", text
    if p.is_file():
        return ("image" if p.suffix.lower() in IMAGE_SUFFIXES else "video"), text
    raise SharedTableError(
        f"camera source not found: {text!r} (give an image or video file, a folder, a device "
        f"index, or KIND:TARGET with KIND one of {', '.join(CAMERAS.names())})"
    )


def open_camera(
    spec: str,
    *,
    fps: float | None = None,
    resolution: tuple[int, int] | None = None,
    **kwargs: Any,
) -> CameraSource:
    """Open a camera source from a spec string (see :func:`parse_camera_spec`).

    Keyword arguments are passed to the source (``provider``, ``geometry`` and ``rng`` for the
    synthetic camera; ``capture_factory`` for video files and devices).
    """
    kind, target = parse_camera_spec(spec)
    return CAMERAS.get(kind).from_spec(target, fps=fps, resolution=resolution, **kwargs)


def frames(source: CameraSource, max_frames: int | None = None) -> Iterator[Frame]:
    """Up to ``max_frames`` frames of a source (all of a finite one by default)."""
    n = 0
    while max_frames is None or n < max_frames:
        frame = source.read()
        if frame is None:
            return
        n += 1
        yield frame
