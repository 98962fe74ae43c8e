"""Every registered safety model keeps the protocol; ``stop`` is today's monitor, bit for bit."""

from __future__ import annotations

import json
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from sharedtable.cli import run
from sharedtable.errors import SharedTableError
from sharedtable.safety import (
    SAFETY_MODELS,
    SafetyContext,
    SafetyModel,
    Speeds,
    StopModel,
    make_safety_model,
)
from sharedtable.sim.safety import SafetyMonitor

# A clearance walk [m] with speeds: far, an approach through every threshold, contact, away.
WALK = [0.5, 0.3, 0.2, 0.12, 0.085, 0.07, 0.03, 0.0, -0.01, 0.02, 0.095, 0.2, 0.5]


@pytest.mark.parametrize("name", SAFETY_MODELS.names())
def test_every_model_commands_a_scale_and_counts_alike(name):
    model = make_safety_model(name, SafetyContext(0.08, 0.09, 0.02))
    assert isinstance(model, SafetyModel)
    scales = [model.command(c, Speeds(0.5, 1.0, 2.4)) for c in WALK]
    assert all(0.0 <= s <= 1.0 for s in scales)
    drops = sum(1 for a, b in zip([1.0, *scales], scales, strict=False) if a > 0 and b == 0)
    assert model.stops == drops >= 1  # a stop is each drop to 0
    assert model.collisions == 1  # one contact episode (0.0, -0.01)
    assert model.min_clearance == -0.01
    assert scales[0] == 1.0 and scales[-1] == 1.0  # free far away
    assert model.tally.turn_margin_m >= 0.0
    assert model.release_clearance_m >= 0.0
    model.new_turn()
    assert model.tally.turn_margin_m == math.inf and model.tally.turn_slowdown_s == 0.0


def test_safety_monitor_is_the_stop_model():
    assert SafetyMonitor is StopModel
    mon = SafetyMonitor(0.05, 0.08)
    assert mon.update(0.04).value == "stopped" and mon.stops == 1


def test_stop_margin_is_the_clearance_above_the_stop_distance_while_running():
    m = StopModel(0.08, 0.09)
    for c in (0.3, 0.1, 0.085, 0.05, 0.095, 0.2):
        m.command(c)
    # running steps: 0.3, 0.1, 0.085 (then stopped at 0.05), 0.095 resumes, 0.2
    assert m.tally.turn_margin_m == pytest.approx(0.085 - 0.08)
    assert m.quiet_band() == (0.08, math.inf)
    assert m.quiet_floor_m == 0.085  # the turn's least running clearance, above the 0.05 seen
    m.update_quiet(0.082)
    assert m.tally.turn_margin_m == pytest.approx(0.002) and m.min_clearance == 0.05


def test_stop_takes_no_options():
    with pytest.raises(Exception, match="takes no options"):
        make_safety_model("stop", SafetyContext(), {"stop_distance_m": 0.1})


def _simulate(args):
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert run(args) == 0
    d = json.loads(buf.getvalue())
    d.pop("planning_time_s")
    d["parameters"].pop("safety")
    return d


@pytest.mark.parametrize("layout", ["fig2", "easy", "hard"])
@pytest.mark.parametrize("robot", ["task-oriented", "supportive"])
def test_safety_stop_and_the_default_give_identical_metrics(layout, robot):
    base = ["simulate", layout, "--robot", robot, "--seed", "1", "--json"]
    default = _simulate(base)
    stop = _simulate([*base, "--safety", "stop"])
    assert stop == default
    assert default["slowdown_time_s"] == 0.0 and default["min_separation_margin_m"] >= 0.0


class _StopAsFirstWritten:
    """``stop``'s rules as first written (``min()``, the ``stopped`` property): the reference
    of the leaner :class:`StopModel` (the same picks, NaN and signed zeros included)."""

    def __init__(self, stop: float, resume: float) -> None:
        self.stop, self.resume, self.stopped, self.running_min = stop, resume, False, math.inf
        self.least, self.margin, self.stops, self.contacts, self.contact = (
            math.inf,
            math.inf,
            0,
            0,
            False,
        )

    def update(self, c: float) -> None:
        if not self.stopped and c < self.stop:
            self.stopped = True
            self.stops += 1
        elif self.stopped and c > self.resume:
            self.stopped = False
        self.least = min(self.least, c)
        self.contacts += (c <= 0.0) and not self.contact
        self.contact = c <= 0.0
        if not self.stopped:
            self.running_min = min(self.running_min, c)
            self.margin = min(self.margin, c - self.stop)

    def update_quiet(self, low: float) -> None:
        self.least = min(self.least, low)
        if not self.stopped:
            self.running_min = min(self.running_min, low)
            self.margin = min(self.margin, low - self.stop)


CLEARANCES = st.one_of(
    st.floats(-0.05, 0.3),
    st.sampled_from([0.0, -0.0, 0.08, 0.09, math.inf, -math.inf, math.nan]),
)


@given(st.lists(st.tuples(st.booleans(), CLEARANCES), max_size=40))
def test_stop_model_keeps_the_rules_as_first_written(walk):
    model, ref = StopModel(0.08, 0.09), _StopAsFirstWritten(0.08, 0.09)
    for quiet, c in walk:
        if quiet:
            model.update_quiet(c)
            ref.update_quiet(c)
        else:
            model.update(c)
            ref.update(c)
        t = model.tally
        got = (model.stopped, t.min_clearance_m, t.turn_margin_m, model.stops, model.collisions)
        want = (ref.stopped, ref.least, ref.margin, ref.stops, ref.contacts)
        assert repr(got) == repr(want)  # repr: NaN equal to NaN, -0.0 apart from 0.0
        assert repr(model.quiet_floor_m) == repr(
            ref.least if ref.stopped else max(ref.least, ref.running_min)
        )


def test_unknown_options_of_a_model_with_named_parameters_are_one_line():
    def gentle(context, gain=1.0, floor_m=0.0):  # a plug-in's factory with named options
        return StopModel.from_context(context)

    SAFETY_MODELS.register("gentle", gentle)
    try:
        assert make_safety_model("gentle", SafetyContext(), {"gain": 2.0}).stops == 0
        for _ in range(2):  # the check is remembered: the same answer the second time
            with pytest.raises(SharedTableError) as err:
                make_safety_model("gentle", SafetyContext(), {"gain": 2.0, "bogus": 1})
            assert str(err.value) == (
                "safety model 'gentle': unknown option(s) bogus (allowed: gain, floor_m)"
            )
    finally:
        SAFETY_MODELS.unregister("gentle")
