import subprocess
import sys

import numpy as np
from PIL import Image

from sharedtable.viz.board import block_patches, board_figure, draw_board, save_board_png


def _rgb(path):
    return np.asarray(Image.open(path).convert("RGB")).astype(int)


def test_board_png_size_and_colours(layouts, tmp_path):
    path = save_board_png(layouts["hard"], tmp_path / "hard.png", width_in=6.0, dpi=50)
    with Image.open(path) as im:
        assert im.format == "PNG"
        w, h = im.size
    fig = board_figure(layouts["hard"], width_in=6.0, dpi=50)
    assert (w, h) == tuple(round(v * 50) for v in fig.get_size_inches())
    assert w == 300
    px = _rgb(path)
    r, g, b = px[..., 0], px[..., 1], px[..., 2]
    red = (r > 180) & (g < 80) & (b < 80)
    yellow = (r > 200) & (g > 170) & (b < 90)
    assert red.sum() > 50
    assert yellow.sum() > 50


def test_one_patch_per_block(layouts):
    from matplotlib.figure import Figure

    for name in ("fig2", "easy", "hard"):
        lay = layouts[name]
        ax = Figure().add_subplot()
        draw_board(ax, lay.geometry, lay.state)
        patches = block_patches(ax)
        assert len(patches) == len(lay.state.blocks)
        assert {p.get_gid() for p in patches} == {f"block-{b.id}" for b in lay.state.blocks}


def test_skip_and_placed_blocks(layouts):
    from matplotlib.figure import Figure

    lay = layouts["fig2"]
    ax = Figure().add_subplot()
    draw_board(ax, lay.geometry, lay.state, skip=["1"])
    assert len(block_patches(ax)) == len(lay.state.blocks) - 1


def test_import_does_not_load_matplotlib():
    modules = ", ".join(
        f"sharedtable.viz.{m}"
        for m in ("animation", "plots", "frames", "encode", "cache", "progress")
    )
    heavy = ("matplotlib", "pandas", "PIL", "imageio_ffmpeg", "rich.progress")
    code = (
        f"import sys, sharedtable.viz, {modules}, sharedtable.experiments.pictures;"
        "from sharedtable.cli import run;"
        "assert run(['--help']) == 0;"
        f"loaded = [m for m in {heavy!r} if m in sys.modules];"
        "assert not loaded, loaded"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_the_grid_labels_are_the_board_pictures_texts(layouts):
    """draw_grid writes grid_labels' texts (the frames draw the same labels with Pillow)."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    from matplotlib.text import Text

    from sharedtable.viz.board import draw_grid, grid_labels

    lay = layouts["hard"]
    ax = Figure().add_subplot()
    artists = draw_grid(ax, lay.geometry, lay.state, fontsize=8.0)
    texts = [(a.get_text(), a.get_position()) for a in artists if isinstance(a, Text)]
    labels = grid_labels(lay.geometry, lay.state, 8.0)
    assert texts == [(lab.text, lab.xy) for lab in labels]
    assert {"S1", "A", "G", "15"} <= {lab.text for lab in labels}
    assert not [
        a for a in draw_grid(ax, lay.geometry, lay.state, labels=False) if isinstance(a, Text)
    ]
