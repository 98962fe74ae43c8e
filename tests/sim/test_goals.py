"""The cached IK goals are the arrays, in the order, that the numpy rule computes from scratch."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from sharedtable.board import Cell, Owner, Slot
from sharedtable.layout import load_layout
from sharedtable.policies.timing import HumanTiming
from sharedtable.sim.goals import (
    phase_goals,
    reference_goals,
    reference_rest_goals,
    rest_goals,
)

GEOMETRY = load_layout("hard").geometry
ARMS = {
    "robot": GEOMETRY.arm(Owner.ROBOT),
    "human": GEOMETRY.arm(Owner.HUMAN),
    # the stochastic human's arm: first joint limited (fewer windings)
    "human-elbow": HumanTiming(elbow_in_front=True).arm(GEOMETRY.arm(Owner.HUMAN)),
}
LOCATIONS = [Cell(r, c) for r in range(GEOMETRY.rows) for c in range(GEOMETRY.cols)] + [
    Slot(k + 1) for k in range(len(GEOMETRY.slot_columns))
]


def same(a: list[np.ndarray], b: list[np.ndarray]) -> bool:
    return len(a) == len(b) and all(x.tobytes() == y.tobytes() for x, y in zip(a, b, strict=True))


configurations = st.tuples(
    st.floats(-1.5 * math.pi, 1.5 * math.pi), st.floats(0.15, 2 * math.pi - 0.15)
)


@pytest.mark.parametrize("arm", list(ARMS))
@given(q_now=configurations, k=st.integers(0, len(LOCATIONS) - 1))
def test_phase_goals_equal_the_numpy_rule(arm, q_now, k):
    xy = GEOMETRY.location_xy(LOCATIONS[k])
    assert same(phase_goals(ARMS[arm], xy, q_now), reference_goals(ARMS[arm], xy, q_now))
    again = phase_goals(ARMS[arm], np.array(xy), tuple(q_now))  # remembered: the same goals
    assert same(again, reference_goals(ARMS[arm], xy, q_now))
    assert not any(g.flags.writeable for g in again)


@pytest.mark.parametrize("arm", list(ARMS))
def test_phase_goals_at_every_location_from_ties(arm):
    """From configurations that tie (equidistant branches, equal windings) too."""
    a = ARMS[arm]
    for loc in LOCATIONS:
        xy = GEOMETRY.location_xy(loc)
        sols = a.ik(xy)
        starts = [tuple(map(float, s)) for s in sols] + [(0.0, math.pi)]
        if len(sols) == 2:
            starts.append(tuple(map(float, (sols[0] + sols[1]) / 2)))
        for q_now in starts:
            assert same(phase_goals(a, xy, q_now), reference_goals(a, xy, q_now)), (loc, q_now)


@pytest.mark.parametrize("owner", [Owner.ROBOT, Owner.HUMAN])
@given(q_now=configurations)
def test_rest_goals_equal_the_numpy_rule(owner, q_now):
    arm = GEOMETRY.arm(owner)
    rest = tuple(map(float, GEOMETRY.rest_configuration(owner)))
    assert same(rest_goals(arm, rest, q_now), reference_rest_goals(arm, rest, q_now))
