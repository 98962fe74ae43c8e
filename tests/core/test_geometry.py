import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from sharedtable.board import Cell, Owner, Slot
from sharedtable.geometry import (
    arm_clearance,
    capsule_clearance,
    points_clearance,
    segment_distance,
    segment_distance_xy,
)


def test_every_cell_and_slot_reachable_by_both_arms(layouts):
    for lay in layouts.values():
        g = lay.geometry
        locs = [Cell(r, c) for r in range(g.rows) for c in range(g.cols)]
        locs += [Slot(k + 1) for k in range(len(g.slot_columns))]
        for owner in Owner:
            arm = g.arm(owner)
            for loc in locs:
                q = arm.choose_ik(g.location_xy(loc))
                assert q is not None, (owner, loc)
                assert np.allclose(arm.hand(q), g.location_xy(loc), atol=1e-9)


def test_cell_at_inverts_cell_xy(layouts):
    g = layouts["hard"].geometry
    for r in range(g.rows):
        for c in range(g.cols):
            assert g.cell_at(g.cell_xy(Cell(r, c))) == Cell(r, c)
    assert g.cell_at((0.0, -g.half_depth - 0.01)) is None


@settings(max_examples=200, deadline=None)
@given(st.floats(-3.0, 3.0), st.floats(0.2, 2 * math.pi - 0.2))
def test_fk_ik_round_trip(q1, q2):
    from sharedtable.layout import load_layout

    arm = load_layout("fig2").geometry.arm(Owner.HUMAN)
    q = np.array([q1, q2])
    sols = arm.ik(arm.hand(q))
    assert any(np.allclose(arm.hand(s), arm.hand(q), atol=1e-9) for s in sols)
    assert any(np.allclose(s, q, atol=1e-6) for s in sols)


def test_segment_distance_cases():
    p = np.array
    # crossing
    assert segment_distance(p([0, 0.0]), p([1, 1.0]), p([0, 1.0]), p([1, 0.0])) == 0
    # parallel, 1 apart
    assert math.isclose(segment_distance(p([0, 0.0]), p([1, 0.0]), p([0, 1.0]), p([1, 1.0])), 1)
    # end to end
    assert math.isclose(segment_distance(p([0, 0.0]), p([1, 0.0]), p([2, 0.0]), p([3, 0.0])), 1)
    # point segment
    assert math.isclose(segment_distance(p([0, 0.0]), p([0, 0.0]), p([-1, 2.0]), p([1, 2.0])), 2)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=8, max_size=8))
def test_segment_distance_matches_sampling(v):
    a0, a1, b0, b1 = (np.array(v[i : i + 2]) for i in range(0, 8, 2))
    t = np.linspace(0, 1, 401)
    pa = a0 + (a1 - a0) * t[:, None]
    pb = b0 + (b1 - b0) * t[:, None]
    brute = np.min(np.linalg.norm(pa[:, None] - pb[None], axis=-1))
    d = float(segment_distance(a0, a1, b0, b1))
    assert d <= brute + 1e-6  # near-parallel segments: float round-off ~1e-8
    assert brute - d < 0.01


def test_rest_poses_are_off_the_grid_and_apart(layouts):
    g = layouts["hard"].geometry
    for owner in Owner:
        pts = g.arm(owner).fk(g.rest_configuration(owner))
        assert np.all(np.abs(pts[:, 1]) > g.half_depth), owner
    c = capsule_clearance(
        g.arm(Owner.ROBOT),
        g.rest_configuration(Owner.ROBOT),
        g.arm(Owner.HUMAN),
        g.rest_configuration(Owner.HUMAN),
    )
    assert c > 0.3


points = st.tuples(st.floats(-1, 1), st.floats(-1, 1))


@settings(max_examples=300, deadline=None)
@given(st.lists(points, min_size=4, max_size=4), st.sampled_from(["", "p", "q", "pq", "on"]))
def test_scalar_segment_distance_equals_the_vectorised_one(pts, degenerate):
    p0, p1, q0, q1 = pts
    if "p" in degenerate:
        p1 = p0
    if "q" in degenerate:
        q1 = q0
    if degenerate == "on":  # an end of one segment on the other
        q0 = (p0[0] + 0.3 * (p1[0] - p0[0]), p0[1] + 0.3 * (p1[1] - p0[1]))
    d = segment_distance(*(np.array(x) for x in (p0, p1, q0, q1)))
    assert abs(segment_distance_xy(p0, p1, q0, q1) - float(d)) < 1e-12


configuration = st.tuples(st.floats(-1.5 * math.pi, 1.5 * math.pi), st.floats(0.15, 6.13))


@settings(max_examples=300, deadline=None)
@given(configuration, configuration)
def test_arm_clearance_is_the_least_of_the_four_link_distances(qa, qb):
    from sharedtable.layout import load_layout

    g = load_layout("hard").geometry
    rob, hum = g.arm(Owner.ROBOT), g.arm(Owner.HUMAN)
    pa, pb = rob.points(*qa), hum.points(*qb)
    d = min(segment_distance_xy(pa[i], pa[i + 1], pb[j], pb[j + 1]) for i in (0, 1) for j in (0, 1))
    c = arm_clearance(rob, qa, hum, qb)
    assert c == points_clearance(pa, pb, rob.radius, hum.radius) == d - rob.radius - hum.radius
    assert abs(c - float(capsule_clearance(rob, np.array(qa), hum, np.array(qb)))) < 1e-12


def test_an_arm_is_one_instance_per_geometry_and_owner(layouts):
    from sharedtable.layout import load_layout

    for owner in Owner:
        assert layouts["hard"].geometry.arm(owner) is load_layout("hard").geometry.arm(owner)
