"""Rendering: a top view of the table, as a pure function of the episode's state.

matplotlib is imported lazily, inside the functions. :func:`render_core` is what an env's
``render()`` shows: on the simulator engine, what ``sharedtable render`` draws (the arms as
capsules, held blocks, the robot's safety zone, the clock, stops and clearance: the frame
renderer of :mod:`sharedtable.viz.frames`); on the symbolic game, the board
(:func:`render_board`, a figure with its own Agg canvas, no pyplot, no global state).
:class:`HumanWindow` shows frames in a pyplot window where a display exists.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from sharedtable.board import BoardState
from sharedtable.errors import SharedTableError
from sharedtable.geometry import TableGeometry

RENDER_FPS = 4


def render_board(
    state: BoardState,
    geometry: TableGeometry,
    title: str | None = None,
    width_in: float = 6.0,
    dpi: float = 80,
) -> np.ndarray:
    """An ``(H, W, 3)`` uint8 top view of ``state`` drawn by the project's board renderer
    (:func:`sharedtable.viz.board.draw_board`): row A (human side) at the bottom.

    Args:
        state: the board.
        geometry: the table geometry.
        title: a caption.
        width_in: figure width [in].
        dpi: resolution [dots per inch].
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from sharedtable.viz.board import board_extent, draw_board

    x0, x1, y0, y1 = board_extent(geometry)
    top = 0.08 if title else 0.0
    fig = Figure(figsize=(width_in, width_in * (y1 - y0) / (x1 - x0) / (1 - top)), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0 - top))
    draw_board(ax, geometry, state)
    if title:
        fig.suptitle(title, fontsize=8, y=0.99)
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


def render_core(core) -> np.ndarray:
    """The ``(H, W, 3)`` uint8 frame of an env core (:class:`~sharedtable.env.core.EnvCore`)
    now: with arms on the simulator engine, else the board (see the module docstring)."""
    from sharedtable.sim.world import World

    title = f"{core.layout.name}  turn {core.turns}/{core.max_turns}"
    if isinstance(core.engine, World):
        return render_world(core.engine, title)
    return render_board(core.state, core.layout.geometry, title=title)


def render_world(world, title: str = "") -> np.ndarray:
    """The frame of a simulator world now, as ``sharedtable render`` draws its steps: the
    world's state recorded as one step-log entry (:class:`~sharedtable.sim.steplog.StepLog`)
    and drawn by the frame renderer with the step's caption."""
    from sharedtable.board import Owner
    from sharedtable.geometry import arm_clearance
    from sharedtable.sim.steplog import StepLog
    from sharedtable.viz.animation import step_caption
    from sharedtable.viz.frames import cached_renderer

    rob, hum = world.agents[Owner.ROBOT], world.agents[Owner.HUMAN]
    log = StepLog()
    clearance_m = arm_clearance(rob.arm, rob.q, hum.arm, hum.q)
    log.record(world.turns, world.time_s, rob, hum, clearance_m, world.monitor, world.state)
    step = log.entries[0]
    c = world.config
    renderer = cached_renderer(world.layout, c.stop_distance_m, c.resume_distance_m)
    return np.asarray(renderer.frame(step, step_caption(step, title)))


def has_display() -> bool:
    """True where a GUI window can be opened (a display, or a non-Linux desktop)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) or (
        os.name == "nt" or os.uname().sysname == "Darwin"
    )


class HumanWindow:
    """A pyplot window showing frames (``render_mode="human"``); a no-op without a display."""

    def __init__(self) -> None:
        self._plt: Any = None
        self._image: Any = None
        if has_display():
            import matplotlib.pyplot as plt

            plt.ion()
            self._plt = plt
            self._fig, self._ax = plt.subplots()
            self._ax.axis("off")

    def show(self, frame: np.ndarray) -> None:
        """Draw one frame and give the GUI loop a moment."""
        if self._plt is None:
            return
        if self._image is None:
            self._image = self._ax.imshow(frame)
        else:
            self._image.set_data(frame)
        self._plt.pause(1.0 / RENDER_FPS)

    def close(self) -> None:
        """Close the window."""
        if self._plt is not None:
            self._plt.close(self._fig)
            self._plt = None


RENDER_MODES = ("human", "rgb_array")


def check_render_mode(render_mode: str | None) -> None:
    """Raise a one-line error for a render mode other than None, "rgb_array" or "human"."""
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise SharedTableError(
            f"unknown render_mode {render_mode!r}; choose from {', '.join(RENDER_MODES)}"
        )


class RenderingMixin:
    """``render()`` and ``close()`` shared by the parallel and the single-agent env.

    Expects ``render_mode``, ``core`` (an :class:`~sharedtable.env.core.EnvCore`) and
    ``_window`` on the instance.
    """

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            return None
        frame = self.core.render_frame()
        if self.render_mode == "rgb_array":
            return frame
        if self._window is None:
            self._window = HumanWindow()
        self._window.show(frame)
        return None

    def close(self) -> None:
        if self._window is not None:
            self._window.close()
            self._window = None
