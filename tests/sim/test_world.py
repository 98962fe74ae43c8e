import pytest

from sharedtable.board import Cell, Owner, Slot
from sharedtable.geometry import arm_clearance as clearance
from sharedtable.sim.config import SimConfig, load_config
from sharedtable.sim.world import simulate_episode


def episode(layout, robot, planner="exact", seed=0, config=None):
    """The world after a seeded episode and the episode's metrics."""
    world, ep = simulate_episode(layout, robot, "closest", planner, seed, config)
    return world, ep.metrics


@pytest.mark.parametrize("name", ["easy", "hard"])
@pytest.mark.parametrize("robot", ["task-oriented", "supportive"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_episodes_finish_without_collision(layouts, name, robot, seed):
    w, m = episode(layouts[name], robot, seed=seed)
    assert not m.failed and m.all_placed
    assert m.collisions == 0
    assert w.state.done()
    assert m.task_time_s == max(m.robot_time_s, m.human_time_s) > 0
    assert 0 <= m.human_idle_ratio < 1
    if robot == "task-oriented":
        assert m.supportive_actions == 0


@pytest.mark.parametrize("planner", ["ompl-rrtstar", "ompl-rrtconnect"])
@pytest.mark.parametrize("name", ["easy", "hard"])
def test_ompl_episodes_finish(layouts, planner, name):
    for robot in ("task-oriented", "supportive"):
        _, m = episode(layouts[name], robot, planner=planner, seed=0)
        assert not m.failed and m.all_placed and m.collisions == 0


def test_same_seed_same_metrics_different_seeds_differ(layouts):
    a = episode(layouts["hard"], "task-oriented", seed=5)[1].as_dict()
    b = episode(layouts["hard"], "task-oriented", seed=5)[1].as_dict()
    assert a == b
    times = {episode(layouts["hard"], "task-oriented", seed=s)[1].task_time_s for s in range(6)}
    assert len(times) > 1


def test_rest_invariant_no_deadlock_from_rest(layouts):
    """Robot posed at any cell vs human at rest (and the reverse) are farther apart than the
    resume distance, so a stopped robot can always resume once the human rests."""
    cfg = SimConfig()
    g = layouts["hard"].geometry
    rob, hum = g.arm(Owner.ROBOT), g.arm(Owner.HUMAN)
    rest_r, rest_h = g.rest_configuration(Owner.ROBOT), g.rest_configuration(Owner.HUMAN)
    locs = [Cell(r, c) for r in range(g.rows) for c in range(g.cols)]
    for loc in locs:
        for q in rob.ik(g.cell_xy(loc)):
            assert clearance(rob, q, hum, rest_h) > cfg.resume_distance_m, loc
    for loc in locs + [Slot(k + 1) for k in range(len(g.slot_columns))]:
        for q in hum.ik(g.location_xy(loc)):
            assert clearance(rob, rest_r, hum, q) > cfg.resume_distance_m, loc


def test_time_limit_reports_failure(layouts):
    _, m = episode(layouts["hard"], "supportive", config=SimConfig(max_episode_s=3.0))
    assert m.failed and not m.all_placed


def test_config_validation_and_overrides(tmp_path):
    from sharedtable.errors import SharedTableError

    p = tmp_path / "sim.toml"
    p.write_text("[sim]\nrobot_joint_speed_rad_s = 2.0\n")
    cfg = load_config(p, ["stop_distance_m=0.04"])
    assert cfg.robot_joint_speed_rad_s == 2.0 and cfg.stop_distance_m == 0.04
    with pytest.raises(SharedTableError, match="resume_distance_m"):
        load_config(None, ["stop_distance_m=0.5"])
    with pytest.raises(SharedTableError, match="not found"):
        load_config(tmp_path / "none.toml")
    with pytest.raises(SharedTableError, match="key=value"):
        load_config(None, ["nonsense"])
