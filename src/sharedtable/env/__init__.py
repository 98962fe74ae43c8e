"""Reinforcement-learning environments of the shared-table game (extra ``env``).

* :func:`parallel_env` / :class:`SharedTableParallelEnv`: PettingZoo ``ParallelEnv`` with agents
  ``"robot"`` and ``"human"`` (one step = one turn).
* :class:`RobotEnv`: Gymnasium ``Env`` for one learning robot against a scripted human.
* Gymnasium ids ``sharedtable/SharedTable-{fig2,easy,hard}-v0`` (RobotEnv) are registered on
  import of this package. Gymnasium 1.x has no plugin entry points any more (removed in 1.0),
  so without importing this package first use its module prefix, which Gymnasium imports:
  ``gymnasium.make("sharedtable.env:sharedtable/SharedTable-hard-v0")``.

Modules: ``spaces`` (action table, observation encoding), ``rewards``, ``core`` (the episode
both envs share, over an engine of the turn kernel: ``backend="symbolic"`` or ``"sim"``),
``parallel``, ``single``, ``render``. Everything is documented in ``docs/env.md``.
"""

from __future__ import annotations

import re

import gymnasium

from sharedtable.env.core import METRIC_KEYS, EnvCore
from sharedtable.env.parallel import SharedTableParallelEnv, parallel_env
from sharedtable.env.rewards import RewardConfig
from sharedtable.env.single import RobotEnv
from sharedtable.env.spaces import AGENTS, ActionTable
from sharedtable.layout import builtin_names

# Every built-in layout but the kept earlier versions (``easy-v0``: a "-v0" in an env id's name
# would read as its version).
BUILTIN_LAYOUTS = tuple(n for n in builtin_names() if not re.search(r"-v\d+$", n))
ENV_IDS = tuple(f"sharedtable/SharedTable-{name}-v0" for name in BUILTIN_LAYOUTS)


def register_envs() -> None:
    """Register the RobotEnv ids with Gymnasium (idempotent)."""
    for name, env_id in zip(BUILTIN_LAYOUTS, ENV_IDS, strict=True):
        if env_id not in gymnasium.registry:
            gymnasium.register(
                id=env_id, entry_point="sharedtable.env.single:RobotEnv", kwargs={"layout": name}
            )


register_envs()

__all__ = [
    "AGENTS",
    "BUILTIN_LAYOUTS",
    "ENV_IDS",
    "METRIC_KEYS",
    "ActionTable",
    "EnvCore",
    "RewardConfig",
    "RobotEnv",
    "SharedTableParallelEnv",
    "parallel_env",
    "register_envs",
]
