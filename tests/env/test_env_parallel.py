"""The PettingZoo parallel environment (symbolic backend)."""

from __future__ import annotations

import numpy as np
import pytest
from env_helpers import LAYOUTS, drive_parallel
from pettingzoo.test import parallel_api_test

from sharedtable.board import Owner
from sharedtable.env import METRIC_KEYS, RewardConfig, parallel_env
from sharedtable.errors import SharedTableError
from sharedtable.game import play


@pytest.mark.parametrize("name", LAYOUTS)
def test_parallel_api(name):
    parallel_api_test(parallel_env(name, max_turns=60), num_cycles=200)


def _rollout(seed: int, name: str = "hard", turns: int = 60):
    env = parallel_env(name, max_turns=turns)
    obs, infos = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    trace = [(obs, infos)]
    while env.agents:
        acts = {a: int(rng.choice(np.flatnonzero(obs[a]["action_mask"]))) for a in env.agents}
        out = env.step(acts)
        obs = out[0]
        trace.append(out)
    return trace


def _same(a, b) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, tuple | list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and np.array_equal(a, b)
    return a == b


def test_same_seed_same_rollout():
    assert _same(_rollout(7), _rollout(7))
    assert not _same(_rollout(7), _rollout(8))


def test_spaces_and_reset_infos():
    env = parallel_env("fig2")
    obs, infos = env.reset(seed=0)
    assert env.agents == ["robot", "human"]
    for a in env.agents:
        space = env.observation_space(a)
        assert space.contains(obs[a])
        assert obs[a]["action_mask"][0] == 1
        assert obs[a]["action_mask"].dtype == np.int8
        assert obs[a]["observation"].shape == (4, 7, 15)
        assert infos[a]["metrics"]["turns"] == 0 and infos[a]["invalid_action"] is False
    assert env.action_space("robot").n == 1 + 2 + 2 * 105


def test_invalid_action_is_idle_and_reported():
    env = parallel_env("hard")
    obs, _ = env.reset(seed=0)
    bad = int(np.flatnonzero(obs["robot"]["action_mask"] == 0)[0])
    before = env.board
    _, rew, _, _, infos = env.step({"robot": bad, "human": 0})
    assert env.board == before
    assert infos["robot"]["invalid_action"] is True
    assert infos["human"]["invalid_action"] is False
    assert infos["robot"]["robot_action"].is_idle
    assert rew["robot"] == -1.0
    _, _, _, _, infos = env.step({"robot": 10**6, "human": 0})
    assert infos["robot"]["invalid_action"] is True and env.board == before


def test_strict_raises_and_keeps_board():
    env = parallel_env("hard", strict=True)
    obs, _ = env.reset(seed=0)
    bad = int(np.flatnonzero(obs["robot"]["action_mask"] == 0)[0])
    before = env.board
    with pytest.raises(SharedTableError, match="infeasible action"):
        env.step({"robot": bad, "human": 0})
    with pytest.raises(SharedTableError, match="out of range"):
        env.step({"robot": -1, "human": 0})
    with pytest.raises(SharedTableError, match="no action"):
        env.step({"robot": 0})
    assert env.board == before and env.core.turns == 0


def test_unknown_layout_backend_and_reward_key():
    with pytest.raises(SharedTableError):
        parallel_env("nope")
    with pytest.raises(SharedTableError, match="unknown engine"):
        parallel_env("fig2", backend="quantum")
    with pytest.raises(SharedTableError, match="unknown reward key"):
        parallel_env("fig2", reward={"bogus": 1})
    with pytest.raises(SharedTableError, match="render_mode"):
        parallel_env("fig2", render_mode="ascii")


def test_termination_removes_agent_and_rewards_stop():
    env = parallel_env("fig2", max_turns=50)
    info = drive_parallel(env, "task-oriented", "closest", seed=3, max_turns=50)
    assert info["metrics"]["all_placed"] and env.agents == []
    # replay to see who finished first and check the rewards afterwards
    env.reset(seed=3)
    tables = env.tables
    returns = {"robot": 0.0, "human": 0.0}
    while env.agents:
        acts = {}
        for a in env.agents:
            t = tables[a]
            own = [k for k in range(1, t.support_offset) if env.core.mirror.masks[Owner(a)][k]]
            acts[a] = own[0] if own else 0
        _, rew, term, trunc, _ = env.step(acts)
        for a, r in rew.items():
            returns[a] += r
            assert r <= 0
        for a in term:
            if term[a]:
                assert a not in env.agents and not trunc[a]
    # fig2: each agent has two blocks and no obstacles for its own task moves
    assert returns["robot"] <= -2 and returns["human"] <= -2


def test_truncation():
    env = parallel_env("hard", max_turns=3)
    env.reset(seed=0)
    for _ in range(3):
        _, _, term, trunc, infos = env.step({"robot": 0, "human": 0})
    assert trunc == {"robot": True, "human": True} and term == {"robot": False, "human": False}
    assert env.agents == [] and infos["robot"]["metrics"]["turns"] == 3
    with pytest.raises(SharedTableError):
        env.step({})


def test_reward_config():
    env = parallel_env(
        "hard", reward=RewardConfig(turn_cost=2.0, conflict_penalty=0.0, shared=True)
    )
    env.reset(seed=0)
    _, rew, *_ = env.step({"robot": 0, "human": 0})
    assert rew == {"robot": -2.0, "human": -2.0}
    env = parallel_env("hard", reward={"conflict_penalty": 3.0, "place_bonus": 1.0})
    env.reset(seed=0)
    _, rew, _, _, infos = env.step({"robot": 0, "human": 1})
    assert infos["human"]["human_done"] and rew["human"] == -1.0 + 1.0


@pytest.mark.parametrize("name", LAYOUTS)
@pytest.mark.parametrize("robot", ["supportive", "task-oriented"])
def test_parallel_reproduces_native_play(name, robot, env_layouts):
    from sharedtable.conflicts import ConflictModel
    from sharedtable.policies import make_human_policy, make_robot_policy

    layout = env_layouts[name]
    model = ConflictModel.for_layout(layout)
    supportive = 0
    for seed in (0, 1, 2):
        native = play(
            layout.state,
            make_robot_policy(robot, model),
            make_human_policy("closest", model),
            model,
            np.random.default_rng(seed),
            max_turns=200,
        ).metrics.as_dict(METRIC_KEYS)
        env = parallel_env(layout, max_turns=200)
        info = drive_parallel(env, robot, "closest", seed=seed, max_turns=200)
        assert info["metrics"] == native
        supportive += native["supportive_actions"]
    if robot == "supportive" and name != "fig2":
        assert supportive > 0  # the comparison exercises the supportive indices


def test_global_state_for_centralised_critics():
    env = parallel_env("hard", max_turns=20)
    env.reset(seed=0)
    s = env.state()
    assert env.state_space.contains(s) and s.dtype == np.float32
    n_board = 4 * 7 * 15
    assert s[-3:].tolist() == [6.0, 6.0, 0.0]
    before = s.copy()
    obs = env.step({a: 1 for a in env.agents})[0]
    after = env.state()
    assert env.state_space.contains(after) and not np.array_equal(before, after)
    assert np.array_equal(after[:n_board], obs["robot"]["observation"].ravel())


def test_gymnasium_makes_the_env_by_module_prefix_in_a_fresh_interpreter():
    import subprocess
    import sys

    code = (
        "import gymnasium\n"
        "env = gymnasium.make('sharedtable.env:sharedtable/SharedTable-hard-v0')\n"
        "obs, _ = env.reset(seed=0)\n"
        "print(env.spec.id, sorted(obs))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == (
        "sharedtable/SharedTable-hard-v0 ['action_mask', 'blocks', 'observation', 'status']"
    )
