"""Actions and the paper's action sets ``A^TO(s)`` and ``A^S(s)`` (Sec. IV-A).

An action moves one block to a location (``Action``), or does nothing (``IDLE``).

``A^TO(s)``
    one action per robot block not on its destination: move it to its destination.
``A^S(s)``
    one action per human block that stands on the grid: move it to the *supportive target*
    given by :func:`supportive_target` (blocks with no such target have no supportive action).

The supportive target ("the closest empty cell to it, which is also nearer to the human"):

1. *Nearer to the human* means a strictly lower row (row A is the human's edge) whose centre is
   also closer to the human arm's base (Euclidean, metres) than the block's cell, and not below
   ``min_row`` (default row B: the robot does not put its hand into row A, next to the human's
   body; see ``docs/layouts.md``).
2. ``rank="closest"`` (the paper's text): the closest such empty cell. ``rank="fewest-conflicts"``
   (this project's default): among those empty cells, prefer the ones where the block conflicts
   with none of the ``robot_blocks`` (the robot blocks still to be moved), so that the move
   removes the conflict it targets wherever some empty cell can; else the fewest such conflicts;
   then the closest.
3. *Closest* is the Euclidean distance in cells from the block's cell; ties go to the lower row,
   then to the lower column.

Which human blocks may be moved: the paper defines a supportive action "for a human block that
is closer to the robot" (:func:`on_robot_side`: nearer the robot arm's base than the human's);
``only_robot_side=False`` (this project's default) lets the robot move any human block on the
grid.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from sharedtable.board import Block, BoardState, Cell, Location, Owner, parse_location
from sharedtable.conflicts import ConflictModel
from sharedtable.errors import SharedTableError

Kind = Literal["task", "supportive", "idle"]
TargetRank = Literal["closest", "fewest-conflicts"]


@dataclass(frozen=True, slots=True)
class Action:
    """Move block ``block`` from ``source`` to ``target``; ``kind`` says why."""

    kind: Kind
    block: str | None = None
    source: Location | None = None
    target: Location | None = None

    @property
    def is_idle(self) -> bool:
        return self.kind == "idle"

    def to_dict(self) -> dict:
        if self.is_idle:
            return {"kind": "idle"}
        return {
            "kind": self.kind,
            "block": self.block,
            "from": str(self.source),
            "to": str(self.target),
        }

    @classmethod
    def from_dict(cls, data: dict) -> Action:
        if data["kind"] == "idle":
            return IDLE
        return cls(
            data["kind"],
            str(data["block"]),
            parse_location(data["from"]),
            parse_location(data["to"]),
        )

    def __str__(self) -> str:
        return "idle" if self.is_idle else f"{self.kind} {self.block}: {self.source}->{self.target}"


IDLE = Action("idle")


def task_action(block: Block) -> Action:
    """The task-oriented action for a block: to its destination."""
    return Action("task", block.id, block.location, block.destination)


def task_actions(state: BoardState, owner: Owner = Owner.ROBOT) -> list[Action]:
    """``A^TO(s)`` for ``owner``: each unplaced block of the owner to its destination."""
    return [task_action(b) for b in state.unplaced(owner)]


def on_robot_side(block: Block, geometry) -> bool:
    """Is the block's cell nearer the robot arm's base than the human's (the paper's "closer
    to the robot")? Blocks off the grid are not."""
    if block.cell is None:
        return False
    xy = geometry.cell_xy(block.cell)
    d_robot = float(np.hypot(*(xy - np.array(geometry.arm(Owner.ROBOT).base_xy))))
    d_human = float(np.hypot(*(xy - np.array(geometry.arm(Owner.HUMAN).base_xy))))
    return d_robot < d_human


def supportive_target(
    state: BoardState,
    block: Block,
    model: ConflictModel,
    robot_blocks: list[Block] | None = None,
    min_row: int = 1,
    rank: TargetRank = "fewest-conflicts",
) -> Cell | None:
    """The supportive target cell of a human block (see the module docstring), or None."""
    cell = block.cell
    if cell is None:
        return None
    if robot_blocks is None:
        robot_blocks = list(state.unplaced(Owner.ROBOT))
    occupied = state.occupied_cells()
    geometry = model.geometry
    base = np.array(geometry.arm(Owner.HUMAN).base_xy)
    reach_now = float(np.hypot(*(geometry.cell_xy(cell) - base)))
    best: tuple | None = None
    best_cell: Cell | None = None
    for r in range(min_row, cell.row):
        for c in range(state.cols):
            cand = Cell(r, c)
            if cand in occupied or float(np.hypot(*(geometry.cell_xy(cand) - base))) >= reach_now:
                continue
            n_conf = 0
            if rank == "fewest-conflicts":
                n_conf = sum(
                    1
                    for rb in robot_blocks
                    if model.action_conflict(rb.location, rb.destination, cand)
                )
            key = (n_conf, (r - cell.row) ** 2 + (c - cell.col) ** 2, r, c)
            if best is None or key < best:
                best, best_cell = key, cand
    return best_cell


def supportive_actions(
    state: BoardState,
    model: ConflictModel,
    min_row: int = 1,
    rank: TargetRank = "fewest-conflicts",
    only_robot_side: bool = False,
) -> list[Action]:
    """``A^S(s)``: one supportive action per human block on the grid that has a target (with
    ``only_robot_side``, only for the blocks :func:`on_robot_side`)."""
    robot_blocks = list(state.unplaced(Owner.ROBOT))
    out = []
    for b in state.unplaced(Owner.HUMAN):
        if only_robot_side and not on_robot_side(b, model.geometry):
            continue
        tgt = supportive_target(state, b, model, robot_blocks, min_row, rank)
        if tgt is not None:
            out.append(Action("supportive", b.id, b.location, tgt))
    return out


def is_feasible(state: BoardState, action: Action, owner: Owner) -> bool:
    """Can ``owner`` execute ``action`` on ``state`` now?

    Idle always can. A move needs the block to stand where the action says (so a stale action,
    whose block was taken or moved meanwhile, is infeasible), the block not to be on its
    destination already, and the target to be free: an empty grid cell, or the block's own
    destination. Task actions are for the owner's own blocks.
    """
    if action.is_idle:
        return True
    try:
        b = state.block(action.block)
    except SharedTableError:  # no such block
        return False
    if b.location != action.source or b.placed or action.target == action.source:
        return False
    if action.kind == "task" and (b.owner is not owner or action.target != b.destination):
        return False
    tgt = action.target
    if isinstance(tgt, Cell):
        return state.in_grid(tgt) and state.occupant(tgt) is None
    return tgt == b.destination


def apply(state: BoardState, action: Action) -> BoardState:
    """The state after ``action`` (assumed feasible)."""
    if action.is_idle:
        return state
    return state.moved(action.block, action.target)
