"""What one camera frame shows the live loop: the glove's clearance and each cell's and slot's
contents, with what is hidden marked as hidden.

The live loop reads a frame in two passes over one HSV top view (:class:`TableObserver`):

1. :meth:`TableObserver.clearance`: the glove's surface distance to the robot's capsules
   (:func:`sharedtable.perception.arm.observe_arm`), which the safety path needs first;
2. :meth:`TableObserver.view`: the blocks (:func:`~sharedtable.perception.detection.
   detect_blocks_in_view`) reduced to one code per cell and per slot (:class:`Seen`).

A cell is ``ROBOT``/``HUMAN`` when a confident detection of that colour lies in it (its
confidence >= ``DetectorConfig.confident``: most of the block is visible), ``EMPTY`` when
nothing is detected there *and* nothing covers it, else ``HIDDEN``: a partly visible block, two
colours in one cell, more than ``glove_cover`` of the cell under the glove's colour, or the
robot's capsules (known from the backend, not from the image) overlapping the cell. Slots are
read the same way (blocks beside the grid, within ``slot_radius_cells`` of a slot's centre).
Block identities are not tracked here: the board filter (:mod:`sharedtable.live.board_filter`)
keeps them, from the rules of the game.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from sharedtable.board import Cell, Owner, Slot
from sharedtable.errors import SharedTableError
from sharedtable.geometry import TableGeometry, segment_distance
from sharedtable.perception.arm import ArmObservation, RobotCapsules, observe_arm
from sharedtable.perception.calibration import Calibration
from sharedtable.perception.detection import DetectorConfig, TopView, clean_mask


class Seen(enum.IntEnum):
    """One cell's or slot's contents in one frame."""

    EMPTY = 0
    ROBOT = 1
    HUMAN = 2
    HIDDEN = 3

    @classmethod
    def of(cls, owner: Owner) -> Seen:
        return cls.ROBOT if owner is Owner.ROBOT else cls.HUMAN

    @property
    def owner(self) -> Owner | None:
        return {Seen.ROBOT: Owner.ROBOT, Seen.HUMAN: Owner.HUMAN}.get(self)


@dataclass(frozen=True)
class TableView:
    """One frame's reading of the table.

    Attributes:
        cells: (rows, cols) :class:`Seen` codes (int8), row 0 = row A.
        slots: (n_slots,) :class:`Seen` codes of slots S1..Sn.
        arm: the glove and its clearance to the robot [m].
    """

    cells: np.ndarray
    slots: np.ndarray
    arm: ArmObservation

    def cell(self, cell: Cell) -> Seen:
        return Seen(int(self.cells[cell.row, cell.col]))

    def slot(self, slot: Slot) -> Seen:
        return Seen(int(self.slots[slot.number - 1]))

    def to_dict(self) -> dict:
        """Compact JSON form: occupied and hidden cells and slots by name."""

        def names(codes: np.ndarray, label) -> dict[str, list[str]]:
            out: dict[str, list[str]] = {}
            for idx in zip(*np.nonzero(codes != Seen.EMPTY), strict=True):
                out.setdefault(Seen(int(codes[idx])).name.lower(), []).append(label(*idx))
            return out

        d = self.arm.distance_m
        return {
            "clearance_m": None if not math.isfinite(d) else round(d, 4),
            "cells": names(self.cells, lambda r, c: str(Cell(int(r), int(c)))),
            "slots": names(self.slots[None, :], lambda _, i: str(Slot(int(i) + 1))),
        }


class TableObserver:
    """Frames -> glove clearance and :class:`TableView` (stateless between frames).

    Args:
        calibration: the image-to-table calibration (checked against ``geometry``).
        geometry: the table.
        config: detector parameters (colours, confidence threshold).
        glove_cover: fraction of a cell's area under the glove's colour above which the cell
            counts as hidden.
        slot_radius_cells: an off-grid detection within this many cells of a slot's centre is
            read as standing in that slot.
    """

    def __init__(
        self,
        calibration: Calibration,
        geometry: TableGeometry,
        config: DetectorConfig | None = None,
        glove_cover: float = 0.05,
        slot_radius_cells: float = 0.45,
    ) -> None:
        calibration.check_grid(geometry)
        self.calibration = calibration
        self.geometry = geometry
        self.config = config or DetectorConfig()
        self.topview = TopView(geometry, calibration, self.config)
        self.glove_cover = glove_cover
        self.slot_radius_m = slot_radius_cells * geometry.cell_size
        g = geometry
        self.cells = [Cell(r, c) for r in range(g.rows) for c in range(g.cols)]
        self.n_slots = len(g.slot_columns)
        self.slot_xy = np.array([g.location_xy(Slot(i + 1)) for i in range(self.n_slots)])
        self.cell_xy = np.array([g.cell_xy(c) for c in self.cells])
        # Pixel rectangles of the cells and slots in the top view (for the glove's coverage).
        rects = [self.topview.cell_rect(c) for c in self.cells]
        half = g.cell_size / 2 * self.topview.ppm
        for xy in self.slot_xy:
            u = (xy[0] - self.topview.x_min) * self.topview.ppm
            v = (self.topview.y_max - xy[1]) * self.topview.ppm
            rects.append(tuple(int(round(x)) for x in (u - half, v - half, u + half, v + half)))
        w, h = self.topview.size
        r = np.clip(np.array(rects), 0, [w, h, w, h])
        self._rects = r
        self._rect_area = np.maximum((r[:, 2] - r[:, 0]) * (r[:, 3] - r[:, 1]), 1)
        # A cell is covered by a robot capsule when the capsule comes within half its diagonal.
        self._reach_m = g.cell_size / math.sqrt(2.0)

    # ------------------------------------------------------------------ per frame
    def prepare(self, image: np.ndarray) -> np.ndarray:
        """The HSV top view of a BGR frame (checked against the calibration's size)."""
        import cv2

        if not isinstance(image, np.ndarray) or image.ndim != 3 or image.shape[2] != 3:
            raise SharedTableError("expected a colour (BGR) frame")
        w, h = self.calibration.image_size
        if image.shape[1] != w or image.shape[0] != h:
            raise SharedTableError(
                f"frame is {image.shape[1]}x{image.shape[0]} px, the calibration was made "
                f"for {w}x{h} px"
            )
        return cv2.cvtColor(self.topview.warp(image), cv2.COLOR_BGR2HSV)

    def clearance(self, hsv: np.ndarray, robot: RobotCapsules) -> ArmObservation:
        """The glove's outline and its surface distance [m] to the robot's capsules."""
        return observe_arm(hsv, self.topview, self.config, robot)

    def view(self, hsv: np.ndarray, robot: RobotCapsules, arm: ArmObservation) -> TableView:
        """Each cell's and slot's :class:`Seen` code in this frame."""
        import cv2

        from sharedtable.perception.colors import color_mask
        from sharedtable.perception.detection import detect_blocks_in_view

        g = self.geometry
        n_cells = len(self.cells)
        codes = np.full(n_cells + self.n_slots, Seen.EMPTY, np.int8)
        hidden = np.zeros(n_cells + self.n_slots, bool)
        if arm.visible:
            glove = clean_mask(color_mask(hsv, self.config.colors.glove))
            integral = cv2.integral(glove // 255)
            covered = _rect_sums(integral, self._rects) / self._rect_area
            hidden |= covered > self.glove_cover
        segs, radii = robot
        if len(segs):
            pts = np.vstack([self.cell_xy, self.slot_xy])[:, None, :]
            d = segment_distance(pts, pts, segs[None, :, 0], segs[None, :, 1]) - radii[None]
            hidden |= d.min(axis=1) < self._reach_m
        for det in detect_blocks_in_view(hsv, self.topview, self.config):
            if det.cell is not None:
                i = det.cell.row * g.cols + det.cell.col
            else:
                dist = np.hypot(*(self.slot_xy - np.asarray(det.xy)).T)
                if not len(dist) or dist.min() > self.slot_radius_m:
                    continue
                i = n_cells + int(np.argmin(dist))
            seen = Seen.of(det.owner)
            if det.confidence < self.config.confident or codes[i] not in (Seen.EMPTY, seen):
                codes[i] = Seen.HIDDEN  # partly visible, or two colours in one place
            else:
                codes[i] = seen
        # Nothing detected in a covered place: its contents are unknown, not empty.
        codes[(codes == Seen.EMPTY) & hidden] = Seen.HIDDEN
        return TableView(codes[:n_cells].reshape(g.rows, g.cols), codes[n_cells:], arm)


def _rect_sums(integral: np.ndarray, rects: np.ndarray) -> np.ndarray:
    """Sums of the mask over rectangles ``(u0, v0, u1, v1)`` (exclusive ends)."""
    u0, v0, u1, v1 = rects.T
    return integral[v1, u1] - integral[v0, u1] - integral[v1, u0] + integral[v0, u0]
