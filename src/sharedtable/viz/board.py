"""Top view of the grid and the blocks, drawn in the table frame (metres), human at the bottom.

The picture reads like the paper's Fig. 4: row ``A`` (nearest the human) at the bottom, the
robot's destination row (the last row) at the top, tinted red; column numbers above the grid,
row letters at its left; the human's destination slots ``S1..`` one cell below row ``A``.
Robot blocks are red squares, human blocks yellow squares, each labelled with its id; a block
standing on its destination gets a thick outline. Label sizes follow the cell size on screen
(:func:`label_fontsize`), so they stay legible at any resolution. Every function here is a
pure function of its arguments (matplotlib is imported inside the functions only).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sharedtable.board import ROW_LETTERS, Block, BoardState, Cell, Owner, Slot
from sharedtable.geometry import TableGeometry
from sharedtable.viz import palette

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from sharedtable.layout import Layout

BLOCK_FRACTION = 0.78  # block side as a fraction of the cell side
#: Block-id text height as a fraction of the cell side on screen (row letters are 10% larger).
LABEL_FRACTION = 0.36
MIN_LABEL_PX = 9.0  # [px] no label is drawn smaller than this
DEFAULT_FONTSIZE = 7.0  # [pt] block ids when the caller does not size the labels


def label_fontsize(cell_px: float, dpi: float) -> float:
    """Font size [pt] of block ids for a cell ``cell_px`` pixels wide at ``dpi``.

    The text is ``LABEL_FRACTION`` of the cell (at least ``MIN_LABEL_PX`` pixels) high.
    """
    return max(MIN_LABEL_PX, LABEL_FRACTION * cell_px) * 72.0 / dpi


def block_color(owner: Owner) -> str:
    """The fill colour of a block of ``owner`` (red robot, yellow human)."""
    return palette.ROBOT_BLOCK if owner is Owner.ROBOT else palette.HUMAN_BLOCK


def block_text_color(owner: Owner) -> str:
    """The colour of a block's id (white on red, black on yellow)."""
    return palette.ROBOT_BLOCK_TEXT if owner is Owner.ROBOT else palette.HUMAN_BLOCK_TEXT


def board_extent(geometry: TableGeometry) -> tuple[float, float, float, float]:
    """``(x0, x1, y0, y1)`` [m] that frame the grid, its labels and the slots."""
    c = geometry.cell_size
    return (
        -geometry.half_width - 0.9 * c,
        geometry.half_width + 0.15 * c,
        -geometry.half_depth - 1.75 * c,
        geometry.half_depth + 0.75 * c,
    )


def _dashed_square(xy: tuple[float, float], side: float, color: str, **kw: Any) -> Any:
    from matplotlib.patches import Rectangle

    return Rectangle(
        (xy[0] - side / 2, xy[1] - side / 2),
        side,
        side,
        edgecolor=color,
        linewidth=0.9,
        linestyle=(0, (2, 1.5)),
        zorder=2,
        **kw,
    )


@dataclass(frozen=True)
class GridLabel:
    """A text of the board picture: ``text`` at ``xy`` [m], aligned there as matplotlib's
    ``ha`` and ``va``, ``size_pt`` [pt] high."""

    xy: tuple[float, float]
    text: str
    size_pt: float
    color: str = palette.LABEL
    bold: bool = False
    ha: str = "center"
    va: str = "center"
    alpha: float = 1.0


def grid_labels(
    geometry: TableGeometry, state: BoardState, fontsize: float = DEFAULT_FONTSIZE
) -> list[GridLabel]:
    """The labels :func:`draw_grid` writes: slot names, the robot destinations' block ids,
    row letters (10 % larger than ``fontsize`` [pt], bold) and column numbers (10 % smaller,
    as the rest)."""
    c = geometry.cell_size
    small = 0.9 * fontsize
    out = []
    for n in range(1, len(geometry.slot_columns) + 1):
        x, y = geometry.slot_xy(Slot(n))
        out.append(GridLabel((x, y - 0.55 * c), f"S{n}", small, va="top"))
    for b in state.blocks:
        if b.owner is Owner.ROBOT and isinstance(b.destination, Cell):
            x, y = geometry.cell_xy(b.destination)
            out.append(GridLabel((x, y), b.id, small, palette.ROBOT_BLOCK, alpha=0.8))
    for r in range(state.rows):
        x, y = geometry.cell_xy(Cell(r, 0))
        out.append(GridLabel((x - 0.55 * c, y), ROW_LETTERS[r], 1.1 * fontsize, bold=True,
                             ha="right"))  # fmt: skip
    for k in range(state.cols):
        x, y = geometry.cell_xy(Cell(state.rows - 1, k))
        out.append(GridLabel((x, y + 0.55 * c), str(k + 1), small, va="bottom"))
    return out


def draw_grid(
    ax: Axes,
    geometry: TableGeometry,
    state: BoardState,
    labels: bool = True,
    fontsize: float = DEFAULT_FONTSIZE,
) -> list:
    """Draw the static part of the board: cells, robot row, slots, destinations and labels.

    Args:
        ax: the axes (table frame, metres; equal aspect is set by the caller).
        geometry: the table geometry (cell size [m], slot columns).
        state: a board state (only its size and the blocks' destinations are used).
        labels: draw row letters, column numbers and slot names.
        fontsize: block-id size [pt]; row letters are 10% larger, the rest 10% smaller.

    Returns:
        The artists added.
    """
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Rectangle

    c = geometry.cell_size
    rows, cols = state.rows, state.cols
    cells, fills = [], []
    for r in range(rows):
        for k in range(cols):
            x, y = geometry.cell_xy(Cell(r, k))
            cells.append(Rectangle((x - c / 2, y - c / 2), c, c))
            fills.append(palette.ROBOT_ROW if r == state.robot_row else palette.TABLE)
    # One collection: as fast to add as one patch (a patch each costs ~0.7 ms in add_patch).
    grid = PatchCollection(
        cells, facecolors=fills, edgecolors=palette.GRID_LINE, linewidths=0.6, zorder=1
    )
    out: list = [ax.add_collection(grid)]
    for n in range(1, len(geometry.slot_columns) + 1):
        x, y = geometry.slot_xy(Slot(n))
        out.append(
            ax.add_patch(_dashed_square((x, y), c, palette.LABEL, facecolor=palette.SLOT_FILL))
        )
    # Robot destinations: dashed red outline with the id of the block that goes there.
    for b in state.blocks:
        if b.owner is Owner.ROBOT and isinstance(b.destination, Cell):
            x, y = geometry.cell_xy(b.destination)
            out.append(
                ax.add_patch(
                    _dashed_square((x, y), BLOCK_FRACTION * c, palette.ROBOT_BLOCK, fill=False)
                )
            )
    for lab in grid_labels(geometry, state, fontsize) if labels else []:
        out.append(
            ax.text(
                *lab.xy,
                lab.text,
                ha=lab.ha,
                va=lab.va,
                fontsize=lab.size_pt,
                fontweight="bold" if lab.bold else "normal",
                color=lab.color,
                alpha=lab.alpha if lab.alpha < 1.0 else None,
                zorder=2,
            )
        )
    return out


def block_edge_pt(block: Block) -> float:
    """[pt] the outline of ``block``'s square: thicker once it is placed."""
    return 1.6 if block.placed else 0.7


def block_patch(xy: np.ndarray | tuple[float, float], block: Block, cell_size: float) -> Any:
    """A square patch for ``block`` centred at ``xy`` [m], with gid ``block-<id>``."""
    from matplotlib.patches import Rectangle

    s = BLOCK_FRACTION * cell_size
    patch = Rectangle(
        (float(xy[0]) - s / 2, float(xy[1]) - s / 2),
        s,
        s,
        facecolor=block_color(block.owner),
        edgecolor=palette.BLOCK_EDGE,
        linewidth=block_edge_pt(block),
        zorder=3,
    )
    patch.set_gid(f"block-{block.id}")
    return patch


def draw_block(
    ax: Axes,
    xy: np.ndarray | tuple[float, float],
    block: Block,
    cell_size: float,
    zorder: float = 3,
    fontsize: float = DEFAULT_FONTSIZE,
) -> list:
    """Draw one block (square and id label of ``fontsize`` [pt]) centred at ``xy`` [m]."""
    patch = block_patch(xy, block, cell_size)
    patch.set_zorder(zorder)
    ax.add_patch(patch)
    text = ax.text(
        float(xy[0]),
        float(xy[1]),
        block.id,
        ha="center",
        va="center_baseline",
        fontsize=fontsize,
        color=block_text_color(block.owner),
        fontweight="bold",
        zorder=zorder + 0.1,
    )
    return [patch, text]


def draw_blocks(
    ax: Axes,
    geometry: TableGeometry,
    state: BoardState,
    skip: Iterable[str] = (),
    fontsize: float = DEFAULT_FONTSIZE,
) -> list:
    """Draw every block of ``state`` at its cell or slot, except the ids in ``skip``.

    Args:
        ax: the axes (table frame, metres).
        geometry: the table geometry.
        state: the board state to show.
        skip: ids of blocks not to draw here (e.g. held blocks, drawn at the hand instead).
        fontsize: block-id size [pt].

    Returns:
        The artists added (a patch and a text per block).
    """
    skip = set(skip)
    out: list = []
    for b in state.blocks:
        if b.id in skip:
            continue
        xy = geometry.location_xy(b.location)
        out += draw_block(ax, xy, b, geometry.cell_size, fontsize=fontsize)
    return out


def draw_board(
    ax: Axes,
    geometry: TableGeometry,
    state: BoardState,
    labels: bool = True,
    skip: Iterable[str] = (),
    frame: bool = True,
    fontsize: float | None = None,
) -> list:
    """Draw the whole board (grid, slots, destinations, labels and blocks) on ``ax``.

    Args:
        ax: the axes; drawn in the table frame [m], human (row A) at the bottom.
        geometry: the table geometry.
        state: the board state.
        labels: draw row letters, column numbers and slot names.
        skip: block ids not to draw (see :func:`draw_blocks`).
        frame: set equal aspect, hide the axis and frame the board (:func:`board_extent`).
        fontsize: block-id size [pt]; None sizes the labels to the cells as the axes show
            them (:func:`label_fontsize`; with ``frame``), else ``DEFAULT_FONTSIZE``.

    Returns:
        The artists added. Block patches carry the gid ``block-<id>``.
    """
    if frame:
        x0, x1, y0, y1 = board_extent(geometry)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal")
        ax.axis("off")
    if fontsize is None:
        fontsize = _fit_fontsize(ax, geometry) if frame else DEFAULT_FONTSIZE
    out = draw_grid(ax, geometry, state, labels=labels, fontsize=fontsize)
    out += draw_blocks(ax, geometry, state, skip=skip, fontsize=fontsize)
    return out


def _fit_fontsize(ax: Axes, geometry: TableGeometry) -> float:
    """:func:`label_fontsize` for the cell size [px] at which ``ax`` (equal aspect) shows
    the board's extent."""
    x0, x1, y0, y1 = board_extent(geometry)
    fig = ax.figure
    pos = ax.get_position()
    w_px, h_px = pos.width * fig.bbox.width, pos.height * fig.bbox.height
    scale = min(w_px / (x1 - x0), h_px / (y1 - y0))  # [px / m]
    return label_fontsize(geometry.cell_size * scale, fig.dpi)


def block_patches(ax: Axes) -> list:
    """The block patches drawn on ``ax`` (those whose gid starts with ``block-``)."""
    return [p for p in ax.patches if (p.get_gid() or "").startswith("block-")]


def board_figure(
    layout: Layout,
    state: BoardState | None = None,
    title: str | None = None,
    width_in: float = 8.0,
    dpi: float = 100,
) -> Figure:
    """A figure of the board of ``layout`` (its initial state unless ``state`` is given).

    The board spans the full width; a title line above and a legend line below take fixed
    heights, so the table fills the rest of the picture.

    Args:
        layout: the layout (geometry, initial state, name).
        state: the state to draw; default ``layout.state``.
        title: the caption; default the layout's name.
        width_in: figure width [in]; the height follows the board's aspect ratio.
        dpi: figure resolution [dots per inch].

    Returns:
        A matplotlib Figure with its own Agg canvas (no pyplot, no global state).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    state = layout.state if state is None else state
    g = layout.geometry
    x0, x1, y0, y1 = board_extent(g)
    cell_px = width_in * dpi * g.cell_size / (x1 - x0)
    fontsize = label_fontsize(cell_px, dpi)
    board_in = width_in * (y1 - y0) / (x1 - x0)
    top_in = bottom_in = 2.4 * fontsize / 72  # one line of text each, with some room
    height_in = round((board_in + top_in + bottom_in) * dpi) / dpi
    fig = Figure(figsize=(width_in, height_in), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, bottom_in / height_in, 1.0, board_in / height_in))
    draw_board(ax, g, state, fontsize=fontsize)
    fig.text(
        0.5,
        1 - 0.5 * top_in / height_in,
        title if title is not None else f"layout {layout.name!r}",
        ha="center",
        va="center",
        fontsize=1.3 * fontsize,
        color=palette.TEXT,
    )
    handles = [
        Patch(facecolor=palette.ROBOT_BLOCK, edgecolor=palette.BLOCK_EDGE, label="robot block"),
        Patch(facecolor=palette.HUMAN_BLOCK, edgecolor=palette.BLOCK_EDGE, label="human block"),
        Patch(facecolor=palette.ROBOT_ROW, edgecolor=palette.GRID_LINE, label="robot's row"),
        Patch(
            facecolor=palette.SLOT_FILL,
            edgecolor=palette.LABEL,
            linestyle="--",
            label="human slots",
        ),
    ]
    fig.legend(
        handles=handles,
        loc="center",
        bbox_to_anchor=(0.5, 0.5 * bottom_in / height_in),
        ncol=4,
        fontsize=fontsize,
        frameon=False,
        borderaxespad=0.0,
    )
    return fig


def save_board_png(
    layout: Layout,
    path: str | Path,
    state: BoardState | None = None,
    width_in: float = 8.0,
    dpi: float = 100,
) -> Path:
    """Write :func:`board_figure` to a PNG file and return its path.

    The image is ``width_in * dpi`` pixels wide (no tight cropping, so the size is
    predictable).
    """
    path = Path(path)
    fig = board_figure(layout, state=state, width_in=width_in, dpi=dpi)
    fig.savefig(path, format="png", dpi=dpi)
    return path


__all__ = [
    "block_color",
    "block_patch",
    "block_patches",
    "block_text_color",
    "board_extent",
    "board_figure",
    "draw_block",
    "draw_blocks",
    "draw_board",
    "draw_grid",
    "label_fontsize",
    "save_board_png",
]
