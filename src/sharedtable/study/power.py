"""Power of the paper's analysis on synthetic studies: what ``N`` participants can detect.

Draws many synthetic studies from :mod:`sharedtable.study.synthetic` (default effects unless
given) and counts how often each headline test of :func:`~sharedtable.study.analysis.analyze`
rejects at ``alpha``: the ANOVA terms through the closed-form 2 x 2 ANOVA (equal to pingouin's,
checked in the tests) and the Wilcoxon tests through the analysis's own function.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sharedtable.errors import SharedTableError
from sharedtable.study.stats import rm_anova_2x2, wilcoxon_signed_rank
from sharedtable.study.synthetic import SyntheticEffects, simulate

REVERSED_SCALE = (False, False, False, True, True)


@dataclass(frozen=True)
class Power:
    """The rejection rate of one test over the simulated studies.

    Attributes:
        effect: What is tested, as the report names it.
        test: The test.
        power: Fraction of studies with p < alpha.
        low: Lower end of a 95% Wilson interval of that fraction.
        high: Upper end.
    """

    effect: str
    test: str
    power: float
    low: float
    high: float


def _wilson(hits: int, n: int) -> tuple[float, float]:
    z = 1.959964
    centre = (hits + z * z / 2) / (n + z * z)
    half = z * math.sqrt(hits * (n - hits) / n + z * z / 4) / (n + z * z)
    return max(0.0, centre - half), min(1.0, centre + half)


def power(
    participants: int,
    datasets: int,
    rng: np.random.Generator,
    effects: SyntheticEffects | None = None,
    alpha: float = 0.05,
) -> list[Power]:
    """Estimate the power of the headline tests with ``participants`` per study.

    Args:
        participants: Included participants per simulated study.
        datasets: Number of simulated studies.
        rng: Seeded generator.
        effects: True effects (the generator's defaults if None).
        alpha: Significance level.

    Raises:
        SharedTableError: For fewer than 3 participants or 10 datasets.
    """
    if participants < 3:
        raise SharedTableError(f"need at least 3 participants, got {participants}")
    if datasets < 10:
        raise SharedTableError(f"need at least 10 simulated studies, got {datasets}")
    draws = [simulate(participants, rng, effects) for _ in range(datasets)]

    def stack(column: str) -> np.ndarray:
        return np.stack([d[column] for d in draws])

    scale = np.stack([stack(f"q{k}") for k in range(1, 6)], axis=-1)
    scale[..., list(REVERSED_SCALE)] = 6 - scale[..., list(REVERSED_SCALE)]
    anova = {
        ("Robot time: robot", "robot_time_s", "a"): rm_anova_2x2(stack("robot_time_s")),
        ("Idle ratio: robot", "human_idle_ratio", "a"): rm_anova_2x2(stack("human_idle_ratio")),
        ("Idle ratio: scenario", "human_idle_ratio", "b"): rm_anova_2x2(stack("human_idle_ratio")),
        ("Proficiency: robot x scenario", "proficiency", "ab"): rm_anova_2x2(scale.mean(-1)),
    }
    rates = [
        (effect, "RM ANOVA", int(np.sum(result[term]["p"] < alpha)))
        for (effect, _, term), result in anova.items()
    ]
    paired = {
        "Safety stops in hard: robot": (stack("safety_stops"), (1, 1), (0, 1)),
        "Human time in hard: robot": (stack("human_time_s"), (1, 1), (0, 1)),
        "Effort I2 with task-oriented: scenario": (stack("i2"), (0, 1), (0, 0)),
    }
    for effect, (values, first, second) in paired.items():
        hits = 0
        for study in values:
            p = wilcoxon_signed_rank(study[:, first[0], first[1]], study[:, second[0], second[1]]).p
            hits += int(math.isfinite(p) and p < alpha)
        rates.append((effect, "Wilcoxon", hits))
    return [Power(e, t, h / datasets, *_wilson(h, datasets)) for e, t, h in rates]
