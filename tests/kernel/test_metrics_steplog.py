"""Every time and safety metric, recomputed from the simulator's per-step log (issue 11).

The kernel defines the metrics from the turns the engine reports; here they are derived
independently from what the arms did, step by step, on seeded episodes.
"""

from __future__ import annotations

import pytest

from sharedtable.board import Owner
from sharedtable.layout import load_layout
from sharedtable.sim.world import simulate_episode


def _from_steps(steps: list[dict]) -> dict:
    release = {Owner.ROBOT: [], Owner.HUMAN: []}  # (turn, time) of each release
    prev = {Owner.ROBOT: None, Owner.HUMAN: None}
    turn_end: dict[int, float] = {}
    collisions, in_contact = 0, False
    for st in steps:
        for owner, key in ((Owner.ROBOT, "robot_holds"), (Owner.HUMAN, "human_holds")):
            if prev[owner] is not None and st[key] is None:
                release[owner].append((st["turn"], st["t"]))
            prev[owner] = st[key]
        turn_end[st["turn"]] = st["t"]
        contact = st["clearance_m"] <= 0.0
        collisions += contact and not in_contact
        in_contact = contact
    human_left_after = {}
    for st in steps:  # blocks the human still had to move at the end of each turn
        human_left_after[st["turn"]] = len(st["state"].unplaced(Owner.HUMAN))
    wait = sum(turn_end[turn] - t for turn, t in release[Owner.HUMAN] if human_left_after[turn] > 0)
    robot_time = release[Owner.ROBOT][-1][1]
    human_time = release[Owner.HUMAN][-1][1]
    return {
        "robot_time_s": robot_time,
        "human_time_s": human_time,
        "task_time_s": max(robot_time, human_time),
        "human_idle_ratio": wait / human_time,
        "safety_stops": steps[-1]["stops"],
        "collisions": collisions,
        "robot_releases": len(release[Owner.ROBOT]),
        "human_releases": len(release[Owner.HUMAN]),
    }


@pytest.mark.parametrize("name", ["easy", "hard"])
@pytest.mark.parametrize("robot", ["task-oriented", "supportive"])
@pytest.mark.parametrize("seed", [0, 3])
def test_metrics_match_the_step_log(name, robot, seed):
    world, episode = simulate_episode(load_layout(name), robot, seed=seed, log_steps=True)
    m = episode.metrics
    derived = _from_steps(world.steps)
    assert m.all_placed and not m.failed
    for key in ("robot_time_s", "human_time_s", "task_time_s", "human_idle_ratio"):
        assert getattr(m, key) == pytest.approx(derived[key], abs=1e-9), key
    assert m.safety_stops == derived["safety_stops"]
    assert m.collisions == derived["collisions"]
    assert m.robot_actions == derived["robot_releases"]
    assert m.human_actions == derived["human_releases"]


def test_robot_time_is_its_own_last_release_not_the_turn_end():
    """The example of issue 11: easy, task-oriented, seed 3 (the robot finishes first)."""
    world, episode = simulate_episode(
        load_layout("easy"), "task-oriented", "closest", seed=3, log_steps=True
    )
    m = episode.metrics
    last_turn_end = episode.turns[-1].end_s
    assert m.robot_time_s < m.human_time_s == pytest.approx(last_turn_end)
