"""Frames of an episode as RGB images: the static board drawn once, the moving parts per frame.

:class:`FrameView` frames the table and both arm bases, so the table fills the picture: the
grid spans the full width, and the caption sits in the free corners above and below the grid
(beside the arm bases). Arm parts beyond a base (an elbow swung behind it) are cut at the
picture's edge. The size is a multiple of 16 pixels (video codecs want that).

:class:`FrameRenderer` draws with matplotlib's Agg renderer, OpenCV and Pillow:

* once per renderer (:func:`cached_renderer` keeps one per layout in a process): the grid,
  slots, destinations and arm bases with matplotlib, their labels and the arms' names with
  Pillow (the *grid* layer);
* once per distinct board state: the blocks on top of it (the *board* layer), each a square
  on whole pixels (as matplotlib snaps the board picture's) and its id with Pillow;
* per frame: a copy of the board layer, the cell of a held block restored from the grid layer,
  then the moving parts composited onto it with OpenCV's anti-aliased rasteriser
  (:mod:`sharedtable.viz.raster`): the safety zone (blended on its bounding box only), the
  arms, the held blocks and the caption's boxes; the caption's text with Pillow
  (:mod:`sharedtable.viz.text`: each string rasterised once, a clock composed from cached
  glyphs). That takes less time than matplotlib's Agg renderer for the same shapes
  (the translucent zone above all; issue 28, docs/viz.md), in the same colours at the same
  pixels (a test compares the two).

So a frame is a pure function of one logged step (and the caption): two steps with the same
state, joint angles and caption give identical pixels, and pixels away from the moving parts
and the caption are the board layer's. matplotlib, Pillow and OpenCV are imported inside this
module's functions only.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np

from sharedtable.board import Block, BoardState, Owner
from sharedtable.errors import SharedTableError
from sharedtable.viz import palette
from sharedtable.viz.board import block_edge_pt
from sharedtable.viz.raster import DPI  # [px / in] of the Agg canvas (font sizes in points)
from sharedtable.viz.text import blend_text, paste_text, text_width

if TYPE_CHECKING:  # pragma: no cover
    from PIL import Image

    from sharedtable.layout import Layout

BEHIND_BASE_M = 0.03  # [m] shown beyond each arm base
SIZE_MULTIPLE = 16  # [px] width and height are multiples of this (video macro blocks)
MIN_WIDTH_PX = 320  # narrower, a block's outline would reach into the next cell
CAPTION_PAD_PX = 4
DASHES = (3.0, 2.0)  # [pt] the resume outline's dash pattern
STOP_BORDER_PX = 3
MAX_BOARD_LAYERS = 64  # board states a renderer keeps drawn (about 0.5 MB each at 400 px)


@dataclass(frozen=True)
class FrameView:
    """The part of the table frame a picture shows and its pixel size.

    Attributes:
        x0, x1, y0, y1: the extent [m] (table frame: x along the columns, y to the robot).
        width_px, height_px: the picture's size [px]; both are multiples of 16.
    """

    x0: float
    x1: float
    y0: float
    y1: float
    width_px: int
    height_px: int

    @property
    def scale(self) -> float:
        """[px / m] (the same along x and y)."""
        return self.width_px / (self.x1 - self.x0)

    def to_display(self, xy: np.ndarray) -> np.ndarray:
        """Agg display coordinates [px] (origin bottom left, y up) of points ``xy`` [m]."""
        return (np.asarray(xy, dtype=float) - (self.x0, self.y0)) * self.scale

    def to_image(self, xy: Sequence[float]) -> tuple[float, float]:
        """Image coordinates [px] (origin top left, y down) of one point ``xy`` [m]."""
        return (
            (float(xy[0]) - self.x0) * self.scale,
            (self.y1 - float(xy[1])) * self.scale,
        )


def frame_view(layout: Layout, width_px: int = 480) -> FrameView:
    """The view of ``layout``: the board (with labels and slots) and both arm bases.

    The width is ``width_px`` rounded to a multiple of 16; the height follows the extent's
    aspect ratio, rounded up to a multiple of 16 by widening the extent equally at the top and
    the bottom.
    """
    from sharedtable.viz.board import board_extent

    if not width_px >= MIN_WIDTH_PX:
        raise SharedTableError(f"a frame must be at least {MIN_WIDTH_PX} px wide, got {width_px}")
    g = layout.geometry
    x0, x1, y0, y1 = board_extent(g)
    pad = 1.3 * g.link_radius + BEHIND_BASE_M
    for o in Owner:
        by = g.arm(o).base_xy[1]
        y0, y1 = min(y0, by - pad), max(y1, by + pad)
    width = max(SIZE_MULTIPLE, int(round(width_px / SIZE_MULTIPLE)) * SIZE_MULTIPLE)
    scale = width / (x1 - x0)
    height = int(math.ceil(scale * (y1 - y0) / SIZE_MULTIPLE)) * SIZE_MULTIPLE
    extra = (height / scale - (y1 - y0)) / 2
    return FrameView(x0, x1, y0 - extra, y1 + extra, width, height)


def _snap(v: float) -> int:
    """``v`` [px] rounded half up, as matplotlib's Agg renderer snaps a vertex."""
    return math.floor(v + 0.5)


@dataclass(frozen=True)
class Caption:
    """The text of one frame, by corner; each corner is a tuple of lines. The first line of
    the top left is bold; an upper-case line (an alert) is bold red. ``stop`` draws a red
    border around the frame."""

    top_left: tuple[str, ...] = ()
    top_right: tuple[str, ...] = ()
    bottom_left: tuple[str, ...] = ()
    bottom_right: tuple[str, ...] = ()
    stop: bool = False


#: matplotlib's alignments as Pillow's anchor letters (``va="top"`` is the ascender line).
_ANCHORS = {"left": "l", "center": "m", "right": "r", "top": "a", "bottom": "d"}


@lru_cache(maxsize=4)
def _unit_circle(n: int) -> np.ndarray:
    """(n, 2): ``n`` points evenly around the unit circle."""
    t = np.linspace(0, 2 * math.pi, n, endpoint=False)
    return np.stack([np.cos(t), np.sin(t)], -1)


class FrameRenderer:
    """Renders the frames of one episode on one layout (see the module docstring).

    Args:
        layout: the layout the episode ran on.
        stop_distance_m: width of the robot's safety zone [m] (the monitor's stop distance).
        resume_distance_m: the dashed outline's distance [m], or None for no outline.
        width_px: the picture's width [px] (see :func:`frame_view`).
    """

    def __init__(
        self,
        layout: Layout,
        stop_distance_m: float,
        resume_distance_m: float | None = None,
        width_px: int = 480,
    ) -> None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from matplotlib.patches import Rectangle

        from sharedtable.viz.board import GridLabel, draw_grid, grid_labels, label_fontsize

        self.layout = layout
        self.geometry = layout.geometry
        self.view = v = frame_view(layout, width_px)
        self.stop_distance_m = stop_distance_m
        self.resume_distance_m = resume_distance_m
        g = self.geometry
        self.cell_px = g.cell_size * v.scale
        self.fontsize = label_fontsize(self.cell_px, DPI)  # [pt] block ids
        self.block_text_px = round(self.fontsize * DPI / 72)  # [px] block ids
        self.text_px = max(11, self.block_text_px)  # [px] the caption
        fig = Figure(figsize=(v.width_px / DPI, v.height_px / DPI), dpi=DPI)
        self._canvas = FigureCanvasAgg(fig)
        fig.patch.set_facecolor(palette.BACKGROUND)
        ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
        ax.set_xlim(v.x0, v.x1)
        ax.set_ylim(v.y0, v.y1)
        ax.axis("off")
        self._ax = ax
        # the shapes with matplotlib, the texts with Pillow (matplotlib's text costs about
        # 1 ms a label, half of setting up a board; the blocks' ids are Pillow's too)
        draw_grid(ax, g, layout.state, labels=False)
        labels = grid_labels(g, layout.state, self.fontsize)
        for o in Owner:  # the bases (shoulders) and the arm names beside them, under the arms
            bx, by = g.arm(o).base_xy
            r = g.link_radius
            ax.add_patch(
                Rectangle((bx - r, by - r), 2 * r, 2 * r, facecolor=palette.ARM_EDGE, lw=0)
            )
            labels.append(GridLabel((bx + 1.8 * r, by), o.value, self.fontsize, ha="left"))
        self._canvas.draw()
        self._buf = np.asarray(self._canvas.buffer_rgba())
        for lab in labels:
            anchor = _ANCHORS[lab.ha] + _ANCHORS[lab.va]
            size_px = lab.size_pt * DPI / 72
            xy = v.to_image(lab.xy)
            blend_text(self._buf, xy, lab.text, lab.color, size_px, lab.bold, anchor, lab.alpha)
        self.grid_layer = self._buf.copy()
        self._layers: dict[BoardState, np.ndarray] = {}
        self._last: tuple[BoardState, np.ndarray] | None = None

    # ---------------------------------------------------------------- layers
    def board_layer(self, state: BoardState) -> np.ndarray:
        """The RGBA raster (H, W, 4) of the grid with ``state``'s blocks (cached per state, the
        :data:`MAX_BOARD_LAYERS` newest: :func:`cached_renderer` keeps a renderer for the
        process, e.g. across an env's episodes).

        A new state is drawn from the last one: the cells of the blocks that changed are
        restored from the grid layer and those blocks drawn again. A block's pixels stay
        inside its cell, so this gives the same pixels as drawing every block afresh.
        """
        layer = self._layers.get(state)
        if layer is not None:
            return layer
        g = self.geometry
        if self._last is None:
            self._buf[...] = self.grid_layer
            old, new = [], list(state.blocks)
        else:
            last_state, last_layer = self._last
            self._buf[...] = last_layer
            before = {b.id: b for b in last_state.blocks}
            now = {b.id for b in state.blocks}
            new = [b for b in state.blocks if before.get(b.id) != b]
            old = [before[b.id] for b in new if b.id in before]
            old += [b for b in last_state.blocks if b.id not in now]
        for b in old:
            rows, cols = self._cell_slice(g.location_xy(b.location))
            self._buf[rows, cols] = self.grid_layer[rows, cols]
        for b in new:
            self._draw_block(g.location_xy(b.location), b)
        if len(self._layers) >= MAX_BOARD_LAYERS:  # the oldest goes (a kept renderer's bound)
            del self._layers[next(iter(self._layers))]
        layer = self._layers[state] = self._buf.copy()
        self._last = (state, layer)
        return layer

    def _cell_slice(self, xy: Sequence[float]) -> tuple[slice, slice]:
        """Rows and columns [px] of the cell centred at ``xy`` [m]."""
        cx, cy = self.view.to_image(xy)
        h = self.cell_px / 2
        r0, r1 = max(0, math.floor(cy - h)), math.ceil(cy + h)
        c0, c1 = max(0, math.floor(cx - h)), math.ceil(cx + h)
        return slice(r0, r1), slice(c0, c1)

    # --------------------------------------------------------------- drawing
    def _draw(
        self,
        polygons: Sequence[np.ndarray],
        face: str | None,
        alpha: float = 1.0,
        edge: str | None = None,
        linewidth_pt: float = 0.0,
        dashes: tuple[float, ...] | None = None,
    ) -> None:
        """Fill (and/or outline, ``linewidth_pt`` wide, dashed by ``dashes`` [pt]) the union
        of closed ``polygons`` [m], each of the same number of vertices, anti-aliased
        (:func:`sharedtable.viz.raster.draw_polygons`)."""
        from sharedtable.viz.raster import PX_PER_PT, draw_polygons, fixed_point

        v = self.view
        origin, flip = (v.x0, v.y1), (v.scale, -v.scale)  # table [m] to image [px]
        image = (np.asarray(polygons) - origin) * flip  # all at once: they have one shape
        draw_polygons(
            self._buf,
            list(fixed_point(image)),
            face,
            alpha,
            edge,
            linewidth_pt * PX_PER_PT,
            tuple(d * PX_PER_PT for d in dashes) if dashes else None,
        )

    def _points(self, owner: Owner, q: Sequence[float]) -> tuple:
        """The arm's base, elbow and hand [m] at ``q`` (the scalar FK, once per frame)."""
        return self.geometry.arm(owner).points(float(q[0]), float(q[1]))

    def _capsules(self, owner: Owner, pts: Sequence, grow_m: float = 0.0) -> list[np.ndarray]:
        from sharedtable.viz.arms import capsule_polygons

        return capsule_polygons(pts, self.geometry.arm(owner).radius + grow_m)

    def _circle(self, xy: Sequence[float], r_m: float, n: int = 12) -> np.ndarray:
        return np.asarray(xy) + r_m * _unit_circle(n)

    def _draw_block(self, xy: Sequence[float], block: Block) -> None:
        """A block centred at ``xy`` [m] (in its cell or at a hand) and its id: the square of
        :func:`sharedtable.viz.board.block_patch` with its outline (thicker when the block is
        placed) on whole pixels, as matplotlib snaps it."""
        from sharedtable.viz.board import BLOCK_FRACTION, block_color, block_text_color

        cx, cy = self.view.to_image(xy)
        half = BLOCK_FRACTION * self.cell_px / 2
        line = max(1, round(block_edge_pt(block) * DPI / 72))
        # matplotlib's snapping: corners to the nearest pixel centre (odd widths) or corner
        x0, x1 = _snap(cx - half) - line // 2, _snap(cx + half) + (line + 1) // 2
        y0, y1 = _snap(cy - half) - line // 2, _snap(cy + half) + (line + 1) // 2
        x0, y0 = max(0, x0), max(0, y0)
        outer = np.s_[y0 : max(y0, y1), x0 : max(x0, x1), :3]
        inner = np.s_[y0 + line : max(y0, y1 - line), x0 + line : max(x0, x1 - line), :3]
        self._buf[outer] = palette.rgb(palette.BLOCK_EDGE)
        self._buf[inner] = palette.rgb(block_color(block.owner))
        ink = block_text_color(block.owner)
        blend_text(self._buf, (cx, cy), block.id, ink, self.block_text_px, True, "mm")

    def _draw_arm(self, owner: Owner, q: Sequence[float]) -> None:
        from sharedtable.viz.arms import arm_color

        r = self.geometry.arm(owner).radius
        pts = self._points(owner, q)
        self._draw(
            self._capsules(owner, pts), arm_color(owner), edge=palette.ARM_EDGE, linewidth_pt=0.8
        )
        self._draw(
            [self._circle(pts[1], 0.45 * r), self._circle(pts[2], 0.35 * r)],
            palette.JOINT,
            edge=palette.ARM_EDGE,
            linewidth_pt=0.6,
        )

    def frame(self, step: Mapping[str, Any], caption: Caption | None = None) -> Image.Image:
        """The RGB picture of one logged step (see :mod:`sharedtable.viz.animation`)."""
        from PIL import Image

        from sharedtable.viz.arms import zone_alpha, zone_color

        g = self.geometry
        state: BoardState = step["state"]
        held = {Owner.ROBOT: step.get("robot_holds"), Owner.HUMAN: step.get("human_holds")}
        q = {Owner.ROBOT: step["q_robot"], Owner.HUMAN: step["q_human"]}
        self._buf[...] = self.board_layer(state)
        for bid in held.values():
            if bid is not None:  # the held block is drawn at the hand, not in its cell
                rows, cols = self._cell_slice(g.location_xy(state.block(bid).location))
                self._buf[rows, cols] = self.grid_layer[rows, cols]
        robot = self._points(Owner.ROBOT, q[Owner.ROBOT])
        self._draw(
            self._capsules(Owner.ROBOT, robot, self.stop_distance_m),
            zone_color(step),
            alpha=zone_alpha(step),
        )
        if self.resume_distance_m is not None and step.get("stopped"):
            self._draw(
                self._capsules(Owner.ROBOT, robot, self.resume_distance_m),
                None,
                alpha=0.8,
                edge=zone_color(step),
                linewidth_pt=0.7,
                dashes=DASHES,
            )
        for owner in (Owner.HUMAN, Owner.ROBOT):
            self._draw_arm(owner, q[owner])
            if held[owner] is not None:
                self._draw_block(self._points(owner, q[owner])[2], state.block(held[owner]))
        caption = caption or Caption()
        size = (self.view.width_px, self.view.height_px)
        boxes = caption_boxes(caption, size, self.text_px)
        shade_caption(self._buf, boxes, caption.stop)
        im = Image.frombytes("RGB", size, self._buf, "raw", "RGBX")  # drops alpha, copies
        write_caption(im, boxes, self.text_px)
        return im


@lru_cache(maxsize=4)
def cached_renderer(
    layout: Layout,
    stop_distance_m: float,
    resume_distance_m: float | None = None,
    width_px: int = 480,
) -> FrameRenderer:
    """A :class:`FrameRenderer` kept for the process, per layout, safety distances [m] and
    width [px]: the animations of two conditions on one layout draw its board once (a frame
    does not depend on the frames drawn before it)."""
    return FrameRenderer(layout, stop_distance_m, resume_distance_m, width_px)


CaptionBox = tuple[tuple[int, int, int, int], tuple[int, int], list]


def line_height_px(text_px: int) -> int:
    """[px] the caption's line spacing for text of ``text_px`` pixels."""
    return text_px + 3


def caption_boxes(caption: Caption, size: tuple[int, int], text_px: int) -> list[CaptionBox]:
    """The caption's boxes ``(x0, y0, x1, y1)`` [image px] in a picture of ``size`` (width,
    height) [px], with their text origin and styled lines."""
    w, h = size
    lh, pad = line_height_px(text_px), CAPTION_PAD_PX
    out = []
    corners = (
        (caption.top_left, False, False),
        (caption.top_right, True, False),
        (caption.bottom_left, False, True),
        (caption.bottom_right, True, True),
    )
    for k, (lines, right, bottom) in enumerate(corners):
        if not lines:
            continue
        styled = []
        for i, text in enumerate(lines):
            strong = (k == 0 and i == 0) or text.isupper()
            color = palette.ZONE_STOPPED if text.isupper() else palette.TEXT
            styled.append((text, strong, color))
        tw = max(text_width(t, b, text_px) for t, b, _ in styled)
        bw, bh = tw + 2 * pad, lh * len(lines) + 2 * pad - 3
        x0 = w - bw - pad if right else pad
        y0 = h - bh - pad if bottom else pad
        out.append(((x0, y0, x0 + bw, y0 + bh), (x0 + pad, y0 + pad), styled))
    return out


@lru_cache(maxsize=4)
def _filled(shape: tuple[int, ...], color: str) -> np.ndarray:
    """A uint8 raster of ``shape`` (H, W, 3 or 4) all ``color`` (opaque)."""
    return np.full(shape, (*palette.rgb(color), 255)[: shape[2]], dtype=np.uint8)


def shade_caption(buf: np.ndarray, boxes: list[CaptionBox], stop: bool) -> None:
    """Shade the caption's boxes into ``buf`` (height, width, 3 or 4) uint8, in place, and a
    red border around it for a ``stop``."""
    import cv2

    a = palette.CAPTION_BOX_ALPHA
    box = _filled(buf.shape, palette.CAPTION_BOX)
    for (x0, y0, x1, y1), _, _ in boxes:
        region = buf[y0:y1, x0:x1]
        region[...] = cv2.addWeighted(region, 1.0 - a, box[y0:y1, x0:x1], a, 0.0)
    if stop:
        red, b = palette.rgb(palette.ZONE_STOPPED), STOP_BORDER_PX
        for edge in (np.s_[:b], np.s_[-b:]):
            buf[edge, :, :3] = red
            buf[:, edge, :3] = red


def write_caption(im: Image.Image, boxes: list[CaptionBox], text_px: int) -> None:
    """Write the caption's lines into their (shaded) boxes."""
    for _, (x, y), lines in boxes:
        for text, bold, color in lines:
            paste_text(im, (x, y), text, color, text_px, bold)
            y += line_height_px(text_px)


__all__ = [
    "Caption",
    "FrameRenderer",
    "FrameView",
    "cached_renderer",
    "caption_boxes",
    "frame_view",
    "paste_text",
    "shade_caption",
    "write_caption",
]
