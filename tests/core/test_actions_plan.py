import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sharedtable.actions import (
    IDLE,
    Action,
    is_feasible,
    supportive_actions,
    supportive_target,
    task_actions,
)
from sharedtable.board import Cell, Owner, Slot
from sharedtable.conflicts import ConflictModel
from sharedtable.game import play, transition
from sharedtable.layout import Layout
from sharedtable.policies import (
    ClosestFirstHuman,
    SupportiveRobot,
    TaskOrientedRobot,
    build_plan,
    make_robot_policy,
)
from sharedtable.random_layout import count_conflicts, random_layout


def small(blocks, rows=4, cols=5):
    return Layout.from_dict(
        {
            "name": "small",
            "rows": rows,
            "cols": cols,
            "blocks": [{"id": i, "owner": o, "at": a, "destination": d} for i, o, a, d in blocks],
        }
    )


def test_fig2_plan_is_the_papers(layouts, models):
    pi = build_plan(layouts["fig2"].state, models["fig2"])
    assert [(a.kind, a.block) for a in pi] == [("task", "3"), ("supportive", "2"), ("task", "1")]


def test_fig2_conflicts_as_the_paper_reasons(layouts, models):
    s, m = layouts["fig2"].state, models["fig2"]
    assert m(s, "1", "2")
    assert not m(s, "1", "4") and not m(s, "3", "2") and not m(s, "3", "4")


def test_builtin_plans_have_papers_supportive_counts(layouts, models):
    n = {
        k: sum(a.kind == "supportive" for a in build_plan(layouts[k].state, models[k]))
        for k in ("easy", "hard")
    }
    assert n["easy"] == 2 and n["hard"] == 4


@pytest.mark.parametrize(
    "blocks, robot_expected",
    [
        # one robot block, destination free
        ([("r", "robot", "B2", "D2"), ("h", "human", "A1", "S1")], {("r", "D2")}),
        # placed robot block: no action
        ([("r", "robot", "D2", "D2"), ("h", "human", "A1", "S1")], set()),
        # two robot blocks
        (
            [("r", "robot", "B2", "D2"), ("q", "robot", "C4", "D4"), ("h", "human", "A1", "S1")],
            {("r", "D2"), ("q", "D4")},
        ),
    ],
)
def test_task_action_sets(blocks, robot_expected):
    lay = small(blocks)
    got = {(a.block, str(a.target)) for a in task_actions(lay.state)}
    assert got == robot_expected


def test_task_action_infeasible_while_destination_occupied():
    lay = small([("r", "robot", "B2", "D2"), ("h", "human", "D2", "S1")])
    (a,) = task_actions(lay.state)
    assert not is_feasible(lay.state, a, Owner.ROBOT)
    assert is_feasible(lay.state.moved("h", Slot(1)), a, Owner.ROBOT)


def test_supportive_target_is_lower_row_and_removes_conflict(layouts, models):
    lay, m = layouts["fig2"], models["fig2"]
    s = lay.state
    tgt = supportive_target(s, s.block("2"), m)
    assert tgt.row < s.block("2").cell.row and tgt.row >= 1
    assert not m.reach_conflict(s.block("1").location, tgt)
    acts = supportive_actions(s, m)
    assert {a.block for a in acts} <= {"2", "4"}
    assert all(a.kind == "supportive" for a in acts)


def test_supportive_target_none_in_row_b():
    lay = small([("r", "robot", "C2", "D2"), ("h", "human", "B2", "S1")])
    m = ConflictModel.for_layout(lay)
    assert supportive_target(lay.state, lay.state.block("h"), m) is None


def test_contention_robot_yields(layouts, models):
    s = layouts["fig2"].state
    robot = Action("supportive", "2", Cell.parse("E6"), Cell.parse("D8"))
    human = Action("task", "2", Cell.parse("E6"), Slot(1))
    new, info = transition(s, robot, human, models["fig2"])
    assert info.contention and info.human_done and not info.robot_done
    assert new.block("2").location == Slot(1)
    assert len(new.blocks) == len(s.blocks)


def test_stale_supportive_action_not_executed(layouts, models):
    s, m = layouts["fig2"].state, models["fig2"]
    pol = SupportiveRobot(m)
    pol.reset(s)
    s2 = s.moved("3", Cell.parse("G12")).moved("2", Slot(1))  # human took block 2
    a = pol.act(s2, np.random.default_rng(0))
    assert a.kind == "task" and a.block == "1"


def test_supportive_action_retargeted_when_target_taken(layouts, models):
    s, m = layouts["fig2"].state, models["fig2"]
    pol = SupportiveRobot(m)
    pol.reset(s)
    target = pol.plan[1].target
    s2 = s.moved("3", Cell.parse("G12")).moved("4", target)  # human block now on the target
    a = pol.act(s2, np.random.default_rng(0))
    assert a.kind == "supportive" and a.block == "2" and a.target != target
    assert is_feasible(s2, a, Owner.ROBOT)


def test_idle_when_nothing_to_do(layouts, models):
    s = layouts["fig2"].state
    s = s.moved("1", Cell.parse("G6")).moved("3", Cell.parse("G12"))
    assert TaskOrientedRobot(models["fig2"]).act(s, np.random.default_rng(0)) == IDLE


def test_unknown_policy():
    from sharedtable.errors import SharedTableError

    with pytest.raises(SharedTableError, match="unknown robot policy"):
        make_robot_policy("nice", None)


def test_human_closest_first(layouts, models):
    lay = layouts["hard"]
    h = ClosestFirstHuman(models["hard"])
    a = h.act(lay.state, np.random.default_rng(0))
    dists = {b.id: h.distance(b) for b in lay.state.unplaced(Owner.HUMAN)}
    assert dists[a.block] == min(dists.values())


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_the_remembered_distances_rank_as_fresh_ones(seed):
    """The ranking's distances, remembered per location, order the human's blocks as the
    distances computed afresh do, board after board of a seeded game in which the human's
    blocks are also moved to other cells (as a supportive robot moves them)."""
    rng = np.random.default_rng(seed)
    lay = random_layout(rng)
    model = ConflictModel.for_layout(lay)
    h = ClosestFirstHuman(model)
    state = lay.state
    for _ in range(12):
        on_grid = [b for b in state.unplaced(Owner.HUMAN) if b.cell is not None]
        if on_grid:
            moved = on_grid[rng.integers(len(on_grid))]
            empty = state.empty_cells()
            state = state.moved(moved.id, empty[rng.integers(len(empty))])
        fresh = sorted(
            (round(h.distance(b), 9), b.cell.row, b.cell.col, b.id)
            for b in state.unplaced(Owner.HUMAN)
            if b.cell is not None
        )
        assert [(d, b.id) for d, b in h.ranked(state)] == [(d, i) for d, _, _, i in fresh]
        act = h.act(state, np.random.default_rng(0))
        if act.is_idle:
            break
        state, _ = transition(state, IDLE, act, model)


def test_random_layout_target_conflicts_seeded():
    a = random_layout(np.random.default_rng(3), target_conflicts=4)
    b = random_layout(np.random.default_rng(3), target_conflicts=4)
    assert a.state == b.state
    assert count_conflicts(a) == 4


seeds = st.integers(0, 2**32 - 1)


@settings(max_examples=60, deadline=None)
@given(seeds)
def test_plan_properties_on_random_layouts(seed):
    rng = np.random.default_rng(seed)
    lay = random_layout(rng)
    m = ConflictModel.for_layout(lay)
    s = lay.state
    pi = build_plan(s, m)
    tasks = [a.block for a in pi if a.kind == "task"]
    assert sorted(tasks) == sorted(b.id for b in s.unplaced(Owner.ROBOT))
    supp = [a for a in pi if a.kind == "supportive"]
    assert len({a.block for a in supp}) == len(supp)
    # replay the plan on a copy: each supportive move targets a conflicting human block
    sim = s
    todo = {b.id for b in s.unplaced(Owner.ROBOT)}
    for a in pi:
        if a.kind == "supportive":
            hb = sim.block(a.block)
            assert any(m(sim, sim.block(r), hb) for r in todo)
            assert a.target.row < hb.cell.row and sim.occupant(a.target) is None
        else:
            todo.discard(a.block)
        sim = sim.moved(a.block, a.target)


@settings(max_examples=40, deadline=None)
@given(seeds, st.sampled_from(["task-oriented", "supportive"]))
def test_game_terminates_and_conserves_blocks(seed, robot_name):
    lay = random_layout(np.random.default_rng(seed))
    m = ConflictModel.for_layout(lay)
    results = []
    for _ in range(2):
        res = play(
            lay.state,
            make_robot_policy(robot_name, m),
            ClosestFirstHuman(m),
            m,
            np.random.default_rng(seed),
        )
        results.append(res)
        assert res.metrics.all_placed
        final = res.final_state
        assert len(final.blocks) == len(lay.state.blocks)
        locs = [b.location for b in final.blocks]
        assert len(set(locs)) == len(locs)
        assert res.metrics.robot_actions >= len(lay.state.unplaced(Owner.ROBOT))
    assert results[0].metrics == results[1].metrics
    assert results[0].turns == results[1].turns


def test_conflict_models_are_pluggable(layouts):
    from sharedtable.conflicts import ConflictModel

    lay = layouts["fig2"]
    pose = ConflictModel(lay.geometry, "pose-overlap", 0.06)
    corr = ConflictModel(lay.geometry, "corridor", 0.06)
    s = lay.state
    # the paper's Fig. 2 reasoning holds under both: block 2 is in the way of block 1
    for m in (pose, corr):
        assert m(s, "1", "2") and not m(s, "3", "4")
    assert pose.matrix.shape == corr.matrix.shape
    assert (pose.matrix != corr.matrix).any()
    # a larger conflict distance can only add conflicts
    wide = ConflictModel(lay.geometry, "pose-overlap", 0.12)
    assert (wide.matrix >= pose.matrix).all() and wide.matrix.sum() > pose.matrix.sum()
