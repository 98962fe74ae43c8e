"""viz.text: a caption string composed from cached glyphs has Pillow's pixels."""

import numpy as np
import pytest

from sharedtable.viz import text


def _ink(mask_and_offset) -> dict[tuple[int, int], int]:
    """The nonzero coverage of a mask by pixel (x, y) relative to the anchor."""
    mask, (x0, y0) = mask_and_offset
    a = np.asarray(mask)
    ys, xs = np.nonzero(a)
    return {(int(x) + x0, int(y) + y0): int(a[y, x]) for y, x in zip(ys, xs, strict=True)}


NUMBERS = (  # the caption lines new in almost every frame: composed from glyphs
    [f"t = {k / 100:5.2f} s" for k in range(0, 10_000, 37)]
    + [f"t = {k / 100:5.2f} s" for k in range(10_000, 40_000, 997)]  # past 100 s
    + [f"clearance: {k / 10:.1f} cm" for k in range(0, 2_000, 7)]
    + [f"safety stops: {k}" for k in range(0, 120, 3)]
)
OTHERS = ("clearance: nan cm", "layout 'fig2'", "easy / task-oriented R1 2", "AVAST 10")


@pytest.mark.parametrize("bold", [False, True])
@pytest.mark.parametrize("size_px", [11, 14])  # the caption's sizes at 320-480 and 640 px
def test_composed_captions_equal_pillows_rendering(bold, size_px):
    for line in [*NUMBERS, *OTHERS]:
        got = text.text_mask(line, bold, size_px)
        want = text.rendered_mask(line, bold, size_px, "la")
        assert _ink(got) == _ink(want), line
        assert (got is not want) or line in OTHERS, line
        assert text.text_mask(line, bold, size_px) is got  # cached


def test_digits_neither_kern_nor_change_width():
    """Why one pattern's check covers all its strings: every digit has one advance, and a
    digit next to any printable character adds its advance exactly (no kerning)."""
    for bold in (False, True):
        font = text.font(bold, 11)
        digits = "0123456789"
        assert len({font.getlength(d) for d in digits}) == 1
        for c in map(chr, range(32, 127)):
            for d in digits:
                pair = font.getlength(c) + font.getlength(d)
                assert font.getlength(c + d) == pair == font.getlength(d + c), (c, d)


def test_a_string_that_kerns_is_rendered_whole():
    """ "AV" kerns in DejaVu Sans: glyph by glyph would set them too far apart."""
    font = text.font(False, 11)
    assert font.getlength("AV") < font.getlength("A") + font.getlength("V")
    assert not text.composes(text.pattern("AV 0"), False, 11)
    got = text.text_mask("AV 1", False, 11)
    assert got is text.rendered_mask("AV 1", False, 11, "la")


def test_other_anchors_and_plain_words_are_rendered_and_cached():
    assert text.text_mask("R1", True, 9, "mm") is text.rendered_mask("R1", True, 9, "mm")
    assert text.text_mask("robot: reach", False, 11) is text.text_mask("robot: reach", False, 11)
