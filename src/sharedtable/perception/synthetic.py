"""A synthetic overhead camera: renders the table, its grid, blocks and a gloved arm.

Used by the tests, the benchmark and ``sharedtable perception-demo``. The renderer knows the
ground truth; the detector never reads it (it sees only the image and a calibration).

Model: a pinhole camera (focal length [px], position [m] in the table frame, z up) looking at
a point of the table; the table is a plane, so table -> image is a homography
``K [r1 r2 t]``. Everything lies on the table plane (no parallax for the arm). Every polygon is
projected and filled with anti-aliasing, then the image gets a lighting gradient, a soft
shadow of the arm, specular highlights, Gaussian blur and Gaussian noise, all drawn from a
``numpy.random.Generator``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from sharedtable.board import BoardState, Cell, Owner
from sharedtable.geometry import TableGeometry, segment_distance
from sharedtable.perception.arm import RobotCapsules, planar_arm_capsules

IMAGE_SIZE = (640, 480)  # [px] width, height
BLOCK_BGR = {Owner.ROBOT: (40, 40, 205), Owner.HUMAN: (30, 200, 225)}
GLOVE_BGR = (200, 95, 25)
GREEN_GLOVE_BGR = (60, 180, 40)
ROBOT_ARM_BGR = (120, 120, 120)
_SHIFT = 4  # fixed-point bits for sub-pixel polygon filling
SUPERSAMPLE = 2  # canvas pixels per image pixel (each axis)


@dataclass(frozen=True)
class CameraPose:
    """A pinhole camera above the table.

    Attributes:
        position: [m] camera centre (x, y, z) in the table frame, z up (height above table).
        look_at: [m] table point on the optical axis.
        roll: [rad] rotation about the optical axis (0: table +y points image-up).
        focal_px: [px] focal length.
        image_size: [px] (width, height).
    """

    position: tuple[float, float, float] = (0.0, 0.0, 1.2)
    look_at: tuple[float, float] = (0.0, 0.0)
    roll: float = 0.0
    focal_px: float = 620.0
    image_size: tuple[int, int] = IMAGE_SIZE

    def homography(self) -> np.ndarray:
        """The 3x3 table [m] -> image [px] homography."""
        c = np.asarray(self.position, float)
        z = np.array([self.look_at[0], self.look_at[1], 0.0]) - c
        z /= np.linalg.norm(z)
        up = np.array([-math.sin(self.roll), math.cos(self.roll), 0.0])
        y = -(up - (up @ z) * z)
        y /= np.linalg.norm(y)
        x = np.cross(y, z)
        r = np.stack([x, y, z])  # rows: camera axes in the table frame
        w, h = self.image_size
        k = np.array([[self.focal_px, 0, w / 2.0], [0, self.focal_px, h / 2.0], [0, 0, 1]])
        t = -r @ c
        return k @ np.column_stack([r[:, 0], r[:, 1], t])

    @classmethod
    def random(
        cls, rng: np.random.Generator, image_size: tuple[int, int] = IMAGE_SIZE
    ) -> CameraPose:
        """A plausible overhead pose: 1.0-1.4 m high, up to ~12 deg off vertical, small roll."""
        height = rng.uniform(1.0, 1.4)
        tilt = rng.uniform(0.0, math.radians(12))
        az = rng.uniform(0, 2 * math.pi)
        off = height * math.tan(tilt)
        look = rng.uniform(-0.03, 0.03, 2)
        pos = (look[0] + off * math.cos(az), look[1] + off * math.sin(az), height)
        # Fit about 1.25 m of table across the image width.
        focal = image_size[0] * height / 1.25 * rng.uniform(0.97, 1.05)
        return cls(
            pos, (float(look[0]), float(look[1])), rng.uniform(-0.05, 0.05), focal, image_size
        )


@dataclass(frozen=True)
class SceneBlock:
    """A block on the table: ``xy`` [m] centre, ``angle`` [rad], ``side`` [m]."""

    id: str
    owner: Owner
    xy: tuple[float, float]
    angle: float
    side: float


@dataclass(frozen=True)
class Scene:
    """What is on the table.

    Attributes:
        blocks: the blocks.
        human_q: [rad] the human arm's joint angles (the glove follows its links), or None.
        robot_q: [rad] the planar robot's joint angles, drawn as a grey arm; None = at rest.
        glove_radius: [m] half the thickness of the gloved arm.
        robot_capsules: another robot's arm on the table plane (segments (K, 2, 2) [m], radii
            (K,) [m], e.g. a UR5's projected capsules), drawn instead of the planar arm.
    """

    blocks: tuple[SceneBlock, ...] = ()
    human_q: tuple[float, float] | None = None
    robot_q: tuple[float, float] | None = None
    glove_radius: float = 0.03
    robot_capsules: RobotCapsules | None = None


@dataclass(frozen=True)
class RenderOptions:
    """Image degradations (ranges are sampled per frame from the generator).

    Attributes:
        blur_sigma: [px] Gaussian blur sigma range.
        noise_sigma: [grey levels] Gaussian noise sigma range.
        gradient: maximum relative brightness change across the image.
        highlights: maximum number of specular highlights.
        shadow: draw the arm's soft shadow.
        glove_bgr: glove colour.
    """

    blur_sigma: tuple[float, float] = (0.5, 1.1)
    noise_sigma: tuple[float, float] = (1.5, 5.0)
    gradient: float = 0.25
    highlights: int = 3
    shadow: bool = True
    glove_bgr: tuple[int, int, int] = GLOVE_BGR


@dataclass
class GroundTruth:
    """What the renderer put in the image (never given to the detector).

    Attributes:
        table_to_image: the true homography.
        blocks: per block: ``id``, ``owner``, ``cell`` (str), ``xy`` [m], ``visible``
            (fraction of its image area not hidden by an arm, 0..1).
        glove_segments: (K, 2, 2) [m] the glove's centre polyline as segments.
        glove_radius: [m].
        robot_q: [rad] planar robot joint angles used (None when ``robot_capsules`` were drawn).
        arm_distance_m: [m] surface distance from the glove to the robot's link capsules
            (inf without a glove).
    """

    table_to_image: np.ndarray
    blocks: list[dict] = field(default_factory=list)
    glove_segments: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 2)))
    glove_radius: float = 0.0
    robot_q: np.ndarray | None = None
    arm_distance_m: float = math.inf


def _proj(h: np.ndarray, pts: np.ndarray) -> np.ndarray:
    q = np.hstack([pts, np.ones((len(pts), 1))]) @ h.T
    return q[:, :2] / q[:, 2:3]


def _fill(img: np.ndarray, h: np.ndarray, polys: list[np.ndarray], color) -> None:
    # Aliased fill on a supersampled canvas (OpenCV's LINE_AA fill is biased by ~0.4 px).
    for p in polys:  # one at a time: overlapping polygons must not cancel out
        pix = np.round(_proj(h, p) * (1 << _SHIFT)).astype(np.int32)
        cv2.fillPoly(img, [pix], color, lineType=cv2.LINE_8, shift=_SHIFT)


def _rect(cx: float, cy: float, hx: float, hy: float, angle: float = 0.0) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
    return local @ np.array([[c, s], [-s, c]]) + [cx, cy]


def capsule_polygon(p0: np.ndarray, p1: np.ndarray, r: float, n: int = 10) -> np.ndarray:
    """Outline (2n+2, 2) [m] of the capsule of radius ``r`` [m] around segment p0-p1."""
    d = np.asarray(p1, float) - np.asarray(p0, float)
    a = math.atan2(d[1], d[0])
    t1 = np.linspace(a - math.pi / 2, a + math.pi / 2, n + 1)
    t0 = np.linspace(a + math.pi / 2, a + 3 * math.pi / 2, n + 1)
    return np.vstack(
        [
            np.asarray(p1) + r * np.stack([np.cos(t1), np.sin(t1)], -1),
            np.asarray(p0) + r * np.stack([np.cos(t0), np.sin(t0)], -1),
        ]
    )


def visible_fraction(h: np.ndarray, poly: np.ndarray, occluder: np.ndarray) -> float:
    """Fraction (0..1) of the table polygon ``poly`` [m], projected by the homography ``h``
    into the image, that the ``occluder`` mask (same size as the image, 255 = hidden) leaves
    visible; 0 when the polygon falls outside the image."""
    rows, cols = occluder.shape
    pix = _proj(h, poly)
    x0, y0 = np.floor(pix.min(0)).astype(int) - 1
    x1, y1 = np.ceil(pix.max(0)).astype(int) + 2
    x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, cols), min(y1, rows)
    if x1 <= x0 or y1 <= y0:
        return 0.0
    m = np.zeros((y1 - y0, x1 - x0), np.uint8)
    cv2.fillPoly(m, [np.round((pix - [x0, y0]) * 16).astype(np.int32)], 255, shift=4)
    total = int(np.count_nonzero(m))
    if not total:
        return 0.0
    return 1.0 - int(np.count_nonzero(m & occluder[y0:y1, x0:x1])) / total


def block_truth(block, geometry: TableGeometry, visible: float) -> dict:
    """A block's ground-truth record: id, owner, cell (None off the grid), position [m] and
    visible fraction."""
    cell = geometry.cell_at(block.xy)
    return {
        "id": block.id,
        "owner": str(block.owner),
        "cell": str(cell) if cell else None,
        "xy": block.xy,
        "visible": visible,
    }


def robot_arm(
    scene: Scene, geometry: TableGeometry
) -> tuple[np.ndarray | None, RobotCapsules, list[np.ndarray]]:
    """The robot arm a scene shows: its planar joint angles [rad] (None when the scene gives
    another robot's capsules), its link capsules on the table plane [m], and the polygons drawn
    for them [m] (radius shrunk to 90%, the arm's visible outline)."""
    if scene.robot_capsules is not None:
        robot_q = None
        capsules = (np.asarray(scene.robot_capsules[0], float), np.asarray(scene.robot_capsules[1]))
    else:
        robot_q = (
            np.asarray(scene.robot_q, float)
            if scene.robot_q is not None
            else geometry.rest_configuration(Owner.ROBOT)
        )
        capsules = planar_arm_capsules(geometry, robot_q)
    polys = [
        capsule_polygon(seg[0], seg[1], r * 0.9)
        for seg, r in zip(capsules[0], capsules[1], strict=True)
    ]
    return robot_q, capsules, polys


def scene_from_board(
    state: BoardState, geometry: TableGeometry, rng: np.random.Generator | None = None
) -> Scene:
    """Blocks of a board state at their cells' centres (jittered when ``rng`` is given)."""
    blocks = []
    cs = geometry.cell_size
    for b in state.blocks:
        if not isinstance(b.location, Cell):
            continue
        xy = geometry.cell_xy(b.location)
        ang = 0.0
        if rng is not None:
            xy = xy + rng.uniform(-0.04, 0.04, 2) * cs
            ang = rng.uniform(-0.1, 0.1)
        blocks.append(SceneBlock(b.id, b.owner, (float(xy[0]), float(xy[1])), ang, 0.75 * cs))
    return Scene(tuple(blocks))


def random_human_q(rng: np.random.Generator, geometry: TableGeometry) -> tuple[float, float]:
    """Human joint angles with the hand at a random point over (or just below) the grid."""
    arm = geometry.arm(Owner.HUMAN)
    while True:
        x = rng.uniform(-geometry.half_width, geometry.half_width)
        y = rng.uniform(-geometry.half_depth - 0.05, geometry.half_depth - geometry.cell_size)
        q = arm.choose_ik((x, y))
        if q is not None:
            return float(q[0]), float(q[1])


def random_scene(
    rng: np.random.Generator,
    geometry: TableGeometry,
    n_robot: int = 6,
    n_human: int = 6,
    arm_probability: float = 0.85,
    robot_moves: float = 0.5,
) -> Scene:
    """Blocks in distinct random cells, a gloved arm (usually), the robot at rest or reaching."""
    n = geometry.rows * geometry.cols
    idx = rng.choice(n, size=n_robot + n_human, replace=False)
    blocks = []
    cs = geometry.cell_size
    for k, i in enumerate(idx):
        owner = Owner.ROBOT if k < n_robot else Owner.HUMAN
        cell = Cell(int(i) // geometry.cols, int(i) % geometry.cols)
        xy = geometry.cell_xy(cell) + rng.uniform(-0.04, 0.04, 2) * cs
        bid = f"R{k + 1}" if owner is Owner.ROBOT else f"H{k - n_robot + 1}"
        side = cs * rng.uniform(0.72, 0.78)
        blocks.append(
            SceneBlock(bid, owner, (float(xy[0]), float(xy[1])), rng.uniform(-0.1, 0.1), side)
        )
    human_q = random_human_q(rng, geometry) if rng.random() < arm_probability else None
    robot_q = None
    if rng.random() < robot_moves:
        arm = geometry.arm(Owner.ROBOT)
        for _ in range(20):
            x = rng.uniform(-geometry.half_width, geometry.half_width)
            y = rng.uniform(0.0, geometry.half_depth)
            q = arm.choose_ik((x, y))
            if q is not None:
                robot_q = (float(q[0]), float(q[1]))
                break
    return Scene(tuple(blocks), human_q, robot_q, glove_radius=rng.uniform(0.026, 0.034))


def glove_clearance(segments: np.ndarray, radius: float, capsules: RobotCapsules) -> float:
    """[m] surface distance between glove capsules (K, 2, 2) of ``radius`` [m] and the robot's
    capsules."""
    robot_segs, radii = capsules
    if len(segments) == 0 or len(robot_segs) == 0:
        return math.inf
    d = (
        segment_distance(
            segments[:, None, 0, :],
            segments[:, None, 1, :],
            robot_segs[None, :, 0, :],
            robot_segs[None, :, 1, :],
        )
        - np.asarray(radii)[None, :]
    )
    return float(d.min() - radius)


def render(
    scene: Scene,
    camera: CameraPose,
    geometry: TableGeometry,
    rng: np.random.Generator,
    options: RenderOptions | None = None,
) -> tuple[np.ndarray, GroundTruth]:
    """Render a BGR uint8 image of ``scene`` and its :class:`GroundTruth`."""
    opt = options or RenderOptions()
    w0, h0 = camera.image_size
    hm0 = camera.homography()
    k = SUPERSAMPLE
    # Output pixel u covers canvas pixels k*u .. k*u + k - 1 (centre k*u + (k - 1)/2).
    scale = np.array([[k, 0, (k - 1) / 2.0], [0, k, (k - 1) / 2.0], [0, 0, 1]])
    hm = scale @ hm0
    w, h = w0 * k, h0 * k
    img = np.empty((h, w, 3), np.uint8)
    img[:] = (55, 58, 60)
    hw, hd, cs = geometry.half_width, geometry.half_depth, geometry.cell_size
    tone = int(rng.integers(175, 200))
    _fill(img, hm, [_rect(0, 0, hw + 0.2, hd + 0.3)], (tone, tone, tone - 5))
    light, dark = int(rng.integers(215, 240)), int(rng.integers(35, 70))
    # Checkerboard: cell (0, 0) (A1) dark, alternating.
    cells = {0: [], 1: []}
    for r in range(geometry.rows):
        for c in range(geometry.cols):
            xy = geometry.cell_xy(Cell(r, c))
            cells[(r + c) % 2].append(_rect(xy[0], xy[1], cs / 2, cs / 2))
    _fill(img, hm, cells[0], (dark, dark, dark))
    _fill(img, hm, cells[1], (light, light, light))
    # Blocks.
    block_polys = []
    for b in scene.blocks:
        poly = _rect(b.xy[0], b.xy[1], b.side / 2, b.side / 2, b.angle)
        block_polys.append(poly)
        base = np.array(BLOCK_BGR[b.owner], float) * rng.uniform(0.85, 1.1)
        _fill(img, hm, [poly], tuple(int(v) for v in np.clip(base, 0, 255)))
    # Robot arm (grey): the planar arm at robot_q, or the given capsules.
    robot_q, capsules, robot_polys = robot_arm(scene, geometry)
    occluder = np.zeros((h, w), np.uint8)
    _fill(img, hm, robot_polys, ROBOT_ARM_BGR)
    _fill(occluder, hm, robot_polys, 255)
    # Glove: shadow first, then the arm.
    segs = np.zeros((0, 2, 2))
    if scene.human_q is not None:
        harm = geometry.arm(Owner.HUMAN)
        hp = harm.fk(np.asarray(scene.human_q, float))
        segs = np.stack([hp[:2], hp[1:]], 1)
        polys = [capsule_polygon(s[0], s[1], scene.glove_radius) for s in segs]
        if opt.shadow:  # soft shadow, computed at output resolution then upscaled
            sh = np.zeros((h0, w0), np.uint8)
            off = rng.uniform(-0.03, 0.03, 2)
            _fill(sh, hm0, [p + off for p in polys], 255)
            sh = cv2.GaussianBlur(sh, (0, 0), 4.0)
            dim = 255 - (sh.astype(np.float32) * rng.uniform(0.3, 0.5)).astype(np.uint8)
            dim = cv2.resize(dim, (w, h), interpolation=cv2.INTER_LINEAR)
            img = cv2.multiply(img, cv2.merge([dim, dim, dim]), scale=1 / 255.0)
        gl = np.array(opt.glove_bgr, float) * rng.uniform(0.85, 1.1)
        _fill(img, hm, polys, tuple(int(v) for v in np.clip(gl, 0, 255)))
        _fill(occluder, hm, polys, 255)
    # Ground truth of the blocks (visibility measured in the image).
    gt_blocks = [
        block_truth(b, geometry, visible_fraction(hm, poly, occluder))
        for b, poly in zip(scene.blocks, block_polys, strict=True)
    ]
    # Down to the output resolution; lighting gradient, highlights, blur, noise.
    w, h = w0, h0
    f = cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA).astype(np.float32)
    gx, gy = rng.uniform(-1, 1, 2) * opt.gradient
    u = np.linspace(-0.5, 0.5, w, dtype=np.float32)[None, :]
    v = np.linspace(-0.5, 0.5, h, dtype=np.float32)[:, None]
    f *= (rng.uniform(0.9, 1.05) + gx * u + gy * v)[..., None]
    n_hl = int(rng.integers(0, opt.highlights + 1))
    if n_hl:
        spot = np.zeros((h, w), np.float32)
        for _ in range(n_hl):
            c = (int(rng.integers(0, w)), int(rng.integers(0, h)))
            ax = (int(rng.integers(3, 10)), int(rng.integers(3, 10)))
            cv2.ellipse(spot, c, ax, float(rng.uniform(0, 180)), 0, 360, 1.0, -1)
        spot = cv2.GaussianBlur(spot, (0, 0), 3.0)
        f += (spot * rng.uniform(80, 160))[..., None]
    s = rng.uniform(*opt.blur_sigma)
    f = cv2.GaussianBlur(f, (0, 0), s)
    f += rng.standard_normal(f.shape, dtype=np.float32) * np.float32(rng.uniform(*opt.noise_sigma))
    out = np.clip(f, 0, 255).astype(np.uint8)
    gt = GroundTruth(
        table_to_image=hm0,
        blocks=gt_blocks,
        glove_segments=segs,
        glove_radius=scene.glove_radius if scene.human_q is not None else 0.0,
        robot_q=robot_q,
        arm_distance_m=glove_clearance(segs, scene.glove_radius, capsules),
    )
    return out, gt


def render_empty(
    camera: CameraPose,
    geometry: TableGeometry,
    rng: np.random.Generator,
    options: RenderOptions | None = None,
) -> tuple[np.ndarray, GroundTruth]:
    """The empty table (for calibration)."""
    return render(Scene(), camera, geometry, rng, options)
