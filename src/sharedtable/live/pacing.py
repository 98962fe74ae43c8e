"""When the next frame is due: pacing the loop in simulated or real time, and lost frames.

Camera sources never sleep (:mod:`sharedtable.live.cameras`); the loop paces itself with a
:class:`Pacer` before each read:

* :class:`ManualPacer`: advances a :class:`~sharedtable.robots.base.ManualClock` by one frame
  period (faster than real time: the trial's clock is simulated);
* :class:`RealTimePacer`: sleeps until the next tick of ``1 / fps`` on the monotonic clock (a
  synthetic camera in real time); a frame that comes late is not made up for;
* :class:`NoPacer`: the source blocks until its next frame (a live device).

:class:`FrameLoss` drops frames between the camera and the loop, at random (fault injection for
the tests and the benchmark: a frame period passes and the loop sees nothing).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Protocol

import numpy as np

from sharedtable.robots.base import ManualClock


class Pacer(Protocol):
    def wait(self) -> None:
        """Return when the next frame is due."""
        ...


class ManualPacer:
    """One frame period of simulated time per frame.

    Args:
        clock: the shared manual clock.
        fps: [1/s] the camera's rate.
    """

    def __init__(self, clock: ManualClock, fps: float) -> None:
        self.clock = clock
        self.period_s = 1.0 / fps
        self.frames = 0
        self.t0_s = clock()

    def wait(self) -> None:
        self.frames += 1
        # From the count, not by accumulation: frame k is at exactly t0 + k / fps.
        self.clock.advance(max(0.0, self.t0_s + self.frames * self.period_s - self.clock()))


class RealTimePacer:
    """Sleep until the next tick of ``1 / fps`` [s] (see the module docstring)."""

    def __init__(
        self,
        fps: float,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        self.period_s = 1.0 / fps
        self.clock = clock
        self.sleep = sleep
        self.next_s: float | None = None

    def wait(self) -> None:
        now = self.clock()
        due = now if self.next_s is None else self.next_s
        if now < due:
            self.sleep(due - now)
        # A late loop takes this frame now and the next one a period later: it skips the
        # ticks it missed instead of bursting to catch up.
        self.next_s = max(due, now) + self.period_s


class NoPacer:
    """The camera paces the loop (a device's ``read`` waits for its next frame)."""

    def wait(self) -> None:
        pass


class FrameLoss:
    """Loses each frame with probability ``probability``, drawn from ``rng``."""

    def __init__(self, rng: np.random.Generator, probability: float) -> None:
        if not 0.0 <= probability < 1.0:
            raise ValueError("the frame-loss probability must be in [0, 1)")
        self.rng = rng
        self.probability = probability
        self.lost_frames = 0

    def lost(self) -> bool:
        """Whether the frame now arriving is lost."""
        lost = bool(self.rng.random() < self.probability)
        self.lost_frames += lost
        return lost
