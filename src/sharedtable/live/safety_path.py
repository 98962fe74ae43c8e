"""The safety path: the perceived hand-to-robot clearance, every frame, stops and resumes the arm.

It runs on every processed frame, first (before the blocks are read and before any decision),
whatever the decision loop is doing: homing, moving, waiting for the person. The clearance goes
to the project's :class:`~sharedtable.sim.safety.SafetyMonitor` (the simulator's hysteresis:
stop below ``stop_distance_m``, resume above ``resume_distance_m``); on each change of its state
the arm is told to :meth:`~sharedtable.live.arm.LiveArm.stop` or
:meth:`~sharedtable.live.arm.LiveArm.resume`. A frame without a visible glove reads as an
infinite clearance (the person is away). A lost frame is not seen: the arm keeps its last
command until the next frame arrives (the loop's frame-loss counter shows how often).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from sharedtable.live.arm import LiveArm
from sharedtable.sim.safety import SafetyMonitor


@dataclass(frozen=True)
class SafetyEvent:
    """A stop or resume command.

    Attributes:
        kind: ``stop`` or ``resume``.
        frame: the frame whose clearance caused it.
        t_s: [s] the frame's time on the trial clock.
        clearance_m: [m] the perceived clearance in that frame.
        latency_s: [s] wall-clock time from the frame's arrival to the command.
    """

    kind: str
    frame: int
    t_s: float
    clearance_m: float
    latency_s: float

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "frame": self.frame,
            "t_s": round(self.t_s, 4),
            "clearance_m": round(self.clearance_m, 4),
            "latency_ms": round(self.latency_s * 1e3, 3),
        }


@dataclass
class SafetyPath:
    """Clearance -> monitor -> stop/resume (see the module docstring).

    Args:
        monitor: the hysteresis monitor (its counts are the trial's stops and contacts).
        arm: the arm it stops and resumes.
    """

    monitor: SafetyMonitor
    arm: LiveArm
    events: list[SafetyEvent] = field(default_factory=list)

    @property
    def stopped(self) -> bool:
        return self.monitor.stopped

    def update(
        self, clearance_m: float, frame: int, t_s: float, arrived_s: float | None = None
    ) -> SafetyEvent | None:
        """Observe one frame's clearance [m]; command the arm on a change of state.

        Args:
            clearance_m: [m] the perceived clearance (``inf`` without a glove).
            frame: the frame's index.
            t_s: [s] the frame's time on the trial clock.
            arrived_s: [s] ``time.perf_counter()`` when the frame arrived (for the latency).
        """
        was = self.monitor.stopped
        self.monitor.update(clearance_m)
        if self.monitor.stopped == was:
            return None
        if self.monitor.stopped:
            self.arm.stop()
            kind = "stop"
        else:
            self.arm.resume()
            kind = "resume"
        latency = 0.0 if arrived_s is None else time.perf_counter() - arrived_s
        event = SafetyEvent(kind, frame, t_s, float(clearance_m), latency)
        self.events.append(event)
        return event
