"""The Gymnasium single-robot environment and its registration."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from env_helpers import LAYOUTS
from gymnasium.utils.env_checker import check_env

import sharedtable.env as senv
from sharedtable.conflicts import ConflictModel
from sharedtable.errors import SharedTableError
from sharedtable.game import play
from sharedtable.policies import make_human_policy, make_robot_policy


@pytest.mark.parametrize("name", LAYOUTS)
def test_check_env(name):
    check_env(senv.RobotEnv(name), skip_render_check=True)


def test_registered_ids_make():
    assert set(senv.BUILTIN_LAYOUTS) == {"fig2", "easy", "hard"}
    for env_id, name in zip(senv.ENV_IDS, senv.BUILTIN_LAYOUTS, strict=True):
        env = gymnasium.make(env_id)
        obs, info = env.reset(seed=0)
        assert env.unwrapped.core.layout.name == name
        assert env.observation_space.contains(obs)
        env.close()
    env = gymnasium.make("sharedtable/SharedTable-hard-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8


def _rollout(seed: int):
    env = senv.RobotEnv("hard", max_turns=40)
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed + 100)
    out = [(obs, info)]
    done = False
    while not done:
        a = int(rng.choice(np.flatnonzero(obs["action_mask"])))
        obs, r, term, trunc, info = env.step(a)
        out.append((obs, r, term, trunc, info))
        done = term or trunc
    return out


def test_same_seed_same_rollout():
    a, b = _rollout(5), _rollout(5)
    assert len(a) == len(b)
    for x, y in zip(a, b, strict=True):
        for u, v in zip(x, y, strict=True):
            if isinstance(u, dict) and "action_mask" in u:
                assert all(np.array_equal(u[k], v[k]) for k in u)
            else:
                assert u == v


@pytest.mark.parametrize("name", LAYOUTS)
@pytest.mark.parametrize("robot_name", ["supportive", "task-oriented"])
def test_robot_env_reproduces_native_play(name, robot_name):
    env = senv.RobotEnv(name, human="closest", max_turns=200)
    model = env.core.model
    for seed in (0, 1, 2):
        native = play(
            env.core.layout.state,
            make_robot_policy(robot_name, model),
            make_human_policy("closest", model),
            model,
            np.random.default_rng(seed),
            max_turns=200,
        ).metrics.as_dict(senv.METRIC_KEYS)
        robot = make_robot_policy(robot_name, ConflictModel.for_layout(env.core.layout))
        obs, info = env.reset(seed=seed)
        robot.reset(env.board)
        done = False
        while not done:
            if env.core.left(senv.spaces.Owner.ROBOT):
                a = env.table.index(robot.act(env.board, env.np_random))
            else:
                a = 0
            assert obs["action_mask"][a] == 1
            obs, r, term, trunc, info = env.step(a)
            done = term or trunc
        assert info["metrics"] == native


def test_terminate_on_robot_and_bad_args():
    env = senv.RobotEnv("fig2", terminate_on="robot")
    env.reset(seed=0)
    term = False
    for _ in range(20):
        t = env.table
        a = next((k for k in range(1, t.support_offset) if env.action_masks()[k]), 0)
        _, _, term, trunc, _ = env.step(a)
        if term or trunc:
            break
    assert term and env.core.left(senv.spaces.Owner.ROBOT) == 0
    with pytest.raises(SharedTableError):
        senv.RobotEnv("fig2", terminate_on="never")
    with pytest.raises(SharedTableError, match="unknown human policy"):
        senv.RobotEnv("fig2", human="telepath")


def test_strict_robot_env():
    env = senv.RobotEnv("hard", strict=True)
    obs, _ = env.reset(seed=0)
    bad = int(np.flatnonzero(obs["action_mask"] == 0)[0])
    with pytest.raises(SharedTableError):
        env.step(bad)
