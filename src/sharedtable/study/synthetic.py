"""Synthetic trial logs in the study schema, to try the analysis chain without a study.

The data are **synthetic**: every row carries ``synthetic = true`` and the report says so.
The generative model is deliberately simple (participant random intercepts, normal noise,
Poisson counts, rounded and clipped Likert answers); its defaults mimic the direction and rough
size of the paper's findings, and every effect can be set, or all zeroed with
:meth:`SyntheticEffects.none` to study false positives.

All randomness comes from the ``numpy.random.Generator`` passed in.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

import numpy as np

from sharedtable.errors import SharedTableError
from sharedtable.study.schema import INDIVIDUAL_ITEMS, ROBOTS, SCALE_ITEMS, SCENARIOS

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

# Baselines (task-oriented robot, easy scenario) and noise levels of the model.
ROBOT_TIME_BASE_S = 163.0
ROBOT_TIME_SD_S = 6.0
HUMAN_TIME_BASE_S = 60.0
HUMAN_TIME_PARTICIPANT_SD = 0.15  # log scale
HUMAN_TIME_SD = 0.10  # log scale
IDLE_BASE = 0.20
IDLE_PARTICIPANT_SD = 0.04
IDLE_SD = 0.04
STOPS_BASE = 1.0
PROFICIENCY_BASE = 3.5
PROFICIENCY_PARTICIPANT_SD = 0.6
PROFICIENCY_TRIAL_SD = 0.3
ITEM_SD = 0.8
REVERSED_SCALE = (False, False, False, True, True)
EXCLUSION_REASONS = ("synthetic: robot failure", "synthetic: did not follow directions")


@dataclass(frozen=True)
class SyntheticEffects:
    """True effects of the generator (robot effects are supportive - task-oriented).

    Attributes:
        robot_time_s: Robot task time difference, seconds (paper: about +46 s).
        human_time_s: Human task time difference, seconds, both scenarios.
        human_time_scenario_s: Human task time, hard - easy, seconds.
        idle_robot: Human idle ratio difference.
        idle_scenario: Human idle ratio, hard - easy.
        stops_scenario: Expected safety stops, hard - easy (task-oriented robot).
        stops_hard: Expected safety stops difference in the hard scenario.
        proficiency_easy: Proficiency (scale points) difference in the easy scenario.
        proficiency_hard: Proficiency difference in the hard scenario.
        difficulty: Raw effort answer I2, hard - easy (before recoding).
        attention: Attention answer I3, hard - easy.
    """

    robot_time_s: float = 46.0
    human_time_s: float = -5.0
    human_time_scenario_s: float = 8.0
    idle_robot: float = 0.06
    idle_scenario: float = 0.04
    stops_scenario: float = 2.0
    stops_hard: float = -2.0
    proficiency_easy: float = 0.0
    proficiency_hard: float = 1.0
    difficulty: float = 1.5
    attention: float = 1.0

    @classmethod
    def none(cls) -> SyntheticEffects:
        """Every effect zero: the null hypothesis of every test is true."""
        return cls(**{f.name: 0.0 for f in fields(cls)})


def _likert(latent: np.ndarray, rng: np.random.Generator, sd: float) -> np.ndarray:
    noisy = latent + rng.normal(0.0, sd, size=latent.shape)
    return np.clip(np.rint(noisy), 1, 5)


def simulate(
    n: int, rng: np.random.Generator, effects: SyntheticEffects | None = None
) -> dict[str, np.ndarray]:
    """Draw the measures of ``n`` participants as ``(n, robot, scenario)`` arrays.

    Args:
        n: Number of participants (at least 1).
        rng: Seeded generator.
        effects: True effects (defaults: :class:`SyntheticEffects`).

    Returns:
        One ``(n, 2, 2)`` float array per schema measure column (``safety_stops``,
        ``robot_time_s``, ..., ``q1``..``q5`` as answered, i.e. reversed items not recoded,
        ``i1``..``i5``), indexed ``[participant, robot, scenario]`` in the order of
        :data:`~sharedtable.study.schema.ROBOTS` and ``SCENARIOS``.
    """
    if n < 1:
        raise SharedTableError(f"need at least 1 participant, got {n}")
    e = effects or SyntheticEffects()
    shape = (n, len(ROBOTS), len(SCENARIOS))
    supportive = np.zeros(shape)
    supportive[:, 1, :] = 1.0
    hard = np.zeros(shape)
    hard[:, :, 1] = 1.0

    def person(sd: float) -> np.ndarray:
        return rng.normal(0.0, sd, size=(n, 1, 1))

    out: dict[str, np.ndarray] = {}
    out["robot_time_s"] = np.maximum(
        ROBOT_TIME_BASE_S + e.robot_time_s * supportive + rng.normal(0, ROBOT_TIME_SD_S, shape),
        1.0,
    )
    human_mean = np.maximum(
        HUMAN_TIME_BASE_S + e.human_time_s * supportive + e.human_time_scenario_s * hard, 1.0
    )
    out["human_time_s"] = human_mean * np.exp(
        person(HUMAN_TIME_PARTICIPANT_SD) + rng.normal(0, HUMAN_TIME_SD, shape)
    )
    out["human_idle_ratio"] = np.clip(
        IDLE_BASE
        + e.idle_robot * supportive
        + e.idle_scenario * hard
        + person(IDLE_PARTICIPANT_SD)
        + rng.normal(0, IDLE_SD, shape),
        0.0,
        0.95,
    )
    rate = STOPS_BASE + e.stops_scenario * hard + e.stops_hard * supportive * hard
    out["safety_stops"] = rng.poisson(np.maximum(rate, 0.05)).astype(float)
    support_rate = np.where(hard > 0, 2.6, 1.9) * supportive
    out["robot_supportive_actions"] = rng.poisson(support_rate).astype(float)
    out["human_supportive_actions"] = rng.binomial(1, 0.08 * supportive).astype(float)

    cell_effect = supportive * np.where(hard > 0, e.proficiency_hard, e.proficiency_easy)
    participant = person(PROFICIENCY_PARTICIPANT_SD)
    latent = (
        PROFICIENCY_BASE + participant + cell_effect + rng.normal(0, PROFICIENCY_TRIAL_SD, shape)
    )
    for item, reversed_ in zip(SCALE_ITEMS, REVERSED_SCALE, strict=True):
        answer = _likert(latent, rng, ITEM_SD)
        out[item] = 6.0 - answer if reversed_ else answer
    means = {
        "i1": 4.2 + 0.5 * participant - 0.3 * hard,
        "i2": 2.0 + e.difficulty * hard,
        "i3": 3.3 + e.attention * hard,
        "i4": 1.3 + 0 * hard,
        "i5": latent + 0.1,
    }
    sds = {"i1": 0.6, "i2": 0.6, "i3": 0.7, "i4": 0.5, "i5": 0.6}
    for item in INDIVIDUAL_ITEMS:
        out[item] = _likert(means[item] * np.ones(shape), rng, sds[item])
    return out


def session_order(participant_index: int) -> list[tuple[str, str]]:
    """The trial sequence of a participant under the paper's scheme (robot order
    counterbalanced, easy before hard within each robot; :mod:`sharedtable.study.design`).

    Even-indexed participants meet the task-oriented robot first, odd-indexed the supportive
    one.
    """
    from sharedtable.study.design import PAPER_DESIGN, schedule

    return [(c.robot, c.scenario) for c in schedule(PAPER_DESIGN, "paper", participant_index)]


def generate(
    n: int,
    rng: np.random.Generator,
    effects: SyntheticEffects | None = None,
    n_excluded: int = 0,
) -> pd.DataFrame:
    """A synthetic trial log (validated, ``synthetic = true`` on every row).

    Args:
        n: Number of participants generated (including the excluded ones).
        rng: Seeded generator.
        effects: True effects.
        n_excluded: The last ``n_excluded`` participants are marked ``excluded`` with a
            synthetic reason, mimicking the paper's two removed participants.

    Returns:
        The trial log, ``4 * n`` rows sorted by participant and order.

    Raises:
        SharedTableError: If fewer than 3 participants would remain included.
    """
    import pandas as pd

    from sharedtable.study.schema import validate_trials

    if n_excluded < 0 or n - n_excluded < 3:
        raise SharedTableError(
            f"need at least 3 included participants, got {n} with {n_excluded} excluded"
        )
    draws = simulate(n, rng, effects)
    width = max(2, len(str(n)))
    rows = []
    for index in range(n):
        excluded = index >= n - n_excluded
        reason = EXCLUSION_REASONS[(index - (n - n_excluded)) % 2] if excluded else ""
        for order, (robot, scenario) in enumerate(session_order(index), start=1):
            r, s = ROBOTS.index(robot), SCENARIOS.index(scenario)
            row: dict[str, object] = {
                "participant": f"P{index + 1:0{width}d}",
                "robot": robot,
                "scenario": scenario,
                "order": order,
            }
            for column, values in draws.items():
                value = values[index, r, s]
                row[column] = (
                    round(float(value), 3) if column.endswith(("_s", "_ratio")) else (int(value))
                )
            row.update(excluded=excluded, exclusion_reason=reason, synthetic=True)
            rows.append(row)
    return validate_trials(pd.DataFrame(rows), source="synthetic data")
