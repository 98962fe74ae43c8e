"""``stop``: the paper's safety rule, stop below a clearance and resume above another.

A state machine on one number, the clearance [m] between the two arms (surface to surface),
used unchanged by the simulator and the live rig (the perceived hand-to-robot clearance):

* ``RUNNING`` -> ``STOPPED`` when clearance < ``stop_distance``: one safety stop is counted;
* ``STOPPED`` -> ``RUNNING`` only when clearance > ``resume_distance`` (>= stop distance);
* clearance <= 0 is contact: counted as one collision per contact episode.

Its command is 1 (running) or 0 (stopped); the separation it requires of a running robot is
the stop distance, so its margin is the clearance minus the stop distance while running.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import ClassVar

from sharedtable.safety.base import STILL_ARMS, SafetyContext, SafetyTally, Speeds, TallyCounts


class SafetyState(enum.StrEnum):
    RUNNING = "running"
    STOPPED = "stopped"


@dataclass
class StopModel(TallyCounts):
    """Stop/resume hysteresis on the arm-to-arm clearance.

    Args:
        stop_distance: [m] halt the robot below this clearance.
        resume_distance: [m] let it go again only above this clearance.
        control_step_s: [s] the observation period (unused: this model never slows).
    """

    name: ClassVar[str] = "stop"
    needs_speeds: ClassVar[bool] = False

    stop_distance: float
    resume_distance: float
    control_step_s: float = 0.02
    state: SafetyState = SafetyState.RUNNING
    tally: SafetyTally = field(default_factory=SafetyTally)
    _turn_running_min_m: float = math.inf  # [m] least clearance of the turn's running steps

    def __post_init__(self) -> None:
        if not 0 <= self.stop_distance <= self.resume_distance:
            raise ValueError("need 0 <= stop_distance <= resume_distance")

    @classmethod
    def from_context(cls, context: SafetyContext, **options) -> StopModel:
        """The engine's thresholds (``stop_distance_m``, ``resume_distance_m``); the model has
        no options of its own (the thresholds are the engine's parameters)."""
        if options:
            from sharedtable.errors import SharedTableError

            raise SharedTableError(
                f"safety model 'stop' takes no options (got {', '.join(sorted(options))}); "
                "its thresholds are the engine's stop_distance_m and resume_distance_m"
            )
        return cls(context.stop_distance_m, context.resume_distance_m, context.control_step_s)

    @property
    def stopped(self) -> bool:
        """True while the robot must not move."""
        return self.state is SafetyState.STOPPED

    @property
    def release_clearance_m(self) -> float:
        return self.resume_distance

    # -------------------------------------------------------------- observe
    def update(self, clearance: float) -> SafetyState:
        """Observe one clearance [m]; returns the new state (and counts stops and contacts)."""
        state = self.state
        if state is SafetyState.RUNNING:
            if clearance < self.stop_distance:
                state = self.state = SafetyState.STOPPED
        elif clearance > self.resume_distance:
            state = self.state = SafetyState.RUNNING
        running = state is SafetyState.RUNNING
        if running and clearance < self._turn_running_min_m:  # min(), as it picks
            self._turn_running_min_m = clearance
        scale = 1.0 if running else 0.0
        self.tally.observe(clearance, scale, self.stop_distance, self.control_step_s)
        return state

    def new_turn(self) -> None:
        """Start a turn's least margin afresh."""
        self.tally.new_turn()
        self._turn_running_min_m = math.inf

    def command(self, clearance_m: float, speeds: Speeds = STILL_ARMS) -> float:
        """Observe one clearance [m] (the speeds are not used): 0 stopped, else 1."""
        return 0.0 if self.update(clearance_m) is SafetyState.STOPPED else 1.0

    # ------------------------------------------------------------ the leap
    def quiet_band(self) -> tuple[float, float]:
        """The open interval of clearances [m] for which :meth:`update` changes nothing but
        the least clearance and margin (no stop, no resume, no contact begins or ends)."""
        stopped = self.state is SafetyState.STOPPED
        if self.tally.in_contact:
            return (-math.inf, 0.0) if stopped else (0.0, 0.0)
        if stopped:
            return (0.0, self.resume_distance)
        return (self.stop_distance, math.inf)

    @property
    def quiet_floor_m(self) -> float:
        """[m] while stopped the least clearance; while running the least clearance of the
        turn's running steps (the least margin is that minus the stop distance), which is no
        lower (inf before the turn's first running step: it is observed)."""
        if self.state is SafetyState.STOPPED:
            return self.tally.min_clearance_m
        return max(self.tally.min_clearance_m, self._turn_running_min_m)

    def update_quiet(self, min_clearance: float) -> None:
        """Observe a run of clearances, all inside :meth:`quiet_band`, whose minimum [m] is
        ``min_clearance``: the same as :meth:`update` on each of them (the margin's minimum
        too: ``c - stop_distance`` is monotonic in ``c``)."""
        t = self.tally
        if min_clearance < t.min_clearance_m:  # min(), as it picks
            t.min_clearance_m = min_clearance
        if self.state is SafetyState.RUNNING:
            if min_clearance < self._turn_running_min_m:
                self._turn_running_min_m = min_clearance
            margin = min_clearance - self.stop_distance
            if margin < t.turn_margin_m:
                t.turn_margin_m = margin

    def reset(self) -> None:
        """Back to running with zero counts."""
        self.state = SafetyState.RUNNING
        self.tally = SafetyTally()
        self._turn_running_min_m = math.inf
