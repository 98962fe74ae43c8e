"""UR5 kinematics: FK/IK round trips, reach of every cell and slot, capsules, self-collision."""

import math

import numpy as np
import pytest

from sharedtable.board import Cell, Slot
from sharedtable.errors import SharedTableError
from sharedtable.layout import builtin_names, load_layout
from sharedtable.robots.placement import TablePlacement, nominal_placement, rot_z
from sharedtable.robots.primitive import TOOL_DOWN, PrimitivePlanner
from sharedtable.robots.ur5 import (
    A2,
    A3,
    D1,
    D4,
    D5,
    D6,
    JOINT_LIMIT_RAD,
    UR5,
    nearest_winding,
    within_limits,
    wrap,
)


def test_fk_of_zero_pose_matches_the_published_dimensions():
    # At q = 0 the UR5 lies stretched along base -x: x = a2 + a3, y = -(d4 + d6), z = d1 - d5.
    ur = UR5(tool_length_m=0.0)
    p = ur.fk(np.zeros(6))[:3, 3]
    np.testing.assert_allclose(p, [A2 + A3, -(D4 + D6), D1 - D5], atol=1e-12)
    tool = UR5(tool_length_m=0.2).fk(np.zeros(6))[:3, 3]
    np.testing.assert_allclose(tool - p, [0.0, -0.2, 0.0], atol=1e-12)  # flange z is base -y


def test_ik_round_trips_random_configurations():
    ur = UR5()
    rng = np.random.default_rng(0)
    for _ in range(300):
        q = rng.uniform(-math.pi, math.pi, 6)
        tcp = ur.fk(q)
        sols = ur.ik(tcp)
        assert 1 <= len(sols) <= 8
        assert min(np.abs(wrap(s - q)).max() for s in sols) < 1e-7  # q itself is found
        for s in sols:  # every solution reaches the pose
            np.testing.assert_allclose(ur.fk(s), tcp, atol=1e-9)


def test_ik_of_an_unreachable_pose_is_empty():
    ur = UR5()
    far = np.eye(4)
    far[:3, 3] = [1.5, 0.0, 0.2]
    assert ur.ik(far) == []


def test_windings_stay_within_limits():
    ref = np.array([6.0, -6.0, 0.0, 3.5, -3.5, 0.0])
    q = nearest_winding(wrap(ref + 0.1), ref)
    np.testing.assert_allclose(q, ref + 0.1, atol=1e-12)
    assert within_limits(nearest_winding(np.full(6, 3.0), np.full(6, 2 * JOINT_LIMIT_RAD)))


def _all_locations(g):
    cells = [Cell(r, c) for r in range(g.rows) for c in range(g.cols)]
    return cells + [Slot(i + 1) for i in range(len(g.slot_columns))]


@pytest.mark.parametrize("name", builtin_names())
def test_every_cell_and_slot_is_reachable_at_the_nominal_placement(name):
    g = load_layout(name).geometry
    planner = PrimitivePlanner(g, nominal_placement(g))
    locs = _all_locations(g)
    assert len(locs) == g.rows * g.cols + len(g.slot_columns)
    for loc in locs:
        r = planner.reach(loc)
        assert r["ik_residual_m"] < 1e-3, loc
        assert r["within_limits"], loc
        assert r["self_clearance_m"] > 0, loc  # no non-adjacent capsules touch
        assert r["link_height_m"] > 0, loc  # the moving links stay above the table


def test_lines_between_any_two_locations_are_continuous(planner, hard):
    """Random pairs of cells and slots: the hover-height line between them has a continuous
    joint path on one IK branch (no singularity anywhere over the table)."""
    locs = _all_locations(hard.geometry)
    rng = np.random.default_rng(11)
    q = planner.home_q
    for i in rng.choice(len(locs), size=25):
        path = planner.line(q, planner.above_m(locs[i]))
        assert np.abs(np.diff(path, axis=0)).max() <= planner.config.max_joint_step_rad
        assert all(within_limits(p) for p in path[:: max(1, len(path) // 10)])
        q = path[-1]


def test_reached_pose_is_the_cell_with_the_tool_down(planner, hard):
    g = hard.geometry
    for loc in (Cell.parse("A1"), Cell.parse("G15"), Slot(6)):
        p = planner.above_m(loc, planner.grasp_height_m)
        q = planner.solve(p, reference=planner.home_q)
        tcp_table = planner.placement.base_to_table(planner.ur5.fk(q)[:3, 3])
        np.testing.assert_allclose(tcp_table[:2], g.location_xy(loc), atol=1e-9)
        rot_table = planner.placement.rotation.T @ planner.ur5.fk(q)[:3, :3]
        np.testing.assert_allclose(rot_table, TOOL_DOWN, atol=1e-9)


def test_a_placement_too_far_away_is_refused(hard):
    g = hard.geometry
    far = TablePlacement(rot_z(math.pi / 2), -rot_z(math.pi / 2) @ np.array([0.0, 1.3, 0.0]))
    with pytest.raises(SharedTableError, match="out of the UR5's reach"):
        PrimitivePlanner(g, far).reach(Cell.parse("A1"))


def test_nominal_placement_puts_the_base_across_the_table(hard):
    g = hard.geometry
    p = nominal_placement(g)
    np.testing.assert_allclose(p.base_in_table_m, [0.0, g.half_depth + g.base_offset, 0.0])
    # Base +x points towards the human (table -y).
    np.testing.assert_allclose(p.rotation @ np.array([0.0, -1.0, 0.0]), [1.0, 0.0, 0.0], atol=1e-12)
    pts = np.random.default_rng(1).normal(size=(5, 3))
    np.testing.assert_allclose(p.base_to_table(p.table_to_base(pts)), pts, atol=1e-12)


def test_self_collision_check_detects_a_folded_elbow():
    ur = UR5()
    upright = np.array([0.0, -math.pi / 2, 0.0, -math.pi / 2, -math.pi / 2, 0.0])
    assert ur.self_collision_clearance(upright) > 0
    folded = upright.copy()
    folded[2] = 3.0  # the forearm folded back onto the upper arm
    assert ur.self_collision_clearance(folded) < 0


def test_capsules_follow_the_chain_and_project_to_the_table(planner):
    q = planner.home_q
    caps = planner.table_capsules(q)
    segs = caps.segments
    assert segs.shape == (7, 2, 3) and caps.radii.shape == (7,)
    # The chain starts at the base on the table and ends at the TCP.
    np.testing.assert_allclose(segs[0, 0], planner.placement.base_in_table_m, atol=1e-12)
    np.testing.assert_allclose(segs[-1, 1], planner.tcp_m(q), atol=1e-12)
    planar, radii = caps.planar()
    assert planar.shape == (7, 2, 2)
    np.testing.assert_allclose(planar, segs[:, :, :2])
    np.testing.assert_allclose(radii, caps.radii)
