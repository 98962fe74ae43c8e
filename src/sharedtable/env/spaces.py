"""The discrete action table and the observation encoding of the environments.

Action index layout (per agent, fixed per layout; see ``docs/env.md``)::

    0                                   idle
    1 .. n_own                          task move: own block k (layout order) -> its destination
    1 + n_own + j * (rows*cols) + cell  supportive move: other agent's block j (layout order)
                                        -> grid cell ``cell = row * cols + col`` (row-major)

The supportive part is present only for agents listed in ``supportive_agents``. The paper's
supportive robot policy (move a human block to its supportive target cell) and the closest-first
human are both expressible; every index maps to exactly one :class:`~sharedtable.actions.Action`
of the core, and the action mask is exactly :func:`~sharedtable.actions.is_feasible`.

Board channels of ``observation`` (float32, shape ``(4, rows, cols)``, values 0/1)::

    0  a robot block stands on the cell (placed or not)
    1  an unplaced human block stands on the cell
    2  the cell is the destination of an unplaced robot block
    3  an unplaced block of the observing agent stands on the cell

:class:`BoardMirror` keeps numpy copies of the board (block locations, occupancy, board tensors
and action masks of both agents) and updates them incrementally when a block moves, so a step
costs O(1) array writes instead of a loop over all cells.
"""

from __future__ import annotations

import numpy as np

from sharedtable.actions import IDLE, Action
from sharedtable.board import BoardState, Cell, Location, Owner, Slot
from sharedtable.errors import SharedTableError

AGENTS: tuple[str, str] = ("robot", "human")
N_CHANNELS = 4
CH_ROBOT, CH_HUMAN, CH_ROBOT_DEST, CH_OWN = range(N_CHANNELS)
STATUS_FIELDS = ("own_blocks_left", "other_blocks_left", "turn_fraction")


class ActionTable:
    """The fixed discrete action space of one agent on one layout.

    Args:
        state: the layout's initial state (fixes the block order and the grid size).
        owner: the agent.
        supportive: include the supportive moves (other agent's blocks to any grid cell).
    """

    def __init__(self, state: BoardState, owner: Owner, supportive: bool = True) -> None:
        self.state = state
        self.owner = owner
        self.supportive = supportive
        blocks = state.blocks
        self.own: tuple[int, ...] = tuple(i for i, b in enumerate(blocks) if b.owner is owner)
        other = tuple(i for i, b in enumerate(blocks) if b.owner is not owner)
        self.other: tuple[int, ...] = other if supportive else ()
        self.n_cells = state.rows * state.cols
        self.cells: tuple[Cell, ...] = tuple(
            Cell(*divmod(k, state.cols)) for k in range(self.n_cells)
        )
        self.support_offset = 1 + len(self.own)
        self.n = self.support_offset + len(self.other) * self.n_cells
        self._task_index = {blocks[i].id: 1 + k for k, i in enumerate(self.own)}
        self._other_pos = {blocks[i].id: j for j, i in enumerate(self.other)}
        # index -> (kind, block index, target) for every non-idle index
        self._kinds: list[str] = ["idle"]
        self._blocks: list[int] = [-1]
        self._targets: list[Location | None] = [None]
        for i in self.own:
            self._kinds.append("task")
            self._blocks.append(i)
            self._targets.append(blocks[i].destination)
        for i in self.other:
            self._kinds.extend(["supportive"] * self.n_cells)
            self._blocks.extend([i] * self.n_cells)
            self._targets.extend(self.cells)
        self._ids = [b.id for b in blocks]

    def decode(self, index: int) -> tuple[str, int, Location | None]:
        """``(kind, block index in layout order, target)`` of an index (target None for idle).

        Raises:
            SharedTableError: the index is outside ``0..n-1``.
        """
        if not 0 <= index < self.n:
            raise SharedTableError(
                f"action index {index} out of range 0..{self.n - 1} for the {self.owner.value}"
            )
        return self._kinds[index], self._blocks[index], self._targets[index]

    def action(self, index: int, locations: list[Location]) -> Action:
        """The core :class:`Action` of a valid ``index`` given the blocks' current locations."""
        if index == 0:
            return IDLE
        b = self._blocks[index]
        return Action(self._kinds[index], self._ids[b], locations[b], self._targets[index])  # type: ignore[arg-type]

    def index(self, action: Action) -> int:
        """The index of a core action (inverse of :meth:`action`).

        Raises:
            SharedTableError: the action is not in this agent's table.
        """
        if action.is_idle:
            return 0
        if action.kind == "task" and action.block in self._task_index:
            return self._task_index[action.block]
        j = self._other_pos.get(action.block)  # type: ignore[arg-type]
        tgt = action.target
        if action.kind != "task" and j is not None and isinstance(tgt, Cell):
            if self.state.in_grid(tgt):
                return self.support_offset + j * self.n_cells + tgt.row * self.state.cols + tgt.col
        raise SharedTableError(f"action '{action}' is not in the {self.owner.value}'s action table")

    def describe(self, index: int) -> str:
        """A readable name of an index, e.g. ``task R1->G2`` or ``supportive H2->D4``."""
        kind, b, target = self.decode(index)
        return "idle" if kind == "idle" else f"{kind} {self._ids[b]}->{target}"


class BoardMirror:
    """Numpy mirror of a :class:`BoardState`: locations, board tensors and masks, O(1) updates.

    Args:
        state: the initial state.
        tables: the action table of each agent.
    """

    def __init__(self, state: BoardState, tables: dict[Owner, ActionTable]) -> None:
        self.rows, self.cols = state.rows, state.cols
        self.n_cells = n = state.rows * state.cols
        self.tables = tables
        blocks = state.blocks
        self.n_blocks = len(blocks)
        self.owner = [b.owner for b in blocks]
        self.is_robot = [b.owner is Owner.ROBOT for b in blocks]
        self.dests: list[Location] = [b.destination for b in blocks]
        self.dest = [self._cell_index(d) for d in self.dests]  # n_cells for a slot
        # task entries keyed by their destination cell: (owner, mask index, block)
        self._dest_task: dict[int, list[tuple[Owner, int, int]]] = {}
        for owner, table in tables.items():
            for k, i in enumerate(table.own):
                if self.dest[i] < n:
                    self._dest_task.setdefault(self.dest[i], []).append((owner, 1 + k, i))
        self._other_pos = {o: {i: j for j, i in enumerate(t.other)} for o, t in tables.items()}
        self._own_pos = {o: {i: k for k, i in enumerate(t.own)} for o, t in tables.items()}
        self.n_total = {o: sum(1 for b in blocks if b.owner is o) for o in Owner}
        self.reset(state)

    def _cell_index(self, loc: Location) -> int:
        return loc.row * self.cols + loc.col if isinstance(loc, Cell) else self.n_cells

    # ------------------------------------------------------------------ reset
    def reset(self, state: BoardState) -> None:
        """Rebuild every array from ``state`` (full recompute)."""
        n = self.n_cells
        self.locations: list[Location] = [b.location for b in state.blocks]
        self.loc = [self._cell_index(b.location) for b in state.blocks]
        self.placed = [b.placed for b in state.blocks]
        self.left = {
            o: sum(1 for i, p in enumerate(self.placed) if not p and self.owner[i] is o)
            for o in Owner
        }
        self.occupant = [-1] * (n + 1)  # index n_cells: the "in a slot" sink
        for i, c in enumerate(self.loc):
            if c < n:
                self.occupant[c] = i
        self._blocks = np.empty((self.n_blocks, 3), dtype=np.int8)
        for i in range(self.n_blocks):
            self._set_block_row(i)
        self._unplaced_other = {
            o: np.array([not self.placed[i] for i in t.other], dtype=np.int8)
            for o, t in self.tables.items()
        }
        self.boards = {o: self.full_board(o) for o in self.tables}
        shape = (N_CHANNELS, self.rows, self.cols)  # the same memory, as observed
        self._board_views = {o: b.reshape(shape) for o, b in self.boards.items()}
        self.masks = {o: self.full_mask(o) for o in self.tables}
        # per agent, what :meth:`move` updates: (owner, board, mask, support offset, number
        # of the other's blocks, their positions, the own blocks' positions, unplaced flags)
        self._sides = [
            (
                o,
                self.boards[o],
                self.masks[o],
                t.support_offset,
                len(t.other),
                self._other_pos[o],
                self._own_pos[o],
                self._unplaced_other[o],
            )
            for o, t in self.tables.items()
        ]

    def _set_block_row(self, i: int) -> None:
        loc = self.locations[i]
        if isinstance(loc, Slot):
            self._blocks[i] = (-1, loc.number - 1, 1)
        else:
            self._blocks[i] = (loc.row, loc.col, self.placed[i])

    def full_board(self, owner: Owner) -> np.ndarray:
        """The ``(4, n_cells)`` board of ``owner`` recomputed from scratch."""
        n = self.n_cells
        board = np.zeros((N_CHANNELS, n), dtype=np.float32)
        for i, c in enumerate(self.loc):
            if c >= n:
                continue
            if self.is_robot[i]:
                board[CH_ROBOT, c] = 1.0
            elif not self.placed[i]:
                board[CH_HUMAN, c] = 1.0
            if self.owner[i] is owner and not self.placed[i]:
                board[CH_OWN, c] = 1.0
        for i, d in enumerate(self.dest):
            if d < n and not self.placed[i]:
                board[CH_ROBOT_DEST, d] = 1.0
        return board

    def full_mask(self, owner: Owner) -> np.ndarray:
        """The action mask of ``owner`` recomputed from scratch (reference for the O(1) path)."""
        n = self.n_cells
        t = self.tables[owner]
        mask = np.zeros(t.n, dtype=np.int8)
        mask[0] = 1
        empty = np.array([o < 0 for o in self.occupant[:n]], dtype=np.int8)
        for k, i in enumerate(t.own):
            if not self.placed[i] and (self.dest[i] >= n or self.occupant[self.dest[i]] < 0):
                mask[1 + k] = 1
        rel = mask[t.support_offset :].reshape(len(t.other), n)
        for j, i in enumerate(t.other):
            if not self.placed[i]:
                rel[j] = empty
        return mask

    # ----------------------------------------------------------------- update
    def move(self, i: int, to: Location) -> None:
        """Block ``i`` (layout order) moved to ``to``: update every array in O(1)."""
        n = self.n_cells
        src, dst = self.loc[i], self._cell_index(to)
        placed = to == self.dests[i]
        if placed and not self.placed[i]:
            self.left[self.owner[i]] -= 1
        self.locations[i] = to
        self.loc[i] = dst
        self.placed[i] = placed
        self._set_block_row(i)
        if src < n:
            self.occupant[src] = -1
        if dst < n:
            self.occupant[dst] = i
        is_robot = self.is_robot[i]
        ch = CH_ROBOT if is_robot else CH_HUMAN
        mover = self.owner[i]
        dest = self.dest[i]
        for owner, board, mask, off, n_other, other_pos, own_pos, unplaced in self._sides:
            if src < n:
                board[ch, src] = 0.0
                board[CH_OWN, src] = 0.0
            if dst < n and (is_robot or not placed):
                board[ch, dst] = 1.0
            if dst < n and mover is owner and not placed:
                board[CH_OWN, dst] = 1.0
            if placed and dest < n:
                board[CH_ROBOT_DEST, dest] = 0.0
            j = other_pos.get(i, -1)
            if j >= 0 and placed:
                unplaced[j] = 0
                mask[off + j * n : off + (j + 1) * n] = 0
            if n_other:
                if src < n:
                    mask[off + src : off + n_other * n : n] = unplaced
                if dst < n:
                    mask[off + dst : off + n_other * n : n] = 0
            if placed and mover is owner:
                mask[1 + own_pos[i]] = 0
        # task entries whose destination cell changed occupancy
        for cell in (src, dst):
            for owner, k, b in self._dest_task.get(cell, ()):
                self.masks[owner][k] = int(not self.placed[b] and self.occupant[cell] < 0)

    # ---------------------------------------------------------------- queries
    def board(self, owner: Owner) -> np.ndarray:
        """A fresh ``(4, rows, cols)`` float32 board tensor for ``owner``."""
        return self._board_views[owner].copy()

    def mask(self, owner: Owner) -> np.ndarray:
        """A fresh int8 action mask for ``owner``."""
        return self.masks[owner].copy()

    def blocks_array(self) -> np.ndarray:
        """``(n_blocks, 3)`` int8 ``(row, col, placed)``; in slot ``Sk``: ``(-1, k-1, 1)``."""
        return self._blocks.copy()

    def global_state(self, turn_fraction: float) -> np.ndarray:
        """The whole game for a centralised critic (:func:`state_space`): the board from the
        robot's side, the blocks, the blocks left to each agent and the turn fraction."""
        status = [self.left[Owner.ROBOT], self.left[Owner.HUMAN], min(turn_fraction, 1.0)]
        return np.concatenate(
            [
                self.boards[Owner.ROBOT].ravel(),
                self._blocks.ravel().astype(np.float32),
                np.array(status, np.float32),
            ]
        ).astype(np.float32)


def slot_bound(state: BoardState) -> int:
    """Upper bound of the entries of :meth:`BoardMirror.blocks_array`."""
    slots = [b.destination.number for b in state.blocks if isinstance(b.destination, Slot)]
    return max([state.rows, state.cols, *slots])


def state_space(state: BoardState):
    """The PettingZoo global ``state_space``: a flat float32 ``Box`` of the robot-perspective
    board planes, every block's ``(row, col, placed)`` and ``(robot left, human left, turn
    fraction)`` (see :meth:`BoardMirror.global_state`)."""
    from gymnasium import spaces

    n_blocks = len(state.blocks)
    n_board = N_CHANNELS * state.rows * state.cols
    lo = np.concatenate([np.zeros(n_board), np.full(3 * n_blocks, -1.0), np.zeros(3)])
    hi_blocks = float(slot_bound(state))
    hi = np.concatenate(
        [np.ones(n_board), np.full(3 * n_blocks, hi_blocks), [n_blocks, n_blocks, 1.0]]
    )
    return spaces.Box(lo.astype(np.float32), hi.astype(np.float32), dtype=np.float32)


def observation_space(state: BoardState, table: ActionTable):
    """The gymnasium ``Dict`` observation space of one agent (imports gymnasium)."""
    from gymnasium import spaces

    n_blocks = len(state.blocks)
    hi = float(max(n_blocks, 1))
    return spaces.Dict(
        {
            "observation": spaces.Box(0.0, 1.0, (N_CHANNELS, state.rows, state.cols), np.float32),
            "blocks": spaces.Box(-1, slot_bound(state), (n_blocks, 3), np.int8),
            "status": spaces.Box(
                np.zeros(3, np.float32), np.array([hi, hi, 1.0], np.float32), (3,), np.float32
            ),
            "action_mask": spaces.Box(0, 1, (table.n,), np.int8),
        }
    )
