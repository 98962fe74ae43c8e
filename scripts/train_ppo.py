"""Train the ``learned`` robot: MaskablePPO (sb3-contrib) on the project's ``RobotEnv``.

Run: ``python scripts/train_ppo.py [--steps 300000] [--layouts random:1000:1] [--seed 0]
[--out src/sharedtable/data/models/ppo_robot.zip]`` (extras ``env`` and ``learn``).

* **Environment.** :class:`~sharedtable.env.RobotEnv` on the symbolic game (``backend
  ="symbolic"``: one step is one turn, thousands of turns per second; the simulator is ~1000
  times slower), the stochastic human's choice rule as the human, episodes ending when the
  robot's blocks are placed (``terminate_on="robot"``). Each episode draws its layout from
  ``--layouts`` (default ``random:1000:1``: the tuning seed's stream, of which the tuning set
  ``random:50:1`` is the first 50; never the held-out seed 2).
* **Reward** (:class:`~sharedtable.env.RewardConfig`): ``-1`` per turn while the robot has
  blocks left (``turn_cost``, a proxy of the robot's task time: turns last about the same),
  ``-conflict_penalty`` (default 1) per turn whose two reaches conflict under the layout's
  conflict model (the proxy of a safety stop), 0 otherwise; invalid actions are masked.
* **Policy.** ``MultiInputPolicy`` (an MLP over the board, blocks, status and mask arrays),
  default MaskablePPO hyper-parameters but ``n_steps=1024``, ``batch_size=256``, seeded.

The model is saved without its optimizer state (a few MB less); it is loaded by the ``learned``
robot policy (``model_path`` option).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

DEFAULT_OUT = Path(__file__).resolve().parents[1] / "src/sharedtable/data/models/ppo_robot.zip"


class MultiLayoutRobotEnv(gym.Env):
    """A :class:`RobotEnv` whose layout is drawn from a list at every reset (same shapes)."""

    def __init__(self, layouts: list[str], conflict_penalty: float, human: str = "stochastic"):
        from sharedtable.env import RobotEnv

        self.names = layouts
        self.kwargs = dict(
            human=human,
            backend="symbolic",
            terminate_on="robot",
            reward={"turn_cost": 1.0, "conflict_penalty": conflict_penalty},
        )
        self._envs: dict[str, RobotEnv] = {}
        self.env = self._get(layouts[0])
        self.action_space = self.env.action_space
        self.observation_space = self.env.observation_space

    def _get(self, name: str):
        from sharedtable.env import RobotEnv

        if name not in self._envs:
            self._envs[name] = RobotEnv(name, **self.kwargs)
        return self._envs[name]

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        name = self.names[int(self.np_random.integers(len(self.names)))]
        self.env = self._get(name)
        return self.env.reset(seed=int(self.np_random.integers(2**31 - 1)))

    def step(self, action):
        return self.env.step(action)

    def action_masks(self) -> np.ndarray:
        return self.env.action_masks()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=300_000)
    ap.add_argument("--layouts", default="random:1000:1")
    ap.add_argument("--conflict-penalty", type=float, default=1.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = ap.parse_args()
    import torch
    from sb3_contrib import MaskablePPO

    from sharedtable.random_layout import expand

    if args.layouts.startswith("random:") and args.layouts.endswith(":2"):
        raise SystemExit("refusing to train on the held-out seed 2")
    torch.set_num_threads(1)
    env = MultiLayoutRobotEnv(expand(args.layouts), args.conflict_penalty)
    model = MaskablePPO(
        "MultiInputPolicy", env, n_steps=1024, batch_size=256, seed=args.seed, verbose=0
    )
    t0 = time.perf_counter()
    model.learn(total_timesteps=args.steps)
    model.save(args.out, exclude=["policy.optimizer"])
    print(
        f"trained {args.steps} steps in {time.perf_counter() - t0:.0f} s; saved {args.out} "
        f"({args.out.stat().st_size / 1e6:.2f} MB)"
    )


if __name__ == "__main__":
    main()
