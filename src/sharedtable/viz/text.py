"""Text on the frames: DejaVu Sans (matplotlib's copy) rasterised by Pillow, each string once.

A string's coverage mask is cached (:func:`text_mask`), so a caption line that repeats from
frame to frame (a phase, a counter) is drawn once. A clock or a clearance is new in
almost every frame, and laying a string out and rasterising it costs about 0.1-0.3 ms (the
raqm layout and FreeType), so a left-aligned string with digits is *composed* from its
characters' cached glyphs instead (:func:`composed_mask`): each glyph at its pen position,
rounded to the pixel as Pillow places it, the glyphs' coverages composited one over the
other as FreeType's are. That gives Pillow's pixels for a string without kerning or ligatures. It is
done only for a string whose *pattern* (its digits as ``0``) composes to exactly the mask
Pillow renders for that pattern (checked once per pattern): DejaVu Sans's digits have one
advance width and no kerning, so every string of such a pattern composes exactly (a test
checks the captions' formats). Other strings are rendered whole.

Pillow and matplotlib's font manager are imported inside the functions.
"""

from __future__ import annotations

import math
import re
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np

from sharedtable.viz import palette

if TYPE_CHECKING:  # pragma: no cover
    from PIL import Image

_DIGITS = re.compile(r"[0-9]")


@lru_cache(maxsize=8)
def font(bold: bool, size_px: int) -> Any:
    """A DejaVu Sans font (matplotlib's) of ``size_px`` pixels for Pillow."""
    from matplotlib import font_manager
    from PIL import ImageFont

    prop = font_manager.FontProperties(family="DejaVu Sans", weight="bold" if bold else "normal")
    return ImageFont.truetype(font_manager.findfont(prop), size_px)


def pattern(text: str) -> str:
    """``text`` with each digit as ``0`` (strings of one pattern have one width)."""
    return _DIGITS.sub("0", text)


@lru_cache(maxsize=1024)
def rendered_mask(text: str, bold: bool, size_px: int, anchor: str) -> tuple[Any, tuple[int, int]]:
    """The coverage mask ("L" image) of ``text`` laid out and rasterised by Pillow, and its
    offset [px] from the anchor point (Pillow anchor, e.g. ``"la"``, ``"mm"``)."""
    from PIL import Image

    core, offset = font(bold, size_px).getmask2(text, mode="L", anchor=anchor)
    if not (core.size[0] and core.size[1]):
        return Image.new("L", (1, 1)), offset
    return Image.frombytes("L", core.size, bytes(core)), offset


@lru_cache(maxsize=512)
def _glyph(char: str, bold: bool, size_px: int) -> tuple[np.ndarray, int, int, float]:
    """One character's coverage (h, w) in [0, 1] (float32), its offset [px] from the pen on
    the ascender line, and its advance [px]."""
    mask, (dx, dy) = rendered_mask(char, bold, size_px, "la")
    cover = np.asarray(mask, dtype=np.float32) / 255.0
    return cover, dx, dy, font(bold, size_px).getlength(char)


def composed_mask(text: str, bold: bool, size_px: int) -> tuple[Any, tuple[int, int]]:
    """:func:`rendered_mask` of ``text`` (anchor ``"la"``) from its characters' glyphs (see
    the module docstring; exact only for a string without kerning or ligatures)."""
    from PIL import Image

    placed, x = [], 0.0
    for char in text:
        cover, dx, dy, advance = _glyph(char, bold, size_px)
        if char != " ":
            placed.append((math.floor(x + 0.5) + dx, dy, cover))
        x += advance
    if not placed:
        return rendered_mask(text, bold, size_px, "la")
    left = min(gx for gx, _, _ in placed)
    top = min(gy for _, gy, _ in placed)
    right = max(gx + c.shape[1] for gx, _, c in placed)
    bottom = max(gy + c.shape[0] for _, gy, c in placed)
    canvas = np.zeros((bottom - top, right - left), dtype=np.float32)
    inked = left  # [px] the right edge of the glyphs placed so far
    for gx, gy, cover in placed:
        h, w = cover.shape
        region = canvas[gy - top : gy - top + h, gx - left : gx - left + w]
        if gx < inked:  # overlaps a glyph before it: "over", as FreeType's glyphs land
            region += cover * (1.0 - region)
        else:
            region[...] = cover
        inked = max(inked, gx + w)
    data = (canvas * 255.0 + 0.5).astype(np.uint8)
    return Image.frombytes("L", (data.shape[1], data.shape[0]), data.tobytes()), (left, top)


@lru_cache(maxsize=256)
def composes(pattern_text: str, bold: bool, size_px: int) -> bool:
    """Whether :func:`composed_mask` of ``pattern_text`` draws what Pillow renders for it
    (the same ink at the same pixels)."""
    mask, (x0, y0) = rendered_mask(pattern_text, bold, size_px, "la")
    ours, (x1, y1) = composed_mask(pattern_text, bold, size_px)
    a, b = np.asarray(mask), np.asarray(ours)
    # place both on one canvas: a mask may carry empty rows or columns the other lacks
    left, top = min(x0, x1), min(y0, y1)
    h = max(y0 + a.shape[0], y1 + b.shape[0]) - top
    w = max(x0 + a.shape[1], x1 + b.shape[1]) - left
    canvas = np.zeros((2, h, w), dtype=np.uint8)
    canvas[0, y0 - top : y0 - top + a.shape[0], x0 - left : x0 - left + a.shape[1]] = a
    canvas[1, y1 - top : y1 - top + b.shape[0], x1 - left : x1 - left + b.shape[1]] = b
    return bool((canvas[0] == canvas[1]).all())


@lru_cache(maxsize=1024)
def text_mask(text: str, bold: bool, size_px: int, anchor: str = "la") -> tuple[Any, tuple]:
    """The coverage mask ("L" image) of ``text`` and its offset [px] from the anchor point:
    composed from glyphs where that is exact for the string's pattern, else rendered whole
    (cached: a phase with a block's id repeats from frame to frame)."""
    if anchor == "la" and _DIGITS.search(text) and composes(pattern(text), bold, size_px):
        return composed_mask(text, bold, size_px)
    return rendered_mask(text, bold, size_px, anchor)


def paste_text(
    im: Image.Image,
    xy: tuple[float, float],
    text: str,
    color: str,
    size_px: int,
    bold: bool = False,
    anchor: str = "la",
) -> None:
    """Draw ``text`` on ``im`` at ``xy`` [image px] (Pillow anchor, e.g. ``"la"``, ``"mm"``)."""
    mask, (dx, dy) = text_mask(text, bold, size_px, anchor)
    im.paste(palette.rgb(color), (round(xy[0]) + dx, round(xy[1]) + dy), mask)


def blend_text(
    buf: np.ndarray,
    xy: tuple[float, float],
    text: str,
    color: str,
    size_px: int,
    bold: bool = False,
    anchor: str = "la",
    alpha: float = 1.0,
) -> None:
    """:func:`paste_text` onto an (H, W, 3 or 4) uint8 raster ``buf``, in place (cut at its
    edges), ``alpha`` opaque."""
    mask, (dx, dy) = text_mask(text, bold, size_px, anchor)
    x0, y0 = round(xy[0]) + dx, round(xy[1]) + dy
    cover = np.asarray(mask, dtype=np.float32) * (alpha / 255.0)
    h, w = buf.shape[:2]
    ys = slice(max(0, -y0), min(cover.shape[0], h - y0))
    xs = slice(max(0, -x0), min(cover.shape[1], w - x0))
    if ys.start >= ys.stop or xs.start >= xs.stop:
        return
    cover = cover[ys, xs, None]
    region = buf[y0 + ys.start : y0 + ys.stop, x0 + xs.start : x0 + xs.stop, :3]
    ink = np.asarray(palette.rgb(color), dtype=np.float32)
    region[...] = (region + (ink - region) * cover + 0.5).astype(np.uint8)


def text_width(text: str, bold: bool, size_px: int) -> int:
    """[px] advance width of ``text``. DejaVu Sans's digits all have one width (tabular), so
    a clock or a counter is measured once per pattern of digits."""
    return _pattern_width(pattern(text), bold, size_px)


@lru_cache(maxsize=1024)
def _pattern_width(text: str, bold: bool, size_px: int) -> int:
    return math.ceil(font(bold, size_px).getlength(text))


__all__ = [
    "blend_text",
    "composed_mask",
    "composes",
    "font",
    "paste_text",
    "pattern",
    "rendered_mask",
    "text_mask",
    "text_width",
]
