"""Animation files: a streaming palette GIF writer (Pillow) and MP4 / WebM (imageio-ffmpeg).

The writer is chosen by the file's suffix (:data:`SUFFIXES`). Both take RGB ``PIL.Image``
frames of one size, one at a time, and write to a temporary file beside the output that
replaces it only when the animation is complete (an interrupted run never leaves a truncated
file under the final name).

**GIF.** One global palette of at most :data:`GIF_COLORS` colours, chosen once from sample
frames (Pillow's octree, no dithering, so a pixel that does not change keeps its index; the
octree took 3-5 ms an animation against median cut's 28-48 ms, and is closer to the
frames' colours, see ``tests/viz/test_encode.py``). Every frame after the first stores only
the bounding box of the pixels that changed, with the unchanged pixels inside it transparent
(disposal "leave in place"); a frame identical to the previous one lengthens that frame's
delay instead. Delays are whole centiseconds, rounded cumulatively so the average rate is
``fps``.

**MP4 / WebM.** H.264 (``yuv420p``, CRF 28) or VP9 through the ffmpeg binary that the
``imageio-ffmpeg`` wheel ships (``pip install 'sharedtable[experiments]'``); frame sizes
must be even (:mod:`sharedtable.viz.frames` makes them multiples of 16).
"""

from __future__ import annotations

import os
import struct
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from sharedtable.errors import SharedTableError

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np
    from PIL import Image

SUFFIXES = (".gif", ".mp4", ".webm")
GIF_COLORS = 64  # palette entries used by frames; index GIF_COLORS is the transparent one
FPS_RANGE = (1.0, 50.0)  # [1/s]: GIF delays are whole centiseconds; browsers slow < 20 ms
FFMPEG = {
    ".mp4": ("libx264", ["-crf", "28", "-preset", "veryfast", "-movflags", "+faststart"]),
    ".webm": ("libvpx-vp9", ["-crf", "36", "-b:v", "0", "-deadline", "realtime", "-cpu-used", "8"]),
}


class FrameWriter(Protocol):
    """What :func:`open_writer` returns."""

    def write(self, frame: Image.Image) -> None: ...

    def repeat(self) -> None:
        """Show the last frame written once more (for a frame that would be the same)."""

    def close(self) -> Path: ...

    def abort(self) -> None: ...


def check_fps(fps: float) -> float:
    """``fps`` [1/s] as a float, or a :class:`SharedTableError` unless finite and in range."""
    lo, hi = FPS_RANGE
    try:
        value = float(fps)
    except (TypeError, ValueError):
        raise SharedTableError(f"fps must be a number, got {fps!r}") from None
    if not lo <= value <= hi:  # also refuses nan
        raise SharedTableError(
            f"fps must be between {lo:g} and {hi:g} frames per second, got {fps}"
        )
    return value


def check_animation_path(path: str | Path) -> Path:
    """Validate an animation path's suffix (and, for video, that ffmpeg is there)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise SharedTableError(
            f"cannot write {path}: unknown animation suffix {path.suffix!r} "
            f"(use {', '.join(SUFFIXES)})"
        )
    if suffix in FFMPEG:
        ffmpeg_exe(path)
    return path


def ffmpeg_exe(path: Path | None = None) -> str:
    """The ffmpeg binary of imageio-ffmpeg, or a :class:`SharedTableError` naming the fix."""
    try:
        import imageio_ffmpeg

        return imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        target = f"cannot write {path}: " if path else ""
        raise SharedTableError(
            f"{target}video needs imageio-ffmpeg "
            "(pip install 'sharedtable[experiments]'), or use a .gif"
        ) from None


def partial_path(path: Path) -> Path:
    """The temporary file an animation is written to before it replaces ``path``."""
    return path.with_name(f".{path.stem}.partial{path.suffix}")


def gif_palette(samples: Sequence[Image.Image], colors: int = GIF_COLORS) -> Image.Image:
    """A "P" image whose palette (``colors`` entries, Pillow's octree) covers ``samples``."""
    from PIL import Image

    if not samples:
        raise SharedTableError("a GIF palette needs at least one sample frame")
    w, h = samples[0].size
    w2, h2 = (w + 1) // 2, (h + 1) // 2  # every other pixel (nearest): 4x less work
    montage = Image.new("RGB", (w2, h2 * len(samples)))
    for k, im in enumerate(samples):
        montage.paste(im.convert("RGB").resize((w2, h2), Image.Resampling.NEAREST), (0, k * h2))
    return montage.quantize(colors, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)


class GifWriter:
    """Streams frames into a palette GIF (see the module docstring).

    Args:
        path: the output file.
        fps: frames per second [1/s].
        size: ``(width, height)`` [px] of every frame.
        palette: a "P" image from :func:`gif_palette`.
    """

    def __init__(self, path: Path, fps: float, size: tuple[int, int], palette: Image.Image) -> None:
        self.path, self.fps, self.size = Path(path), float(fps), tuple(size)
        self._palette = palette
        pal = list(palette.getpalette() or [])
        if len(pal) > 3 * GIF_COLORS:  # an index of GIF_COLORS or above would be transparent
            raise SharedTableError(f"a GIF palette has at most {GIF_COLORS} colours")
        pal += [0] * (768 - len(pal))
        self._tmp = partial_path(self.path)
        self._fp = self._tmp.open("wb")
        w, h = self.size
        self._fp.write(b"GIF89a" + struct.pack("<HHBBB", w, h, 0xF7, 0, 0) + bytes(pal))
        self._fp.write(b"!\xff\x0bNETSCAPE2.0\x03\x01" + struct.pack("<H", 0) + b"\x00")
        self._prev: np.ndarray | None = None
        self._pending: tuple[Any, tuple[int, int]] | None = None
        self._pending_cs = 0
        self._count = 0
        self.frames_written = 0  # frames stored in the file (identical ones are merged)

    def _delay_cs(self) -> int:
        k = self._count
        return round(100.0 * (k + 1) / self.fps) - round(100.0 * k / self.fps)

    def write(self, frame: Image.Image) -> None:
        """Add one RGB frame."""
        import numpy as np
        from PIL import Image

        if frame.size != self.size:
            raise SharedTableError(f"frame size {frame.size} differs from {self.size}")
        idx = np.asarray(frame.quantize(palette=self._palette, dither=Image.Dither.NONE))
        delay = self._delay_cs()
        self._count += 1
        if self._prev is None:
            self._flush_then(idx, (0, 0), delay)
        else:
            changed = idx != self._prev
            rows = np.flatnonzero(changed.any(1))
            if not len(rows):  # identical frame: show the previous one longer
                self._pending_cs += delay
                return
            r0, r1 = rows[0], rows[-1] + 1
            cols = np.flatnonzero(changed[r0:r1].any(0))
            c0, c1 = cols[0], cols[-1] + 1
            kept = ~changed[r0:r1, c0:c1]
            # the kept pixels transparent (index GIF_COLORS, above every colour's): ten times
            # faster than a masked assignment or np.where
            crop = np.maximum(idx[r0:r1, c0:c1], kept.view(np.uint8) * np.uint8(GIF_COLORS))
            self._flush_then(crop, (int(c0), int(r0)), delay)
        self._prev = idx

    def repeat(self) -> None:
        """Show the last frame one frame longer (its delay grows; nothing is stored)."""
        if self._count == 0:
            raise SharedTableError(f"cannot repeat a frame of {self.path}: none written yet")
        self._pending_cs += self._delay_cs()
        self._count += 1

    def _flush_then(self, data: np.ndarray, offset: tuple[int, int], delay: int) -> None:
        self._flush()
        self._pending, self._pending_cs = (data, offset), delay

    def _flush(self) -> None:
        from PIL import GifImagePlugin, Image

        if self._pending is None:
            return
        data, offset = self._pending
        h, w = data.shape
        im = Image.frombytes("P", (w, h), data.tobytes())
        params = {"duration": 10 * self._pending_cs, "disposal": 1, "transparency": GIF_COLORS}
        for chunk in GifImagePlugin.getdata(im, offset, **params):
            self._fp.write(chunk)
        self.frames_written += 1
        self._pending = None

    def close(self) -> Path:
        """Finish the file and move it into place; returns the path."""
        if self._count == 0:
            self.abort()
            raise SharedTableError(f"cannot write {self.path}: no frames")
        self._flush()
        self._fp.write(b";")
        self._fp.close()
        os.replace(self._tmp, self.path)
        return self.path

    def abort(self) -> None:
        """Drop the partial file."""
        self._fp.close()
        self._tmp.unlink(missing_ok=True)


class FfmpegWriter:
    """Pipes RGB frames into ffmpeg (H.264 MP4 or VP9 WebM, by the suffix)."""

    def __init__(self, path: Path, fps: float, size: tuple[int, int]) -> None:
        import imageio_ffmpeg

        self.path, self.size = Path(path), tuple(size)
        if self.size[0] % 2 or self.size[1] % 2:
            raise SharedTableError(f"video frames need even sizes, got {self.size}")
        ffmpeg_exe(self.path)
        codec, params = FFMPEG[self.path.suffix.lower()]
        self._tmp = partial_path(self.path)
        self._gen = imageio_ffmpeg.write_frames(
            str(self._tmp),
            self.size,
            fps=fps,
            codec=codec,
            pix_fmt_in="rgb24",
            pix_fmt_out="yuv420p",
            quality=None,
            macro_block_size=2,
            ffmpeg_log_level="error",
            output_params=params,
        )
        self._gen.send(None)
        self._count = 0
        self._last: bytes | None = None  # the last frame sent

    def write(self, frame: Image.Image) -> None:
        """Add one RGB frame."""
        if frame.size != self.size:
            raise SharedTableError(f"frame size {frame.size} differs from {self.size}")
        self._send(frame.convert("RGB").tobytes())

    def repeat(self) -> None:
        """Send the last frame once more."""
        if self._last is None:
            raise SharedTableError(f"cannot repeat a frame of {self.path}: none written yet")
        self._send(self._last)

    def _send(self, data: bytes) -> None:
        try:
            self._gen.send(data)
        except (OSError, RuntimeError) as exc:
            self.abort()
            raise SharedTableError(f"ffmpeg failed writing {self.path}: {exc}") from None
        self._last = data
        self._count += 1

    def close(self) -> Path:
        """Finish the video and move it into place; returns the path."""
        try:
            self._gen.close()
        except (OSError, RuntimeError) as exc:
            self.abort()
            raise SharedTableError(f"ffmpeg failed writing {self.path}: {exc}") from None
        if self._count == 0:
            self.abort()
            raise SharedTableError(f"cannot write {self.path}: no frames")
        os.replace(self._tmp, self.path)
        return self.path

    def abort(self) -> None:
        """Stop ffmpeg and drop the partial file."""
        try:
            self._gen.close()
        except (OSError, RuntimeError):
            pass
        self._tmp.unlink(missing_ok=True)


def open_writer(
    path: str | Path, fps: float, size: tuple[int, int], samples: Sequence[Image.Image]
) -> FrameWriter:
    """The writer for ``path``'s suffix; ``samples`` (a few frames) choose a GIF's palette."""
    path = check_animation_path(path)
    fps = check_fps(fps)
    if path.suffix.lower() == ".gif":
        return GifWriter(path, fps, size, gif_palette(samples))
    return FfmpegWriter(path, fps, size)


__all__ = [
    "FFMPEG",
    "FPS_RANGE",
    "GIF_COLORS",
    "SUFFIXES",
    "FfmpegWriter",
    "FrameWriter",
    "GifWriter",
    "check_animation_path",
    "check_fps",
    "ffmpeg_exe",
    "gif_palette",
    "open_writer",
    "partial_path",
]
