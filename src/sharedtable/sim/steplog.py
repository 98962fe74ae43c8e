"""The simulator's per-step log (``simulate --steps``, animations): one entry per control step."""

from __future__ import annotations

from sharedtable.board import BoardState
from sharedtable.sim.motion import ArmMotion
from sharedtable.sim.safety import SafetyMonitor


class StepLog:
    """Joint angles, phases, held blocks, clearance and safety state after every step."""

    def __init__(self) -> None:
        self.entries: list[dict] = []

    def record(
        self,
        time_s: float,
        rob: ArmMotion,
        hum: ArmMotion,
        clearance_m: float,
        monitor: SafetyMonitor,
        state: BoardState,
    ) -> None:
        self.entries.append(
            {
                "t": time_s,
                "q_robot": rob.q,
                "q_human": hum.q,
                "robot_phase": rob.phase.value,
                "human_phase": hum.phase.value,
                "robot_holds": rob.held_block,
                "human_holds": hum.held_block,
                "clearance_m": clearance_m,
                "stopped": monitor.stopped,
                "stops": monitor.stops,
                "state": state,
            }
        )
