"""The sim backend: the env over the simulator engine of the turn kernel."""

from __future__ import annotations

import numpy as np
import pytest
from env_helpers import drive_parallel
from pettingzoo.test import parallel_api_test

from sharedtable.conflicts import ConflictModel
from sharedtable.env import RobotEnv, parallel_env
from sharedtable.kernel import run_episode
from sharedtable.layout import load_layout
from sharedtable.policies import make_human_policy, make_robot_policy
from sharedtable.sim.world import World


def test_sim_parallel_api_short():
    parallel_api_test(parallel_env("fig2", backend="sim", max_turns=4), num_cycles=4)


@pytest.mark.parametrize("name", ["fig2", "hard"])
def test_sim_backend_matches_world_run_episode(name):
    layout = load_layout(name)
    model = ConflictModel.for_layout(layout)
    seed = 0
    env = parallel_env(name, backend="sim", max_turns=200)
    info = drive_parallel(env, "supportive", "closest", seed=seed, max_turns=200)
    # the same turns on a bare World (its seed is the env's derived backend seed)
    w = World(layout, seed=env.core.engine.seed)
    ref = run_episode(
        w,
        make_robot_policy("supportive", model),
        make_human_policy("closest", model),
        np.random.default_rng(seed),
    ).metrics
    sim = info["sim_metrics"]
    assert info["metrics"]["turns"] == ref.turns
    assert info["metrics"]["all_placed"] == ref.all_placed
    assert sim["supportive_actions"] == ref.supportive_actions
    assert sim["contentions"] == ref.contentions
    assert info["time_s"] == pytest.approx(w.time_s)


def test_sim_reward_uses_seconds_and_is_deterministic():
    def run():
        env = RobotEnv("fig2", backend="sim", max_turns=10)
        obs, _ = env.reset(seed=1)
        out = []
        for _ in range(3):
            t = env.table
            a = next((k for k in range(1, t.support_offset) if obs["action_mask"][k]), 0)
            obs, r, term, trunc, info = env.step(a)
            out.append((r, info["duration_s"], info["time_s"]))
            assert r == pytest.approx(-info["duration_s"] - 0.5 * info["conflict"])
            if term or trunc:
                break
        return out

    a = run()
    assert a == run()
    assert a[0][1] > 0
