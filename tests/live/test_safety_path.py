"""The safety path: the monitor's hysteresis commands stop and resume, once per change."""

import math

import pytest

from sharedtable.live.safety_path import SafetyPath
from sharedtable.sim.safety import SafetyMonitor


class RecordingArm:
    """A LiveArm stand-in that records the safety commands."""

    name = "recording"

    def __init__(self):
        self.calls = []

    def stop(self):
        self.calls.append("stop")

    def resume(self):
        self.calls.append("resume")


def test_stop_below_the_stop_distance_resume_above_the_resume_distance():
    arm = RecordingArm()
    path = SafetyPath(SafetyMonitor(0.08, 0.09), arm)  # type: ignore[arg-type]
    clearances = [0.30, 0.10, 0.079, 0.05, 0.085, 0.089, 0.0905, math.inf, 0.07, -0.01, 0.2]
    events = [path.update(c, i, i / 30) for i, c in enumerate(clearances)]
    assert arm.calls == ["stop", "resume", "stop", "resume"]
    assert [(e.kind, e.frame) for e in path.events] == [
        ("stop", 2),
        ("resume", 6),
        ("stop", 8),
        ("resume", 10),
    ]
    assert [i for i, e in enumerate(events) if e is not None] == [2, 6, 8, 10]
    assert path.monitor.stops == 2 and path.monitor.collisions == 1
    assert path.events[0].clearance_m == pytest.approx(0.079)
    assert path.events[0].t_s == pytest.approx(2 / 30)


def test_the_latency_is_measured_from_the_frames_arrival():
    import time

    arm = RecordingArm()
    path = SafetyPath(SafetyMonitor(0.08, 0.09), arm)  # type: ignore[arg-type]
    arrived = time.perf_counter() - 0.005  # the frame arrived 5 ms ago
    event = path.update(0.01, 0, 0.0, arrived)
    assert event is not None and event.kind == "stop"
    assert 0.005 <= event.latency_s < 1.0
    assert event.to_dict()["latency_ms"] >= 5.0
