"""The closed loop without hardware: synthetic camera -> perception -> live engine -> ``sim``
backend, against ``simulate`` on the same seed (the ``closest`` human: the same choices).

The camera runs at the simulator's control rate (50 fps), so that the safety path samples the
clearance as often as the simulator's monitor does; at 30 fps the loop can miss a dip below the
stop distance that lasts less than a frame (``benchmarks/bench_live.py`` reports both rates).
"""

import pytest

pytest.importorskip("cv2")
pytest.importorskip("scipy")

from live_helpers import watched_trial  # noqa: E402

from sharedtable.layout import load_layout  # noqa: E402
from sharedtable.sim.world import simulate_episode  # noqa: E402

CASES = [
    (lay, robot) for lay in ("easy", "hard", "fig2") for robot in ("task-oriented", "supportive")
]
SEED = 0


@pytest.fixture(scope="module", params=CASES, ids=[f"{a}-{b}" for a, b in CASES])
def trial(request):
    layout, robot = request.param
    live, rig, policy = watched_trial(layout, robot, SEED, backend="sim", human="closest", fps=50.0)
    _, sim = simulate_episode(load_layout(layout), robot, "closest", seed=SEED)
    return live, rig, policy, sim


@pytest.mark.slow
def test_every_block_placed_without_collision_on_the_simulators_final_board(trial):
    live, rig, policy, sim = trial
    assert live.metrics.all_placed and not live.metrics.failed
    assert live.metrics.collisions == 0  # perceived contact
    assert rig.table.world.monitor.collisions == 0  # true contact
    assert live.final_state == sim.final_state == rig.table.board
    assert live.metrics.turns == sim.metrics.turns
    assert live.metrics.supportive_actions == sim.metrics.supportive_actions


@pytest.mark.slow
def test_stops_and_task_time_match_simulate(trial):
    live, _, _, sim = trial
    assert abs(live.metrics.safety_stops - sim.metrics.safety_stops) <= 1
    assert live.metrics.task_time_s == pytest.approx(sim.metrics.task_time_s, rel=0.10)


@pytest.mark.slow
def test_the_robot_only_ever_decides_on_the_true_board(trial):
    _, _, policy, _ = trial
    assert len(policy.decisions) > 0
    assert policy.wrong_boards() == 0
    assert policy.absent_blocks() == 0


@pytest.mark.slow
def test_measured_times_agree_with_the_tables_truth(trial):
    live, rig, _, _ = trial
    truth = rig.table.truth
    assert len(truth) == len(live.turns)
    for seen, true in zip(live.turns, truth, strict=True):
        assert seen.robot == true.robot and seen.human == true.human
        assert (seen.robot_done, seen.human_done) == (true.robot_done, true.human_done)
        if seen.robot_done:  # the arm's report is the world's release, to the control step
            assert seen.robot_release_s == pytest.approx(true.robot_release_s, abs=0.021)
        if seen.human_done:  # the camera sees a release after it happened, not long after
            assert 0.0 <= seen.human_release_s - true.human_release_s <= 1.0
        assert seen.end_s >= true.end_s - 1e-9
