import numpy as np
import pytest
from viz_helpers import near, rgb

from sharedtable.board import Owner
from sharedtable.geometry import segment_distance
from sharedtable.viz import palette
from sharedtable.viz.board import MIN_LABEL_PX, board_extent
from sharedtable.viz.frames import Caption, FrameRenderer, frame_view


def pixel_xy(view):
    """Table-frame coordinates [m] of every pixel centre, (H, W, 2)."""
    cols = view.x0 + (np.arange(view.width_px) + 0.5) / view.scale
    rows = view.y1 - (np.arange(view.height_px) + 0.5) / view.scale
    return np.stack(np.meshgrid(cols, rows), -1)


def near_arm(view, arm, q, dist_m):
    """Mask of the pixels within ``dist_m`` of the arm's link axes at ``q``."""
    p = pixel_xy(view)
    pts = arm.fk(np.asarray(q, dtype=float))
    d = np.minimum(segment_distance(p, p, pts[0], pts[1]), segment_distance(p, p, pts[1], pts[2]))
    return d <= dist_m


def moving_step(world):
    """A step where the robot moves and is not stopped, and no block is held."""
    for s in world.steps[10:]:
        if s["robot_phase"] == "reach" and not s["stopped"] and not s["robot_holds"]:
            if not s["human_holds"]:
                return s
    raise AssertionError("no such step")


@pytest.mark.parametrize("name", ["fig2", "easy", "hard"])
def test_the_table_fills_the_frame(layouts, name):
    lay = layouts[name]
    v = frame_view(lay, 480)
    assert v.width_px == 480 and v.height_px % 16 == 0
    x0, x1, _, _ = board_extent(lay.geometry)
    assert (v.x0, v.x1) == (x0, x1)  # the grid and its labels span the whole width
    g = lay.geometry
    grid_w = 2 * g.half_width * v.scale
    assert grid_w >= 0.9 * v.width_px
    for o in Owner:  # both bases (shoulders) are in the picture
        bx, by = g.arm(o).base_xy
        assert v.y0 < by - g.link_radius and by + g.link_radius < v.y1
    # the grid covers at least a third of the picture (it was a corner before)
    grid_area = grid_w * 2 * g.half_depth * v.scale
    assert grid_area >= 0.35 * v.width_px * v.height_px


def test_labels_are_legible(fig2_renderer):
    r = fig2_renderer
    assert r.text_px >= 11
    assert r.fontsize * 100 / 72 >= MIN_LABEL_PX
    # row letters are drawn left of the grid: dark text pixels in that margin
    g, v = r.geometry, r.view
    margin_cols = int((-g.half_width - v.x0) * v.scale)
    px = r.grid_layer[..., :3].astype(int)
    dark = np.all(px < 120, axis=-1)
    assert dark[:, :margin_cols].sum() > 7 * 10  # seven letters A..G


def test_same_step_gives_identical_frames(fig2_episode, fig2_renderer):
    _, world = fig2_episode
    s = moving_step(world)
    cap = Caption(top_left=("fig2", "t = 1.00 s"))
    first = rgb(fig2_renderer.frame(s, cap))
    for other in world.steps[::40]:  # draw other frames (other board layers) in between
        fig2_renderer.frame(other, cap)
    assert np.array_equal(first, rgb(fig2_renderer.frame(s, cap)))


def test_a_new_clock_changes_only_its_caption(fig2_episode, fig2_renderer):
    _, world = fig2_episode
    s = moving_step(world)
    r = fig2_renderer
    a = rgb(r.frame(s, Caption(top_left=("fig2", "t = 1.00 s"))))
    b = rgb(r.frame(s, Caption(top_left=("fig2", "t = 9.87 s"))))
    diff = np.any(a != b, axis=-1)
    rows, cols = np.nonzero(diff)
    assert diff.sum() > 10
    assert rows.max() < 2 * (r.text_px + 3) + 12 and cols.max() < r.view.width_px // 2


def test_moving_the_robot_changes_only_pixels_near_it(fig2_episode, fig2_renderer):
    _, world = fig2_episode
    r = fig2_renderer
    s = moving_step(world)
    q0 = s["q_robot"]
    q1 = (q0[0] + 0.3, q0[1] - 0.2)
    cap = Caption(top_left=("fig2",))
    a = rgb(r.frame(s, cap))
    b = rgb(r.frame(dict(s, q_robot=q1), cap))
    diff = np.any(a != b, axis=-1)
    arm = r.geometry.arm(Owner.ROBOT)
    reach = arm.radius + r.stop_distance_m + 2.0 / r.view.scale  # zone, plus 2 px of AA
    allowed = near_arm(r.view, arm, q0, reach) | near_arm(r.view, arm, q1, reach)
    assert diff.sum() > 2000  # the arm and its zone moved
    assert not np.any(diff & ~allowed)  # nothing else changed (the human arm included)


def test_incremental_board_layers_equal_fresh_ones(fig2_episode, fig2_renderer):
    lay, world = fig2_episode
    states = list(dict.fromkeys(s["state"] for s in world.steps))
    assert len(states) >= 4
    warm = fig2_renderer
    for state in [*states, states[0], states[-1]]:  # in order, then jumps back and forth
        fresh = FrameRenderer(lay, warm.stop_distance_m, warm.resume_distance_m)
        assert np.array_equal(warm.board_layer(state), fresh.board_layer(state))


def test_a_held_block_is_drawn_at_the_hand_not_in_its_cell(fig2_episode, fig2_renderer):
    _, world = fig2_episode
    r = fig2_renderer
    s = next(st for st in world.steps if st["robot_holds"] and st["robot_phase"] == "carry")
    block = s["state"].block(s["robot_holds"])
    px = rgb(r.frame(s))
    cx, cy = r.view.to_image(r.geometry.location_xy(block.location))
    # the block's cell shows the table (unless an arm passes over it)
    cell = px[int(cy) - 3 : int(cy) + 4, int(cx) - 3 : int(cx) + 4]
    grid = r.grid_layer[int(cy) - 3 : int(cy) + 4, int(cx) - 3 : int(cx) + 4, :3].astype(int)
    arm_over = near_arm(r.view, r.geometry.arm(Owner.HUMAN), s["q_human"], 0.05) | near_arm(
        r.view, r.geometry.arm(Owner.ROBOT), s["q_robot"], 0.05
    )
    if not arm_over[int(cy), int(cx)]:
        assert np.array_equal(cell, grid)
    hx, hy = r.view.to_image(r.geometry.arm(Owner.ROBOT).hand(np.asarray(s["q_robot"])))
    h = int(0.3 * r.cell_px)
    square = px[int(hy) - h : int(hy) + h, int(hx) - h : int(hx) + h]
    assert near(square, palette.ROBOT_BLOCK, 30).mean() > 0.4


def test_the_elbows_are_drawn_where_the_log_puts_them(fig2_episode, fig2_renderer):
    """The renderer draws the logged joint angles through the arm's own forward kinematics."""
    _, world = fig2_episode
    r = fig2_renderer
    v = r.view
    checked = 0
    for s in world.steps[::3]:
        if s["clearance_m"] < 0.15 or s["robot_holds"] or s["human_holds"]:
            continue
        px = rgb(r.frame(s))
        for o in Owner:
            elbow = r.geometry.arm(o).fk(np.asarray(s[f"q_{o.value}"]))[1]
            x, y = v.to_image(elbow)
            if 8 < x < v.width_px - 8 and 40 < y < v.height_px - 40:
                assert near(px[int(y), int(x)][None], palette.JOINT, 40).all(), (s["t"], o)
                checked += 1
    assert checked >= 10


def grown(mask, px=2):
    """``mask`` grown by ``px`` pixels (a square neighbourhood)."""
    out = mask.copy()
    for dy in range(-px, px + 1):
        for dx in range(-px, px + 1):
            out |= np.roll(np.roll(mask, dy, 0), dx, 1)
    return out


class AggFrameRenderer(FrameRenderer):
    """The frame renderer as it was before issue 28, the reference of the OpenCV compositing:
    every shape drawn with matplotlib's Agg renderer (one compound path each), the blocks as
    the board picture draws them (:func:`sharedtable.viz.board.draw_block`)."""

    def _draw_block(self, xy, block):
        from sharedtable.viz.board import draw_block

        for a in draw_block(self._ax, xy, block, self.geometry.cell_size, fontsize=self.fontsize):
            a.draw(self._canvas.get_renderer())
            a.remove()

    def _draw(self, polygons, face, alpha=1.0, edge=None, linewidth_pt=0.0, dashes=None):
        from matplotlib.path import Path as MplPath
        from matplotlib.transforms import IdentityTransform

        def rgba(color):
            return (*(c / 255 for c in palette.rgb(color)), 1.0)

        verts, codes = [], []
        for poly in polygons:
            p = self.view.to_display(poly)
            verts += [p, p[:1]]
            codes += [MplPath.MOVETO] + [MplPath.LINETO] * (len(p) - 1) + [MplPath.CLOSEPOLY]
        renderer = self._canvas.get_renderer()
        gc = renderer.new_gc()
        gc.set_antialiased(True)
        gc.set_alpha(alpha)
        gc.set_joinstyle("round")
        gc.set_linewidth(linewidth_pt if edge else 0.0)
        gc.set_foreground(rgba(edge or face or palette.TEXT), isRGBA=True)
        if dashes:
            gc.set_dashes(0, list(dashes))
        path = MplPath(np.concatenate(verts), codes)
        renderer.draw_path(gc, path, IdentityTransform(), rgba(face) if face else None)
        gc.restore()


def test_composited_frames_match_matplotlibs_drawing(fig2_episode, fig2_renderer):
    """Issue 28: the blocks and moving parts composited with OpenCV (and the block ids with
    Pillow) give the picture matplotlib's Agg renderer drew: a mean difference under 2 of 255
    levels, under 1.5 % of the pixels off by more than a quarter of the range (edges a pixel
    apart, the ids' glyphs), the arms at the same pixels (95 % of them) and the block pixels
    within 2 px of the other picture's (99 %; the ids' glyphs are Pillow's, not Agg's)."""
    from sharedtable.viz.animation import frame_captions
    from sharedtable.viz.arms import arm_color

    lay, world = fig2_episode
    r = fig2_renderer
    agg = AggFrameRenderer(lay, r.stop_distance_m, r.resume_distance_m)
    steps = world.steps
    picks = list(range(0, len(steps), 25))
    picks += [next(i for i, s in enumerate(steps) if s["stopped"])]  # the dashed outline
    picks += [next(i for i, s in enumerate(steps) if s["robot_holds"] and s["human_holds"])]
    caps = frame_captions(steps, picks, "fig2")
    arms = 0
    for i, cap in zip(picks, caps, strict=True):
        new, old = rgb(r.frame(steps[i], cap)), rgb(agg.frame(steps[i], cap))
        diff = np.abs(new - old).max(-1)
        assert np.abs(new - old).mean() < 2.0, steps[i]["t"]
        assert (diff > 64).mean() < 0.015, steps[i]["t"]
        for color in (palette.ROBOT_BLOCK, palette.HUMAN_BLOCK):  # (not the zone's red)
            a, b = near(new, color, 8), near(old, color, 8)
            stray = (a & ~grown(b)).sum() + (b & ~grown(a)).sum()  # an edge pixel or two
            assert a.sum() > 0.8 * b.sum() and stray <= 0.01 * b.sum(), (steps[i]["t"], color)
        for owner in Owner:
            a, b = near(new, arm_color(owner), 20), near(old, arm_color(owner), 20)
            assert (a & b).sum() >= 0.95 * max(a.sum(), b.sum()), (steps[i]["t"], owner)
            arms += a.sum()
    assert len(picks) >= 10 and arms > 1000 * len(picks)


def test_digits_are_tabular_so_a_caption_is_measured_by_its_pattern(fig2_episode):
    """The caption boxes' widths come from the string with its digits as 0 (cached): exact
    only while every digit has one advance width in the caption's font."""
    from sharedtable.viz.animation import frame_captions
    from sharedtable.viz.text import font as _font

    _, world = fig2_episode
    for bold in (False, True):
        font = _font(bold, 11)
        assert len({font.getlength(d) for d in "0123456789"}) == 1
        caps = frame_captions(world.steps, range(0, len(world.steps), 7), "fig2")
        for line in {t for c in caps for t in c.top_left + c.top_right + c.bottom_left}:
            zeros = "".join("0" if ch.isdigit() else ch for ch in line)
            assert font.getlength(line) == font.getlength(zeros), line


def test_a_kept_renderer_keeps_at_most_its_bound_of_board_layers(fig2_episode, monkeypatch):
    import sharedtable.viz.frames as frames

    lay, world = fig2_episode
    states = list(dict.fromkeys(s["state"] for s in world.steps))
    monkeypatch.setattr(frames, "MAX_BOARD_LAYERS", 2)
    r = FrameRenderer(lay, 0.08)
    for state in states:
        r.board_layer(state)
    assert list(r._layers) == states[-2:]  # the newest two
    fresh = FrameRenderer(lay, 0.08)
    assert np.array_equal(r.board_layer(states[0]), fresh.board_layer(states[0]))  # redrawn


def test_the_board_layer_carries_every_label(fig2_renderer):
    """The grid's labels are drawn with Pillow into the grid layer, each at its place: the
    picture is dark where a label's text lies and plain a label's size to its side."""
    from sharedtable.viz.board import grid_labels

    r = fig2_renderer
    layer = r.grid_layer[..., :3].astype(int).sum(-1)
    labels = grid_labels(r.geometry, r.layout.state, r.fontsize)
    assert len(labels) > 20
    for lab in labels:
        x, y = (round(c) for c in r.view.to_image(lab.xy))
        h = round(lab.size_pt * 100 / 72)
        x0 = {"left": x, "center": x - h // 2, "right": x - h}[lab.ha]
        y0 = {"top": y, "center": y - h // 2, "bottom": y - h}[lab.va]
        ink = layer[max(0, y0) : y0 + h, max(0, x0) : x0 + h]
        assert ink.min() < 3 * 200, lab  # a text pixel, darker than the table and the tints
