"""Drive the paper's supportive robot and the closest-first human through the env.

Each turn the scripted policies' :class:`~sharedtable.actions.Action` objects are translated to
action indices with the env's action tables (``env.tables[agent].index(action)``), in the order
of :func:`sharedtable.game.play` (robot first, then human, one shared ``rng``; an agent that is
done does not act). The env's metrics equal ``play()``'s for the same seed.

Usage: ``python examples/env_supportive_policy.py [--layout hard] [--seed 0] [--robot supportive]``
"""

from __future__ import annotations

import argparse

import numpy as np

from sharedtable.conflicts import ConflictModel
from sharedtable.env import METRIC_KEYS, parallel_env
from sharedtable.game import play
from sharedtable.layout import load_layout
from sharedtable.policies import make_human_policy, make_robot_policy


def run_env(layout, robot_name: str, seed: int, max_turns: int) -> dict:
    """Play the scripted policies through the parallel env; returns the final metrics."""
    env = parallel_env(layout, max_turns=max_turns)
    model = ConflictModel.for_layout(env.core.layout)
    robot, human = make_robot_policy(robot_name, model), make_human_policy("closest", model)
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    robot.reset(env.board)
    human.reset(env.board)
    metrics = env.core.reset_info()["metrics"]
    while env.agents:
        state = env.board
        actions = {}
        if "robot" in env.agents:
            actions["robot"] = env.tables["robot"].index(robot.act(state, rng))
        if "human" in env.agents:
            actions["human"] = env.tables["human"].index(human.act(state, rng))
        _, _, _, _, infos = env.step(actions)
        metrics = next(iter(infos.values()))["metrics"]
    return metrics


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--layout", default="hard")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--robot", default="supportive", choices=["supportive", "task-oriented"])
    p.add_argument("--max-turns", type=int, default=200)
    args = p.parse_args()

    layout = load_layout(args.layout)
    model = ConflictModel.for_layout(layout)
    native = play(
        layout.state,
        make_robot_policy(args.robot, model),
        make_human_policy("closest", model),
        model,
        np.random.default_rng(args.seed),
        max_turns=args.max_turns,
    ).metrics.as_dict(METRIC_KEYS)
    env_metrics = run_env(layout, args.robot, args.seed, args.max_turns)
    print(f"layout {args.layout}, robot {args.robot}, human closest, seed {args.seed}")
    print(f"{'metric':<20}{'play()':>10}{'env':>10}")
    for k, v in native.items():
        print(f"{k:<20}{v!s:>10}{env_metrics[k]!s:>10}")
    same = native == env_metrics
    print("identical" if same else "DIFFERENT")
    raise SystemExit(0 if same else 1)


if __name__ == "__main__":
    main()
