"""The safety monitor: stop the robot when the human comes too close, with hysteresis.

A pure state machine on one number, the clearance [m] between the two arms (surface to
surface). It is used as a step hook by the simulator and, unchanged, by the perception
pipeline on the measured hand-to-robot distance.

* ``RUNNING`` -> ``STOPPED`` when clearance < ``stop_distance``: one safety stop is counted;
* ``STOPPED`` -> ``RUNNING`` only when clearance > ``resume_distance`` (>= stop distance);
* clearance <= 0 is contact: counted as one collision per contact episode.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass


class SafetyState(enum.StrEnum):
    RUNNING = "running"
    STOPPED = "stopped"


@dataclass
class SafetyMonitor:
    """Stop/resume hysteresis on the arm-to-arm clearance.

    Args:
        stop_distance: [m] halt the robot below this clearance.
        resume_distance: [m] let it go again only above this clearance.
    """

    stop_distance: float
    resume_distance: float
    state: SafetyState = SafetyState.RUNNING
    stops: int = 0
    collisions: int = 0
    min_clearance: float = float("inf")
    _in_contact: bool = False

    def __post_init__(self) -> None:
        if not 0 <= self.stop_distance <= self.resume_distance:
            raise ValueError("need 0 <= stop_distance <= resume_distance")

    @property
    def stopped(self) -> bool:
        """True while the robot must not move."""
        return self.state is SafetyState.STOPPED

    def update(self, clearance: float) -> SafetyState:
        """Observe one clearance [m]; returns the new state (and counts stops and contacts)."""
        self.min_clearance = min(self.min_clearance, clearance)
        contact = clearance <= 0.0
        if contact and not self._in_contact:
            self.collisions += 1
        self._in_contact = contact
        if self.state is SafetyState.RUNNING and clearance < self.stop_distance:
            self.state = SafetyState.STOPPED
            self.stops += 1
        elif self.state is SafetyState.STOPPED and clearance > self.resume_distance:
            self.state = SafetyState.RUNNING
        return self.state

    def quiet_band(self) -> tuple[float, float]:
        """The open interval of clearances [m] for which :meth:`update` changes nothing but
        :attr:`min_clearance` (no stop, no resume, no contact begins or ends)."""
        if self._in_contact:
            return (-math.inf, 0.0) if self.stopped else (0.0, 0.0)
        if self.stopped:
            return (0.0, self.resume_distance)
        return (self.stop_distance, math.inf)

    def update_quiet(self, min_clearance: float) -> None:
        """Observe a run of clearances, all inside :meth:`quiet_band`, whose minimum [m] is
        ``min_clearance``: the same as :meth:`update` on each of them."""
        self.min_clearance = min(self.min_clearance, min_clearance)

    def reset(self) -> None:
        """Back to running with zero counts."""
        self.state = SafetyState.RUNNING
        self.stops = 0
        self.collisions = 0
        self.min_clearance = float("inf")
        self._in_contact = False
