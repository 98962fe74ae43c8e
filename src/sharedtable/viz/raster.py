"""Anti-aliased polygons composited onto an RGBA raster with OpenCV (a frame's moving parts).

:func:`draw_polygons` fills and outlines polygons given in OpenCV's fixed-point pixel
coordinates (:data:`SHIFT` fractional bits, a pixel's centre at an integer: :func:`fixed_point`
of image coordinates whose pixel ``(i, j)`` spans ``[i, i + 1] x [j, j + 1]``, as matplotlib's
Agg renderer has them). A translucent drawing is made on a copy of the polygons' bounding box
and blended back, so overlapping polygons (the two capsules of an arm's safety zone) cover
their union once, with no darker overlap. OpenCV is imported inside the functions.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator, Sequence

import numpy as np

from sharedtable.viz import palette

SHIFT = 4  # fractional bits of OpenCV's fixed-point coordinates (1/16 px)
DPI = 100.0  # [px / in] of the pictures (sharedtable.viz.frames.DPI)
PX_PER_PT = DPI / 72  # [px / pt] line widths and dashes are given in points


@contextlib.contextmanager
def one_thread() -> Iterator[None]:
    """OpenCV on the calling thread only, inside the block (its thread pool costs more CPU
    than it saves on a frame's small regions; the animations of an experiment run in
    parallel processes instead)."""
    import cv2

    before = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        yield
    finally:
        cv2.setNumThreads(before)


def fixed_point(xy_px: np.ndarray) -> np.ndarray:
    """(n, 2) int32 OpenCV fixed-point coordinates of image points ``xy_px`` [px] (origin at
    the top left corner of the top left pixel)."""
    xy = np.asarray(xy_px, dtype=float) - 0.5
    return np.rint(xy * (1 << SHIFT)).astype(np.int32)


def draw_polygons(
    buf: np.ndarray,
    polygons: Sequence[np.ndarray],
    face: str | None,
    alpha: float = 1.0,
    edge: str | None = None,
    line_px: float = 0.0,
    dashes_px: tuple[float, float] | None = None,
) -> None:
    """Draw closed ``polygons`` (fixed point) onto ``buf`` (H, W, 4) uint8 RGBA, in place.

    Args:
        buf: the raster (C-contiguous).
        polygons: each (n, 2) int32 (:func:`fixed_point`).
        face: fill colour (``#rrggbb``), or None.
        alpha: opacity in (0, 1] of the whole drawing (fill and outline).
        edge: outline colour, or None.
        line_px: outline width [px] (OpenCV draws whole pixels: at least 1).
        dashes_px: ``(on, off)`` [px] of a dashed outline, from each polygon's first point.
    """
    import cv2

    if alpha < 1.0:
        x0, y0, x1, y1 = _bounds(polygons, buf.shape, line_px)
        if x0 >= x1 or y0 >= y1:
            return
        region = buf[y0:y1, x0:x1]
        target = np.ascontiguousarray(region)
        polygons = [p - (x0 << SHIFT, y0 << SHIFT) for p in polygons]
    else:
        target = buf
    if face is not None:
        color = _cv_color(face)
        for p in polygons:  # one by one: a compound fill would leave their overlap empty
            cv2.fillPoly(target, [p], color, cv2.LINE_AA, SHIFT)
    if edge is not None and line_px > 0:
        lines = polygons if not dashes_px else [d for p in polygons for d in dashed(p, dashes_px)]
        width = max(1, round(line_px))
        cv2.polylines(target, lines, not dashes_px, _cv_color(edge), width, cv2.LINE_AA, SHIFT)
    if alpha < 1.0:
        cv2.addWeighted(target, alpha, region, 1.0 - alpha, 0.0, dst=target)
        region[...] = target


def dashed(p: np.ndarray, dashes_px: tuple[float, float]) -> list[np.ndarray]:
    """The dashes (open polylines, fixed point) of closed polygon ``p``: ``dashes_px[0]`` on,
    ``dashes_px[1]`` off [px], along its outline from its first point."""
    closed = np.concatenate([p, p[:1]]).astype(float)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(closed, axis=0).T))])
    on, off = (float(d) * (1 << SHIFT) for d in dashes_px)
    starts = np.arange(0.0, s[-1], on + off)
    ends = np.minimum(starts + on, s[-1])
    # each dash: from its start through the outline's corners inside it to its end
    at = np.unique(np.concatenate([starts, ends, s]))
    xy = np.rint(np.stack([np.interp(at, s, closed[:, 0]), np.interp(at, s, closed[:, 1])], -1))
    first, last = np.searchsorted(at, starts), np.searchsorted(at, ends)
    pts = xy.astype(np.int32)
    return [pts[i : j + 1] for i, j in zip(first.tolist(), last.tolist(), strict=True) if j > i]


def _cv_color(color: str) -> tuple[int, int, int, int]:
    """``color`` as OpenCV draws it on the RGBA raster (opaque)."""
    return (*palette.rgb(color), 255)


def _bounds(polygons: Sequence[np.ndarray], shape: tuple, line_px: float) -> tuple:
    """The pixel box ``(x0, y0, x1, y1)`` (inside an image of ``shape``) around fixed-point
    ``polygons`` with their outline and anti-aliased edge."""
    allp = np.concatenate(polygons) >> SHIFT
    pad = 2 + math.ceil(line_px)
    x0, y0 = np.maximum(allp.min(0) - pad, 0)
    x1, y1 = allp.max(0) + pad + 1
    return int(x0), int(y0), int(min(x1, shape[1])), int(min(y1, shape[0]))


__all__ = ["DPI", "PX_PER_PT", "SHIFT", "dashed", "draw_polygons", "fixed_point", "one_thread"]
