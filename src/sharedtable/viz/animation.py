"""Animations of a simulated episode from the world's step log (``World(log_steps=True)``).

A frame is a pure function of one logged step (plus the previous frame's index, for the stop
flash), drawn by :class:`sharedtable.viz.frames.FrameRenderer`: the board of the step's
``state``, held blocks at the hands, both arms, the robot's safety zone (blue, red while
``stopped``; see :mod:`sharedtable.viz.arms`) and a caption in the picture's corners: the
title and the clock [s], the cumulative safety-stop counter and the clearance [cm], each
agent's phase, and a red "STOP" (with a red frame border) for ``FLASH_S`` of simulated time
after each new stop.

Steps are subsampled: frames show the steps ``0, stride, 2 stride, ...`` and always the last
one. A frame whose step shows what the previous frame's shows (both arms where they were, the
same board, held blocks, phases, stops and alerts: :func:`still`) is not drawn: the previous
frame is shown for its time too, so a moment in which nothing moves (a dwell, a stopped robot
beside a waiting human) shows one picture, its clock at the moment's start. The file's suffix
picks the writer (:mod:`sharedtable.viz.encode`: palette GIF, MP4 or WebM).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from sharedtable.errors import SharedTableError
from sharedtable.viz.encode import SUFFIXES, check_animation_path, check_fps
from sharedtable.viz.frames import Caption

if TYPE_CHECKING:  # pragma: no cover
    from sharedtable.layout import Layout
    from sharedtable.sim.config import SimConfig
    from sharedtable.viz.frames import FrameRenderer

MAX_FRAMES = 300
DEFAULT_FPS = 15.0  # [1/s]
PLAYBACK_SPEED = 2.0  # seconds of simulated time shown per second of animation
FLASH_S = 0.5  # [s] of simulated time the "STOP" flash lasts after a stop begins
PALETTE_SAMPLES = 8  # frames rendered first to choose a GIF's palette
Progress = Callable[[int, int], None]  # (frames done, frames in all)


def auto_stride(n_steps: int, max_frames: int = MAX_FRAMES) -> int:
    """The smallest stride that shows ``n_steps`` steps in at most ``max_frames`` frames.

    The last step is always added as an extra frame, so the total is at most
    ``max_frames + 1``.
    """
    if max_frames < 1:
        raise SharedTableError(f"max_frames must be >= 1, got {max_frames}")
    return max(1, math.ceil(n_steps / max_frames))


def playback_stride(
    steps: Sequence[Mapping[str, Any]],
    fps: float = DEFAULT_FPS,
    speed: float = PLAYBACK_SPEED,
    max_frames: int = MAX_FRAMES,
) -> int:
    """The default stride: the animation plays ``speed`` x faster than simulated time at
    ``fps`` [1/s], unless that needs more than ``max_frames`` frames (then
    :func:`auto_stride`)."""
    if not (math.isfinite(speed) and speed > 0):
        raise SharedTableError(f"playback speed must be a positive number, got {speed}")
    n = len(steps)
    dt = (float(steps[-1]["t"]) - float(steps[0]["t"])) / (n - 1) if n > 1 else 0.0
    by_time = max(1, round(speed / (fps * dt))) if dt > 0 else 1
    return max(by_time, auto_stride(n, max_frames))


def frame_indices(n_steps: int, stride: int) -> list[int]:
    """Indices of the steps shown: ``0, stride, 2 stride, ...`` plus the last step."""
    if stride < 1:
        raise SharedTableError(f"stride must be >= 1, got {stride}")
    idx = list(range(0, n_steps, stride))
    if n_steps and idx[-1] != n_steps - 1:
        idx.append(n_steps - 1)
    return idx


def new_stop(steps: Sequence[Mapping[str, Any]], prev: int | None, index: int) -> bool:
    """True when a safety stop began after step ``prev`` and up to step ``index``.

    ``prev`` None means "from the start of the episode" (no stop before).
    """
    before = 0 if prev is None else int(steps[prev]["stops"])
    return int(steps[index]["stops"]) > before


def stop_flash(
    steps: Sequence[Mapping[str, Any]], prev: int | None, index: int, flash_s: float = FLASH_S
) -> bool:
    """Whether the frame of step ``index`` shows the "STOP" flash.

    It does when a stop began since the previous frame (:func:`new_stop`; so no stop is ever
    skipped by a large stride) or at most ``flash_s`` [s] of simulated time before this step
    (so the flash lasts long enough to be seen).
    """
    if new_stop(steps, prev, index):
        return True
    t = float(steps[index]["t"])
    j = index
    while j > 0 and t - float(steps[j]["t"]) <= flash_s:
        if int(steps[j]["stops"]) > int(steps[j - 1]["stops"]):
            return True
        j -= 1
    return j == 0 and int(steps[0]["stops"]) > 0 and t - float(steps[0]["t"]) <= flash_s


def step_caption(step: Mapping[str, Any], title: str = "", flash: bool = False) -> Caption:
    """The caption of a step: title and clock [s]; stops and clearance [cm]; phases; STOP."""

    def agent(name: str) -> str:
        holds = step.get(f"{name}_holds")
        return f"{name}: {step.get(f'{name}_phase', '?')}" + (f" [{holds}]" if holds else "")

    clearance_cm = 100 * float(step.get("clearance_m", float("nan")))
    alerts = (("STOP",) if flash else ()) + (("ROBOT HALTED",) if step.get("stopped") else ())
    return Caption(
        top_left=((title,) if title else ()) + (f"t = {float(step['t']):5.2f} s",),
        top_right=(
            f"safety stops: {int(step.get('stops', 0))}",
            f"clearance: {clearance_cm:.1f} cm",
        ),
        bottom_left=(agent("robot"), agent("human")),
        bottom_right=alerts,
        stop=flash,
    )


def frame_captions(
    steps: Sequence[Mapping[str, Any]], indices: Sequence[int], title: str = ""
) -> list[Caption]:
    """The caption of each frame (the stop flash depends on the previous frame shown)."""
    out, prev = [], None
    for i in indices:
        out.append(step_caption(steps[i], title, stop_flash(steps, prev, i)))
        prev = i
    return out


def _shown(step: Mapping[str, Any]) -> tuple:
    """What a frame of ``step`` shows besides the clock (the clearance follows the arms)."""
    return tuple(step.get(k) for k in STILL_KEYS)


STILL_KEYS = ("q_robot", "q_human", "state", "robot_holds", "human_holds", "robot_phase",
              "human_phase", "stopped", "stops")  # fmt: skip


def still(steps: Sequence[Mapping[str, Any]], indices: Sequence[int],
          captions: Sequence[Caption]) -> list[bool]:  # fmt: skip
    """For each frame, whether it would show what the frame before it shows, but for the
    clock (so it need not be drawn): the same :data:`STILL_KEYS` and the same alerts."""
    out = [False]
    for k in range(1, len(indices)):
        a, b = steps[indices[k - 1]], steps[indices[k]]
        same_alerts = captions[k].bottom_right == captions[k - 1].bottom_right
        out.append(same_alerts and captions[k].stop == captions[k - 1].stop
                   and _shown(a) == _shown(b))  # fmt: skip
    return out


def palette_samples(captions: Sequence[Caption], n: int = PALETTE_SAMPLES) -> list[int]:
    """Positions (into the frame list) of the frames that choose a GIF's palette: ``n``
    evenly spaced ones plus the first with a stop flash."""
    m = len(captions)
    picks = {round(k * (m - 1) / max(1, n - 1)) for k in range(min(n, m))}
    flashes = [k for k, c in enumerate(captions) if c.stop]
    return sorted(picks | set(flashes[:1]))


def render_frames(
    renderer: FrameRenderer,
    steps: Sequence[Mapping[str, Any]],
    indices: Sequence[int],
    title: str = "",
) -> list:
    """The frames (RGB ``PIL.Image``) of ``steps[indices]``; for tests and small jobs (the
    writer path of :func:`animate_episode` does not keep them all)."""
    caps = frame_captions(steps, indices, title)
    return [renderer.frame(steps[i], c) for i, c in zip(indices, caps, strict=True)]


def animate_episode(
    layout: Layout,
    steps: Sequence[Mapping[str, Any]],
    path: str | Path,
    fps: float = DEFAULT_FPS,
    stride: int | None = None,
    config: SimConfig | None = None,
    max_frames: int = MAX_FRAMES,
    speed: float = PLAYBACK_SPEED,
    width_px: int = 480,
    title: str | None = None,
    progress: Progress | None = None,
) -> Path:
    """Write an animation of an episode's step log to ``path`` (``.gif``, ``.mp4``, ``.webm``).

    Args:
        layout: the layout the episode ran on.
        steps: ``World.steps`` of an episode run with ``log_steps=True``.
        path: output file; the suffix picks the writer (:mod:`sharedtable.viz.encode`).
        fps: frames per second of the output [1/s] (see ``encode.FPS_RANGE``).
        stride: show every ``stride``-th step (plus the last); default
            :func:`playback_stride` (``speed`` x real time, at most ``max_frames`` frames).
        config: the simulator's parameters (safety thresholds [m]); defaults if None.
        max_frames: frame budget when ``stride`` is None.
        speed: playback speed when ``stride`` is None (simulated seconds per second).
        width_px: picture width [px] (a multiple of 16; the height follows the table).
        title: the caption's first line (default: the layout's name).
        progress: called as ``progress(done, total)`` after each frame.

    Returns:
        The path written.

    Raises:
        SharedTableError: empty log, bad suffix, video without imageio-ffmpeg, bad stride or fps.
    """
    from sharedtable.sim.config import SimConfig
    from sharedtable.viz.frames import cached_renderer
    from sharedtable.viz.raster import one_thread

    path = check_animation_path(path)
    fps = check_fps(fps)
    if not steps:
        raise SharedTableError("cannot animate an empty step log (run the World with log_steps)")
    cfg = config or SimConfig()
    if stride is None:
        stride = playback_stride(steps, fps, speed, max_frames)
    indices = frame_indices(len(steps), stride)
    title = f"layout {layout.name!r}" if title is None else title
    captions = frame_captions(steps, indices, title)
    renderer = cached_renderer(layout, cfg.stop_distance_m, cfg.resume_distance_m, width_px)
    with one_thread():
        return _write(renderer, steps, indices, captions, path, fps, progress)


def _write(renderer, steps, indices, captions, path, fps, progress) -> Path:
    """Draw and write the frames of ``steps[indices]`` (see :func:`animate_episode`)."""
    from sharedtable.viz.encode import open_writer

    hold = still(steps, indices, captions)
    picks = [k for k in palette_samples(captions) if not hold[k]]
    drawn = {k: renderer.frame(steps[indices[k]], captions[k]) for k in picks}
    writer = open_writer(path, fps, drawn[picks[0]].size, list(drawn.values()))
    try:
        for k, (i, cap) in enumerate(zip(indices, captions, strict=True)):
            if hold[k]:
                writer.repeat()
            else:
                writer.write(drawn.pop(k, None) or renderer.frame(steps[i], cap))
            if progress is not None:
                progress(k + 1, len(indices))
    except BaseException:
        writer.abort()
        raise
    return writer.close()


@runtime_checkable
class FilmedEngine(Protocol):
    """An engine that films its own step log (its arms are not the planar simulator's: the
    ``mujoco`` engine renders its cameras). ``view`` names its camera (None: its default)."""

    @classmethod
    def check_view(cls, view: str | None) -> None:
        """Refuse, in one error line, a view the engine does not have."""
        ...

    def animate(self, path: str | Path, *, view: str | None = None, **options: Any) -> Path:
        """Write the animation (options as for :func:`animate_episode`, but ``config``)."""
        ...


def animate_run(
    engine: Any,
    layout: Layout,
    path: str | Path,
    *,
    view: str | None = None,
    config: SimConfig | None = None,
    **options: Any,
) -> Path:
    """The animation of an engine's episode, run with ``log_steps``: filmed by the engine
    itself if it is a :class:`FilmedEngine`, else :func:`animate_episode` of its step log
    (the planar arms; ``view`` must then be None). ``options`` as for :func:`animate_episode`.
    """
    if isinstance(engine, FilmedEngine):
        return engine.animate(path, view=view, **options)
    check_view(type(engine), view)
    return animate_episode(layout, engine.steps, path, config=config, **options)


def check_view(engine_class: type, view: str | None) -> None:
    """Refuse, in one error line, a ``view`` that the engine cannot film (any view for an
    engine whose animation is the planar top view)."""
    if issubclass(engine_class, FilmedEngine):
        engine_class.check_view(view)
    elif view is not None:
        raise SharedTableError(
            f"engine {engine_class.name!r} draws its top view: --view is for an engine with "
            "cameras (mujoco)"
        )


__all__ = [
    "DEFAULT_FPS",
    "FLASH_S",
    "MAX_FRAMES",
    "PLAYBACK_SPEED",
    "SUFFIXES",
    "FilmedEngine",
    "animate_episode",
    "animate_run",
    "check_view",
    "auto_stride",
    "frame_captions",
    "frame_indices",
    "new_stop",
    "palette_samples",
    "playback_stride",
    "render_frames",
    "step_caption",
    "still",
    "stop_flash",
]
