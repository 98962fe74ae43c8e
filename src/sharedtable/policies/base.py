"""The policy interface and the name registries (``--robot NAME``, ``--human NAME``)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

from sharedtable.actions import Action
from sharedtable.board import BoardState
from sharedtable.conflicts import ConflictModel
from sharedtable.registry import Registry


class Policy(Protocol):
    """What every robot and human policy provides."""

    name: str

    def reset(self, state: BoardState) -> None:
        """Prepare for an episode starting in ``state``."""

    def act(self, state: BoardState, rng: np.random.Generator) -> Action:
        """An action feasible on ``state`` (``IDLE`` when there is none)."""


PolicyFactory = Callable[[ConflictModel], Policy]
ROBOT_POLICIES: Registry[PolicyFactory] = Registry("robot policy")
HUMAN_POLICIES: Registry[PolicyFactory] = Registry("human policy")


def register(registry: Registry[PolicyFactory], name: str):
    """Class decorator: make ``cls(model)`` available under ``name`` (``cls.name`` is set)."""

    def deco(cls):
        registry.register(name, cls)
        cls.name = name
        return cls

    return deco


def make_robot_policy(name: str, model: ConflictModel) -> Policy:
    """A registered robot policy by name (``task-oriented``, ``supportive``)."""
    return ROBOT_POLICIES.get(name)(model)


def make_human_policy(name: str, model: ConflictModel) -> Policy:
    """A registered human policy by name (``closest``)."""
    return HUMAN_POLICIES.get(name)(model)
