"""The synthetic camera's renderer: a *video* of one table under one light.

:func:`sharedtable.perception.synthetic.render` draws independent stills: every call samples
new lighting (table tone, checkerboard contrast, gradient, highlights, blur), new block colours
and a new shadow, which is what the perception benchmark wants (accuracy across conditions).
A camera filming a trial sees one lighting for the whole stream, and only the arms, the blocks'
places and the sensor noise change from frame to frame. :class:`VideoRenderer` draws those
stream constants once, from the generator, when it is built (the same ranges as
:class:`~sharedtable.perception.synthetic.RenderOptions`), renders the static table once, and
per frame draws only the blocks, the robot, the glove and its shadow on a copy (with the
stills' supersampled polygon filling and drawing order), then applies the precomputed lighting,
the blur and fresh noise. The noise is Gaussian, quantised to 256 levels (a lookup of uniform
bytes drawn from the generator). The ground truth is the stills' (block visibility measured in
the image, the glove's true clearance).
"""

from __future__ import annotations

import cv2
import numpy as np
from scipy.special import ndtri

from sharedtable.board import Cell, Owner
from sharedtable.geometry import TableGeometry
from sharedtable.perception.synthetic import (
    BLOCK_BGR,
    ROBOT_ARM_BGR,
    SUPERSAMPLE,
    CameraPose,
    GroundTruth,
    RenderOptions,
    Scene,
    _fill,
    _proj,
    _rect,
    block_truth,
    capsule_polygon,
    glove_clearance,
    robot_arm,
    visible_fraction,
)

NOISE_LEVELS = 256


class VideoRenderer:
    """Frames of one camera on one table (see the module docstring).

    Args:
        camera: the camera pose.
        geometry: the table.
        rng: draws the stream's constants now and the noise of every frame.
        options: the ranges the constants are drawn from (and the glove's colour).
    """

    def __init__(
        self,
        camera: CameraPose,
        geometry: TableGeometry,
        rng: np.random.Generator,
        options: RenderOptions | None = None,
    ) -> None:
        self.camera = camera
        self.geometry = geometry
        self.rng = rng
        self.options = opt = options or RenderOptions()
        w0, h0 = camera.image_size
        k = SUPERSAMPLE
        self._h1 = camera.homography()
        scale = np.array([[k, 0, (k - 1) / 2.0], [0, k, (k - 1) / 2.0], [0, 0, 1]])
        self._hk = scale @ self._h1
        # The static table, supersampled.
        img = np.empty((h0 * k, w0 * k, 3), np.uint8)
        img[..., 0], img[..., 1], img[..., 2] = 55, 58, 60
        hw, hd, cs = geometry.half_width, geometry.half_depth, geometry.cell_size
        tone = int(rng.integers(175, 200))
        _fill(img, self._hk, [_rect(0, 0, hw + 0.2, hd + 0.3)], (tone, tone, tone - 5))
        light, dark = int(rng.integers(215, 240)), int(rng.integers(35, 70))
        cells: dict[int, list] = {0: [], 1: []}
        for r in range(geometry.rows):
            for c in range(geometry.cols):
                xy = geometry.cell_xy(Cell(r, c))
                cells[(r + c) % 2].append(_rect(xy[0], xy[1], cs / 2, cs / 2))
        _fill(img, self._hk, cells[0], (dark, dark, dark))
        _fill(img, self._hk, cells[1], (light, light, light))
        self._table = img
        # The light: gain (level and gradient) and specular highlights, at output size.
        gx, gy = rng.uniform(-1, 1, 2) * opt.gradient
        u = np.linspace(-0.5, 0.5, w0, dtype=np.float32)[None, :]
        v = np.linspace(-0.5, 0.5, h0, dtype=np.float32)[:, None]
        gain = (rng.uniform(0.9, 1.05) + gx * u + gy * v).astype(np.float32)
        self._gain = cv2.merge([gain, gain, gain])
        spot = np.zeros((h0, w0), np.float32)
        for _ in range(int(rng.integers(0, opt.highlights + 1))):
            c = (int(rng.integers(0, w0)), int(rng.integers(0, h0)))
            ax = (int(rng.integers(3, 10)), int(rng.integers(3, 10)))
            cv2.ellipse(spot, c, ax, float(rng.uniform(0, 180)), 0, 360, 1.0, -1)
        spot = cv2.GaussianBlur(spot, (0, 0), 3.0) * np.float32(rng.uniform(80, 160))
        self._spot = cv2.merge([spot, spot, spot])
        self._blur = float(rng.uniform(*opt.blur_sigma))
        sigma = float(rng.uniform(*opt.noise_sigma))
        p = (np.arange(NOISE_LEVELS) + 0.5) / NOISE_LEVELS
        self._noise_lut = (sigma * ndtri(p)).astype(np.float32)
        self._shadow_offset = rng.uniform(-0.03, 0.03, 2)
        self._shadow_strength = float(rng.uniform(0.3, 0.5))
        gl = np.array(opt.glove_bgr, float) * rng.uniform(0.85, 1.1)
        self._glove_bgr = tuple(int(v) for v in np.clip(gl, 0, 255))
        self._block_bgr: dict[str, tuple[int, int, int]] = {}

    def _colour(self, block_id: str, owner: Owner) -> tuple[int, int, int]:
        if block_id not in self._block_bgr:
            base = np.array(BLOCK_BGR[owner], float) * self.rng.uniform(0.85, 1.1)
            self._block_bgr[block_id] = tuple(int(v) for v in np.clip(base, 0, 255))
        return self._block_bgr[block_id]

    def render(self, scene: Scene) -> tuple[np.ndarray, GroundTruth]:
        """One BGR uint8 frame of ``scene`` and its ground truth."""
        g = self.geometry
        w0, h0 = self.camera.image_size
        hk = self._hk
        img = self._table.copy()
        h, w = img.shape[:2]
        block_polys = []
        for b in scene.blocks:
            poly = _rect(b.xy[0], b.xy[1], b.side / 2, b.side / 2, b.angle)
            block_polys.append(poly)
            _fill(img, hk, [poly], self._colour(b.id, b.owner))
        robot_q, capsules, robot_polys = robot_arm(scene, g)
        occluder = np.zeros((h, w), np.uint8)
        _fill(img, hk, robot_polys, ROBOT_ARM_BGR)
        _fill(occluder, hk, robot_polys, 255)
        segs = np.zeros((0, 2, 2))
        if scene.human_q is not None:
            hp = g.arm(Owner.HUMAN).fk(np.asarray(scene.human_q, float))
            segs = np.stack([hp[:2], hp[1:]], 1)
            polys = [capsule_polygon(s[0], s[1], scene.glove_radius) for s in segs]
            if self.options.shadow:
                self._shadow(img, [p + self._shadow_offset for p in polys])
            _fill(img, hk, polys, self._glove_bgr)
            _fill(occluder, hk, polys, 255)
        truth = GroundTruth(
            table_to_image=self._h1,
            blocks=[
                block_truth(b, self.geometry, visible_fraction(self._hk, poly, occluder))
                for b, poly in zip(scene.blocks, block_polys, strict=True)
            ],
            glove_segments=segs,
            glove_radius=scene.glove_radius if scene.human_q is not None else 0.0,
            robot_q=robot_q,
            arm_distance_m=glove_clearance(segs, scene.glove_radius, capsules),
        )
        small = cv2.resize(img, (w0, h0), interpolation=cv2.INTER_AREA)
        f = cv2.multiply(small, self._gain, dtype=cv2.CV_32F)
        f = cv2.GaussianBlur(cv2.add(f, self._spot), (0, 0), self._blur)
        idx = self.rng.integers(0, NOISE_LEVELS, f.shape, dtype=np.uint8)
        f = cv2.add(f, cv2.LUT(idx, self._noise_lut))
        return np.clip(f, 0, 255).astype(np.uint8), truth

    def _shadow(self, img: np.ndarray, polys: list[np.ndarray]) -> None:
        """Darken ``img`` (supersampled) under the arm's soft shadow, within its bounds."""
        w0, h0 = self.camera.image_size
        k = SUPERSAMPLE
        pix = _proj(self._h1, np.vstack(polys))
        pad = 13  # [px] three sigmas of the shadow's blur, plus a margin
        x0, y0 = np.maximum(np.floor(pix.min(0)).astype(int) - pad, 0)
        x1, y1 = np.minimum(np.ceil(pix.max(0)).astype(int) + pad, [w0, h0])
        if x1 <= x0 or y1 <= y0:
            return
        sh = np.zeros((h0, w0), np.uint8)
        _fill(sh, self._h1, polys, 255)
        sh = cv2.GaussianBlur(sh[y0:y1, x0:x1], (0, 0), 4.0)
        dim = 255 - (sh.astype(np.float32) * self._shadow_strength).astype(np.uint8)
        dim = cv2.resize(dim, ((x1 - x0) * k, (y1 - y0) * k), interpolation=cv2.INTER_LINEAR)
        roi = img[y0 * k : y1 * k, x0 * k : x1 * k]
        roi[:] = cv2.multiply(roi, cv2.merge([dim, dim, dim]), scale=1 / 255.0)


__all__ = ["VideoRenderer"]
