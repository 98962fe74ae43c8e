"""Helpers of the live-loop tests: a trial whose robot policy is watched against the truth."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sharedtable.actions import Action, is_feasible
from sharedtable.board import BoardState, Owner
from sharedtable.conflicts import ConflictModel
from sharedtable.kernel.episode import Episode, run_episode
from sharedtable.layout import load_layout
from sharedtable.live.rig import LiveRig, synthetic_rig
from sharedtable.policies import make_robot_policy


@dataclass
class Watched:
    """A robot policy that records, at every decision, what it saw and what was true."""

    inner: object
    truth: object  # () -> the true board
    decisions: list[tuple[BoardState, BoardState, Action]] = field(default_factory=list)
    name: str = "watched"

    def reset(self, state: BoardState) -> None:
        self.inner.reset(state)

    def act(self, state: BoardState, rng: np.random.Generator) -> Action:
        action = self.inner.act(state, rng)
        self.decisions.append((state, self.truth(), action))
        return action

    def wrong_boards(self) -> int:
        return sum(seen != true for seen, true, _ in self.decisions)

    def absent_blocks(self) -> int:
        """Decisions naming a block that is not where the action says, on the true board."""
        return sum(
            not a.is_idle and not is_feasible(true, a, Owner.ROBOT) for _, true, a in self.decisions
        )


def watched_trial(
    layout: str, robot: str, seed: int = 0, on_rig=None, on_turn=None, **rig_options
) -> tuple[Episode, LiveRig, Watched]:
    """One synthetic closed-loop trial with a :class:`Watched` robot policy (``on_rig`` is
    called with the rig before the trial starts, ``on_turn`` with each turn's outcome)."""
    lay = load_layout(layout)
    rig = synthetic_rig(lay, seed=seed, **rig_options)
    if on_rig is not None:
        on_rig(rig)
    policy = Watched(
        make_robot_policy(robot, ConflictModel.for_layout(lay)), lambda: rig.table.board
    )
    try:
        episode = run_episode(
            rig.engine, policy, None, np.random.default_rng(seed), on_turn=on_turn
        )
    finally:
        rig.close()
    return episode, rig, policy
