"""Simulated humans: a choice rule (which block next) and a motion timing model.

``closest``
    The paper's simulated human (Sec. V): task-oriented, the closest block first, no delay, no
    speed variability. Deterministic.
``stochastic`` (the default of the experiments)
    The same task, with four modelling choices (``docs/simulation.md``, *The simulated human*).
    None of their values was measured for this task; each is this project's assumption, and
    the ``human-sensitivity`` experiment sweeps each over its range (``docs/reproduction.md``):

    * *choice noise*: a Boltzmann ("noisy-rational") choice over reach distance,
      ``P(b) ~ exp(-(d_b - d_min) / temperature_m)``. The model form is the standard one of
      inverse planning and of HRI (Baker, Saxe & Tenenbaum 2009, *Cognition* 113: 329-349);
      its temperature, 0.03 m, is an assumption (a block 6 cm farther than the nearest is
      chosen with relative weight e^-2 = 0.14). Swept: 0, 0.015, 0.03, 0.06 m.
    * *reaction delay* before each reach (the turn's start to movement onset): lognormal, mean
      0.30 s, sd 0.08 s. An assumption of the order of visual reaction times (simple ones about
      0.2 s, Luce 1986, *Response Times*; choice ones longer, growing with the log of the
      number of alternatives, Hick 1952, *Q. J. Exp. Psychol.* 4: 11-26), although the task is
      self-paced and no study timed this pause. Swept: 0, 0.15, 0.30, 0.45 s (sd 0.267 x mean).
    * *speed variability* per motion (reach, carry, retract): a lognormal speed factor with
      mean 1 and coefficient of variation 0.10. Repeated aimed movements do vary (Schmidt et
      al. 1979, *Psychological Review* 86: 415-451, relate that variability to the movements'
      force and duration: impulse-variability theory); the 0.10 is an assumption, not a value
      of theirs. Swept: 0, 0.05, 0.10, 0.20.
    * *a plausible elbow*: the arm's first joint is limited to ``|q1| <= pi/2 + 0.15`` (the
      elbow at most 5.5 cm behind the shoulder line); the paper's arm model lets it swing
      behind the body for far cells and the slots. The shoulder can do that (horizontal
      abduction behind the frontal plane), so the rule is a posture preference assumed by
      this project, not an anatomical limit, and no measured value backs its margin. Swept:
      on and off. Of the four it changes the results most (``docs/reproduction.md``).

Every human model is a :class:`~sharedtable.policies.base.HumanPolicy`: a choice rule and the
:class:`~sharedtable.policies.timing.HumanTiming` of its motions, which the engines with arms read
(the symbolic game uses only the choice rule).
"""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from sharedtable.actions import IDLE, Action, task_action
from sharedtable.board import Block, BoardState, Owner
from sharedtable.conflicts import ConflictModel
from sharedtable.policies.timing import HumanTiming


class _DistanceRanking:
    """Distance [m] from the human arm's base to a block's cell centre, and the tie order."""

    def __init__(self, model: ConflictModel) -> None:
        self.geometry = model.geometry
        self._base = np.array(model.geometry.arm(Owner.HUMAN).base_xy)
        self._rounded: dict = {}  # location -> its distance rounded to 1e-9 m (fixed geometry)

    def distance(self, block: Block) -> float:
        """[m] from the human's base to the block."""
        return float(np.hypot(*(self.geometry.location_xy(block.location) - self._base)))

    def ranked(self, state: BoardState) -> list[tuple[float, Block]]:
        """The human's blocks still on the grid, nearest first (ties: row, column, id)."""
        todo = [b for b in state.unplaced(Owner.HUMAN) if b.cell is not None]
        rounded = self._rounded
        keyed = []
        for b in todo:
            d = rounded.get(b.location)
            if d is None:
                d = rounded[b.location] = round(self.distance(b), 9)
            keyed.append((d, b))
        return sorted(keyed, key=lambda kb: (kb[0], kb[1].cell.row, kb[1].cell.col, kb[1].id))


class ClosestFirstHuman(_DistanceRanking):
    """Moves its own blocks to their slots, the closest first (the paper's simulated human).

    Distance: Euclidean, in metres, from the human arm's base to the block's cell centre.
    Ties (equal to 1e-9 m): the lower row, then the lower column, then the block id.
    Deterministic: the ``rng`` is not used, and its motions have no timing noise.
    """

    name = "closest"

    class Options(BaseModel):
        """The closest-first human has no options."""

        model_config = ConfigDict(extra="forbid", frozen=True)

    timing = HumanTiming()

    def __init__(self, model: ConflictModel, options: Options | None = None) -> None:
        super().__init__(model)
        self.options = options or self.Options()

    def reset(self, state: BoardState) -> None:
        pass

    def act(self, state: BoardState, rng: np.random.Generator) -> Action:
        ranked = self.ranked(state)
        return task_action(ranked[0][1]) if ranked else IDLE


class StochasticOptions(BaseModel):
    """Parameters of the stochastic human (each an assumption, swept by the
    ``human-sensitivity`` experiment; see the module docstring)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    temperature_m: float = Field(
        0.03, ge=0, le=10, description="Boltzmann choice temperature over reach distance [m]"
    )
    reaction_mean_s: float = Field(0.30, ge=0, le=10, description="mean reaction delay [s]")
    reaction_sd_s: float = Field(0.08, ge=0, le=10, description="sd of the reaction delay [s]")
    speed_cv: float = Field(0.10, ge=0, le=1, description="CV of the per-motion speed factor")
    elbow_in_front: bool = Field(True, description="the elbow stays in front of the body")


class StochasticHuman(_DistanceRanking):
    """A noisy-rational, variably timed human (see the module docstring)."""

    name = "stochastic"

    Options = StochasticOptions

    def __init__(self, model: ConflictModel, options: StochasticOptions | None = None) -> None:
        super().__init__(model)
        self.options = o = options or StochasticOptions()
        self.timing = HumanTiming(o.reaction_mean_s, o.reaction_sd_s, o.speed_cv, o.elbow_in_front)

    def reset(self, state: BoardState) -> None:
        pass

    def act(self, state: BoardState, rng: np.random.Generator) -> Action:
        ranked = self.ranked(state)
        if not ranked:
            return IDLE
        tau = self.options.temperature_m
        if tau == 0.0 or len(ranked) == 1:
            return task_action(ranked[0][1])
        d = np.array([dist for dist, _ in ranked])
        w = np.exp(-(d - d[0]) / tau)
        return task_action(ranked[int(rng.choice(len(ranked), p=w / w.sum()))][1])
