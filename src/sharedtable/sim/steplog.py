"""The simulator's per-step log (``simulate --steps``, animations): one entry per control step,
and its packed form (:class:`PackedSteps`), in which a run hands its log to the animation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sharedtable.board import BoardState
from sharedtable.safety import SafetyModel
from sharedtable.sim.motion import ArmMotion


class StepLog:
    """Per control step: the turn (from 1), the time at the step's end [s], joint angles [rad],
    phases, held blocks, clearance [m], the safety model's command (stopped, the speed scale
    in [0, 1], the stops so far) and the board."""

    def __init__(self) -> None:
        self.entries: list[dict] = []

    def record(
        self,
        turn: int,
        time_s: float,
        rob: ArmMotion,
        hum: ArmMotion,
        clearance_m: float,
        monitor: SafetyModel,
        state: BoardState,
        scale: float | None = None,
    ) -> None:
        self.entries.append(
            {
                "turn": turn,
                "t": time_s,
                "q_robot": rob.q,
                "q_human": hum.q,
                "robot_phase": rob.phase.value,
                "human_phase": hum.phase.value,
                "robot_holds": rob.held_block,
                "human_holds": hum.held_block,
                "clearance_m": clearance_m,
                "stopped": monitor.stopped,
                "speed_scale": monitor.tally.scale if scale is None else scale,
                "stops": monitor.stops,
                "state": state,
            }
        )


_FLOATS = ("t", "clearance_m", "speed_scale")  # one float64 array each
_INTS = ("turn", "stops")  # one int64 array each
_ANGLES = ("q_robot", "q_human")  # [rad] one (n, 2) float64 array each
_CODED = ("robot_phase", "human_phase", "robot_holds", "human_holds", "state")  # few values


@dataclass(frozen=True)
class PackedSteps:
    """A step log (:attr:`StepLog.entries`) as numpy arrays, to send between processes: the
    numbers as arrays, and each key with few distinct values (phases, held blocks, board
    states) as a table of its values and one index per step. :meth:`entries` gives back
    entries equal to the log's (the same keys, types and values).

    Attributes:
        arrays: per key, one array with a row per step (``key`` or, for a coded key, its
            indices into ``values[key]``).
        values: per coded key, its distinct values in order of appearance.
    """

    arrays: dict[str, np.ndarray]
    values: dict[str, tuple]

    @classmethod
    def pack(cls, entries: list[dict]) -> PackedSteps:
        """The packed form of a step log's entries."""
        arrays: dict[str, np.ndarray] = {}
        for k in _FLOATS:
            arrays[k] = np.array([e[k] for e in entries], dtype=np.float64)
        for k in _INTS:
            arrays[k] = np.array([e[k] for e in entries], dtype=np.int64)
        arrays["stopped"] = np.array([e["stopped"] for e in entries], dtype=bool)
        for k in _ANGLES:
            arrays[k] = np.array([e[k] for e in entries], dtype=np.float64).reshape(-1, 2)
        values = {}
        for k in _CODED:
            codes: dict = {}
            arrays[k] = np.array([codes.setdefault(e[k], len(codes)) for e in entries], np.int32)
            values[k] = tuple(codes)
        return cls(arrays, values)

    def __len__(self) -> int:
        return len(self.arrays["t"])

    def entries(self) -> list[dict]:
        """The step log's entries (as :meth:`StepLog.record` made them)."""
        a = self.arrays
        cols: dict[str, list] = {k: a[k].tolist() for k in (*_FLOATS, *_INTS, "stopped")}
        for k in _ANGLES:
            cols[k] = [tuple(q) for q in a[k].tolist()]
        for k in _CODED:
            table = self.values[k]
            cols[k] = [table[i] for i in a[k].tolist()]
        rows = zip(*(cols[k] for k in _ENTRY_KEYS), strict=True)
        return [dict(zip(_ENTRY_KEYS, row, strict=True)) for row in rows]


# The keys in the order of StepLog.record's entries.
_ENTRY_KEYS = ("turn", "t", "q_robot", "q_human", "robot_phase", "human_phase",
               "robot_holds", "human_holds", "clearance_m", "stopped", "speed_scale", "stops",
               "state")  # fmt: skip
