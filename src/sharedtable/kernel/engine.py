"""The engine protocol: what executes a turn (symbolic game, simulator, live robot).

An engine owns the board as it really is and a clock. The episode loop
(:func:`~sharedtable.kernel.episode.run_episode`) asks it for the board the agents see
(:meth:`Engine.observe`), lets both agents choose, and hands the joint action to
:meth:`Engine.step`, which returns the :class:`~sharedtable.kernel.turn.TurnOutcome`.

An engine may be driven by a simulated clock (symbolic game, simulator: ``step`` returns when
the turn is computed) or by sensors and a wall clock (the live robot: ``step`` returns when the
camera sees both agents done). An engine whose human is a real person (the live robot, the
in-browser task) accepts ``human=None`` and reports the action it observed in the outcome;
simulated engines need the human's action.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

from sharedtable.actions import Action
from sharedtable.board import BoardState
from sharedtable.kernel.turn import TurnOutcome
from sharedtable.registry import Registry


@runtime_checkable
class Engine(Protocol):
    """What every engine provides."""

    name: str
    timed: bool  # turns have durations in seconds (the symbolic game's do not)

    @property
    def time_s(self) -> float:
        """[s] the engine's clock (0 for an untimed engine)."""

    def reset(self, seed: int | None = None) -> BoardState:
        """Back to the initial board at time zero; ``seed`` seeds the engine's own randomness
        (planners, a simulated human's motion). Returns the initial board."""

    def observe(self) -> BoardState:
        """The board the agents see now (for the live engine: the filtered perceived board)."""

    def step(self, robot: Action, human: Action | None) -> TurnOutcome:
        """Execute one turn of a joint action on the board of :meth:`observe`."""

    def diagnostics(self) -> dict[str, Any]:
        """Engine-specific figures beyond the kernel's metrics (e.g. the simulator's replans
        and planning time); empty when there are none."""


ENGINES: Registry = Registry("engine")
ENGINES.register_lazy(
    "symbolic", "sharedtable.game:SymbolicEngine", help="the symbolic game (no arms, no clock)"
)
ENGINES.register_lazy(
    "sim", "sharedtable.sim.world:World", help="two planar 2-link arms, planners, safety stops"
)
ENGINES.register_lazy(
    "live",
    "sharedtable.live.engine:LiveEngine",
    help="camera, perception, a robot backend and a person, on a clock (sharedtable live)",
)


def make_engine(name: str, layout, **options: Any) -> Engine:
    """A registered engine by name, on ``layout`` (``options`` go to its constructor)."""
    return ENGINES.get(name)(layout, **options)
