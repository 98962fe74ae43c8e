"""The study analysis of the paper (Sec. IX), measure by measure.

For every measure :func:`analyze` computes descriptives per robot x scenario cell and:

* proficiency scale score, robot time, idle ratio, safety stops, human time (interval or count
  data): a Shapiro-Wilk check on the paired robot differences (supportive - task-oriented) in
  each scenario and on the ANOVA residuals, the two-way repeated-measures ANOVA (robot x
  scenario, pingouin) and Wilcoxon signed-rank tests;
* individual items I1..I5 (single ordinal items): Wilcoxon signed-rank tests only.

The Wilcoxon family of a measure compares the robot levels within each scenario (the paper's
"per scenario" tests) and the scenarios within each robot (the paper's scenario effect on I2
and I3): four comparisons in the 2 x 2 design, every pair of levels with more; Holm-adjusted
p-values alongside the raw ones. The factors' levels are those named in the data.

Normality rule (``method="auto"``): the ANOVA is the primary test when no Shapiro-Wilk test
rejects normality at ``normality_alpha``; otherwise the Wilcoxon tests are. ``method="paper"``
keeps the paper's choice per measure (ANOVA for the scale, robot time and idle ratio;
Wilcoxon for the rest) and only reports the check. Either way the result says which and why.

Reverse-keyed items (q4, q5, I2, I4) are recoded as ``6 - x`` first, so higher is better on
every questionnaire measure (as in the paper's Fig. 6, where safe = 5).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from sharedtable.errors import SharedTableError
from sharedtable.study.questionnaire import Questionnaire, load_questionnaire
from sharedtable.study.schema import (
    INDIVIDUAL_ITEMS,
    SCALE_ITEMS,
    exclusions,
    included_trials,
    is_synthetic,
    levels,
)
from sharedtable.study.scoring import Reliability, bootstrap_alpha, recode_items, scale_score
from sharedtable.study.stats import (
    AnovaResult,
    NormalityCheck,
    WilcoxonResult,
    holm,
    jsonable,
    rm_anova,
    rm_residuals,
    shapiro_wilk,
    wilcoxon_signed_rank,
)

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

METHODS = ("auto", "paper")
ROBOT_LABELS = {"task-oriented": "T-O", "supportive": "Supportive"}


@dataclass(frozen=True)
class Measure:
    """A dependent variable of the study.

    Attributes:
        key: Key in the results (and column of the prepared table).
        label: Axis / table label.
        kind: ``scale``, ``continuous``, ``count`` or ``ordinal``.
        paper_test: The test the paper used: ``anova`` or ``wilcoxon``.
    """

    key: str
    label: str
    kind: str
    paper_test: str


def measures(questionnaire: Questionnaire | None = None) -> tuple[Measure, ...]:
    """The analysed measures, in report order."""
    q = questionnaire or load_questionnaire()
    items = tuple(
        Measure(
            item.id,
            f"{item.label} {item.construct}" + (" (recoded)" if item.reversed else ""),
            "ordinal",
            "wilcoxon",
        )
        for item in q.individual_items
    )
    return (
        Measure(q.scale_id, f"{q.scale_name} (scale score, 1-5)", "scale", "anova"),
        Measure("robot_time_s", "Robot task time (s)", "continuous", "anova"),
        Measure("human_idle_ratio", "Human idle-time ratio", "continuous", "anova"),
        Measure("safety_stops", "Safety stops", "count", "wilcoxon"),
        Measure("human_time_s", "Human task time (s)", "continuous", "wilcoxon"),
        *items,
    )


@dataclass(frozen=True)
class CellSummary:
    """Descriptive statistics of one robot x scenario cell."""

    robot: str
    scenario: str
    n: int
    mean: float
    sd: float
    median: float
    q1: float
    q3: float
    minimum: float
    maximum: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly dict."""
        return jsonable(self.__dict__.copy())


@dataclass(frozen=True)
class MeasureResult:
    """Everything computed for one measure.

    Attributes:
        measure: The measure.
        n_participants: Participants analysed.
        primary: ``anova`` or ``wilcoxon``: the test to read.
        decision: ``parametric`` or ``non-parametric``.
        reason: One sentence saying why.
        normality: The Shapiro-Wilk checks (empty for ordinal items).
        anova: The ANOVA (None for ordinal items).
        wilcoxon: The Wilcoxon comparisons.
        descriptives: One summary per cell.
        reliability: Cronbach's alpha (the scale only).
    """

    measure: Measure
    n_participants: int
    primary: str
    decision: str
    reason: str
    normality: tuple[NormalityCheck, ...]
    anova: AnovaResult | None
    wilcoxon: tuple[WilcoxonResult, ...]
    descriptives: tuple[CellSummary, ...]
    reliability: Reliability | None = None

    def comparison(self, factor: str, level: str, first: str | None = None) -> WilcoxonResult:
        """The Wilcoxon comparison of ``factor`` within ``level`` of the other factor.

        With more than two levels, ``first`` picks the pair (default: the first listed).

        Raises:
            SharedTableError: If there is none.
        """
        for result in self.wilcoxon:
            if result.factor == factor and result.level == level:
                if first is None or result.first == first:
                    return result
        raise SharedTableError(f"no Wilcoxon comparison of {factor} within {level}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly dict of every test result."""
        out: dict[str, Any] = {
            "label": self.measure.label,
            "kind": self.measure.kind,
            "paper_test": self.measure.paper_test,
            "primary": self.primary,
            "decision": self.decision,
            "reason": self.reason,
            "n_participants": self.n_participants,
            "normality": [c.to_dict() for c in self.normality],
            "anova": None if self.anova is None else self.anova.to_dict(),
            "wilcoxon": [w.to_dict() for w in self.wilcoxon],
            "descriptives": [d.to_dict() for d in self.descriptives],
        }
        if self.reliability is not None:
            out["reliability"] = jsonable(self.reliability.__dict__.copy())
        return out


@dataclass(frozen=True)
class StudyResults:
    """The full analysis.

    Attributes:
        measures: Results keyed by measure.
        participants: Analysed participant ids.
        excluded: Excluded participant -> reason.
        synthetic: Whether the data were generated by ``study example``.
        alpha: Significance level used for the flags in the report.
        normality_alpha: Level of the Shapiro-Wilk checks.
        method: ``auto`` or ``paper``.
        supportive_actions: Mean supportive actions per agent and cell (descriptive only).
        levels: The levels of ``robot`` and ``scenario``, reference level first.
    """

    measures: dict[str, MeasureResult]
    participants: tuple[str, ...]
    excluded: dict[str, str]
    synthetic: bool
    alpha: float
    normality_alpha: float
    method: str
    supportive_actions: dict[str, dict[str, float]] = field(default_factory=dict)
    levels: dict[str, tuple[str, ...]] = field(default_factory=dict)

    def __getitem__(self, key: str) -> MeasureResult:
        try:
            return self.measures[key]
        except KeyError as exc:
            raise SharedTableError(f"no measure {key!r}; have {', '.join(self.measures)}") from exc

    def to_dict(self) -> dict[str, Any]:
        """One JSON object (every value JSON-serialisable, NaN as null).

        Keys: ``synthetic`` (data made by ``study example``), ``design`` (factors, levels),
        ``participants`` (analysed ids and the excluded ones with their reasons),
        ``settings`` (alpha, normality alpha, method), ``supportive_actions`` and
        ``measures`` (keyed by measure).
        """
        return jsonable(
            {
                "synthetic": self.synthetic,
                "design": {
                    "within": list(self.levels),
                    "levels": {k: list(v) for k, v in self.levels.items()},
                },
                "participants": {
                    "n_analysed": len(self.participants),
                    "analysed": list(self.participants),
                    "n_excluded": len(self.excluded),
                    "excluded": [
                        {"participant": pid, "reason": reason}
                        for pid, reason in self.excluded.items()
                    ],
                },
                "settings": {
                    "alpha": self.alpha,
                    "normality_alpha": self.normality_alpha,
                    "method": self.method,
                },
                "supportive_actions": self.supportive_actions,
                "measures": {key: result.to_dict() for key, result in self.measures.items()},
            }
        )


def prepare(trials: pd.DataFrame, questionnaire: Questionnaire | None = None) -> pd.DataFrame:
    """Included trials with recoded items and the scale score, one float column per measure.

    Args:
        trials: A validated trial log (:func:`~sharedtable.study.schema.validate_trials`).
        questionnaire: The questionnaire (the packaged one by default).

    Returns:
        Columns ``participant``, ``robot``, ``scenario``, the scale score (named after the
        scale id), the objective measures and the items ``q*``/``i*`` (recoded), sorted by
        participant, robot and scenario.
    """
    import pandas as pd

    q = questionnaire or load_questionnaire()
    data = included_trials(trials)
    found = levels(trials)
    out = pd.DataFrame(
        {
            "participant": data["participant"].astype(str),
            "robot": pd.Categorical(data["robot"], categories=found["robot"]),
            "scenario": pd.Categorical(data["scenario"], categories=found["scenario"]),
        }
    )
    for column in ("robot_time_s", "human_idle_ratio", "safety_stops", "human_time_s"):
        out[column] = data[column].astype(float).to_numpy()
    items = [item.id for item in q.items]
    reversed_mask = [item.reversed for item in q.items]
    recoded = recode_items(data[items].astype(float).to_numpy(), reversed_mask, q.points)
    for index, item in enumerate(items):
        out[item] = recoded[:, index]
    scale_ids = [item.id for item in q.scale_items]
    out[q.scale_id] = scale_score(out[scale_ids].to_numpy())
    return out.sort_values(["participant", "robot", "scenario"], ignore_index=True)


def factor_levels(prepared: pd.DataFrame) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """The robot and scenario levels of a prepared table, reference level first."""
    return (
        tuple(prepared["robot"].cat.categories),
        tuple(prepared["scenario"].cat.categories),
    )


def cube(prepared: pd.DataFrame, column: str) -> np.ndarray:
    """The ``(participants, robot, scenario)`` array of one measure (sorted participants)."""
    values = prepared[column].to_numpy(dtype=float)
    n = prepared["participant"].nunique()
    robots, scenarios = factor_levels(prepared)
    return values.reshape(n, len(robots), len(scenarios))


def _descriptives(prepared: pd.DataFrame, column: str) -> tuple[CellSummary, ...]:
    out = []
    robots, scenarios = factor_levels(prepared)
    for robot in robots:
        for scenario in scenarios:
            mask = (prepared["robot"] == robot) & (prepared["scenario"] == scenario)
            x = prepared.loc[mask, column].to_numpy(dtype=float)
            q1, median, q3 = np.quantile(x, [0.25, 0.5, 0.75])
            out.append(
                CellSummary(
                    robot,
                    scenario,
                    int(x.size),
                    float(x.mean()),
                    float(x.std(ddof=1)) if x.size > 1 else math.nan,
                    float(median),
                    float(q1),
                    float(q3),
                    float(x.min()),
                    float(x.max()),
                )
            )
    return tuple(out)


def _pairs(levels: tuple[str, ...]) -> list[tuple[int, int]]:
    """Index pairs ``(later, earlier)``: each level against every level before it."""
    return [(j, i) for i in range(len(levels)) for j in range(i + 1, len(levels))]


def _wilcoxon_family(
    values: np.ndarray, robots: tuple[str, ...], scenarios: tuple[str, ...]
) -> tuple[WilcoxonResult, ...]:
    tests = []
    for j, scenario in enumerate(scenarios):
        for high, low in _pairs(robots):
            tests.append(
                wilcoxon_signed_rank(
                    values[:, high, j],
                    values[:, low, j],
                    comparison=f"{robots[high]} vs {robots[low]} ({scenario})",
                    factor="robot",
                    level=scenario,
                    first_label=robots[high],
                    second_label=robots[low],
                )
            )
    for i, robot in enumerate(robots):
        for high, low in _pairs(scenarios):
            tests.append(
                wilcoxon_signed_rank(
                    values[:, i, high],
                    values[:, i, low],
                    comparison=f"{scenarios[high]} vs {scenarios[low]} ({robot})",
                    factor="scenario",
                    level=robot,
                    first_label=scenarios[high],
                    second_label=scenarios[low],
                )
            )
    adjusted = holm([t.p for t in tests])
    return tuple(replace(t, p_holm=p) for t, p in zip(tests, adjusted, strict=True))


def _normality(
    values: np.ndarray, robots: tuple[str, ...], scenarios: tuple[str, ...], level: float
) -> tuple[NormalityCheck, ...]:
    checks = [
        shapiro_wilk(
            values[:, high, j] - values[:, low, j],
            f"differences {robots[high]} - {robots[low]} ({scenario})",
            level,
        )
        for j, scenario in enumerate(scenarios)
        for high, low in _pairs(robots)
    ]
    checks.append(shapiro_wilk(rm_residuals(values), "ANOVA residuals", level))
    return tuple(checks)


def p_text(p: float | None) -> str:
    """``p = 0.042``, ``p < 0.001`` or ``p n/a``."""
    if p is None or not math.isfinite(p):
        return "p n/a"
    return "p < 0.001" if p < 0.001 else f"p = {p:.3f}"


def _short(label: str) -> str:
    return label[label.index("(") + 1 : label.index(")")] if "(" in label else label


def _decide(
    measure: Measure, checks: tuple[NormalityCheck, ...], method: str, level: float
) -> tuple[str, str, str]:
    if measure.kind == "ordinal":
        return (
            "wilcoxon",
            "non-parametric",
            "single 5-point item (ordinal data): Wilcoxon signed-rank tests, as in the paper",
        )
    summary = ", ".join(
        f"{_short(c.data)} {p_text(c.p)}" if not c.note else f"{_short(c.data)}: {c.note}"
        for c in checks
    )
    normal = all(c.normal for c in checks)
    if method == "paper":
        primary = measure.paper_test
        decision = "parametric" if primary == "anova" else "non-parametric"
        verdict = "does not reject" if normal else "rejects"
        return (
            primary,
            decision,
            f"method 'paper': the paper's test ({'ANOVA' if primary == 'anova' else 'Wilcoxon'});"
            f" Shapiro-Wilk {verdict} normality ({summary}) but does not decide",
        )
    if normal:
        return (
            "anova",
            "parametric",
            f"Shapiro-Wilk does not reject normality at {level} ({summary}): two-way "
            "repeated-measures ANOVA",
        )
    return (
        "wilcoxon",
        "non-parametric",
        f"Shapiro-Wilk rejects normality at {level} or cannot be run ({summary}): Wilcoxon "
        "signed-rank tests",
    )


def analyze(
    trials: pd.DataFrame,
    *,
    rng: np.random.Generator,
    alpha: float = 0.05,
    normality_alpha: float = 0.05,
    method: str = "auto",
    n_boot: int = 2000,
    questionnaire: Questionnaire | None = None,
) -> StudyResults:
    """Run the paper's analysis on a validated trial log.

    Args:
        trials: Output of :func:`~sharedtable.study.schema.read_trials` or
            :func:`~sharedtable.study.schema.validate_trials`.
        rng: Seeded generator for the bootstrap of Cronbach's alpha.
        alpha: Significance level (only used to flag results in the report).
        normality_alpha: Level of the Shapiro-Wilk checks.
        method: ``auto`` (the normality check picks the primary test) or ``paper``.
        n_boot: Bootstrap resamples for the alpha interval.
        questionnaire: The questionnaire (the packaged one by default).

    Returns:
        The :class:`StudyResults`.

    Raises:
        SharedTableError: With fewer than 3 included participants or a bad option.
    """
    if method not in METHODS:
        raise SharedTableError(f"unknown method {method!r}; expected 'auto' or 'paper'")
    for name, value in (("alpha", alpha), ("normality_alpha", normality_alpha)):
        if not 0 < value < 1:
            raise SharedTableError(f"{name} must be in (0, 1), got {value}")
    q = questionnaire or load_questionnaire()
    prepared = prepare(trials, q)
    participants = tuple(sorted(prepared["participant"].unique()))
    if len(participants) < 3:
        raise SharedTableError(
            f"need at least 3 included participants for the analysis, got {len(participants)}"
        )
    robots, scenarios = factor_levels(prepared)
    results: dict[str, MeasureResult] = {}
    for measure in measures(q):
        values = cube(prepared, measure.key)
        checks: tuple[NormalityCheck, ...] = ()
        anova = None
        if measure.kind != "ordinal":
            checks = _normality(values, robots, scenarios, normality_alpha)
            anova = rm_anova(prepared, measure.key, ("robot", "scenario"), "participant")
        primary, decision, reason = _decide(measure, checks, method, normality_alpha)
        reliability = None
        if measure.kind == "scale":
            scale_ids = [item.id for item in q.scale_items]
            reliability = bootstrap_alpha(
                prepared[scale_ids].to_numpy(),
                prepared["participant"].to_numpy(),
                rng,
                n_boot=n_boot,
                reported_alpha=q.reported_alpha,
            )
        results[measure.key] = MeasureResult(
            measure=measure,
            n_participants=len(participants),
            primary=primary,
            decision=decision,
            reason=reason,
            normality=checks,
            anova=anova,
            wilcoxon=_wilcoxon_family(values, robots, scenarios),
            descriptives=_descriptives(prepared, measure.key),
            reliability=reliability,
        )
    data = included_trials(trials)
    support: dict[str, dict[str, float]] = {}
    for column in ("robot_supportive_actions", "human_supportive_actions"):
        per_cell = {
            f"{robot}/{scenario}": float(
                data.loc[(data["robot"] == robot) & (data["scenario"] == scenario), column]
                .astype(float)
                .mean()
            )
            for robot in robots
            for scenario in scenarios
        }
        per_cell["total"] = float(data[column].astype(float).sum())
        support[column] = per_cell
    return StudyResults(
        measures=results,
        participants=participants,
        excluded=exclusions(trials),
        synthetic=is_synthetic(trials),
        alpha=alpha,
        normality_alpha=normality_alpha,
        method=method,
        supportive_actions=support,
        levels={"robot": robots, "scenario": scenarios},
    )


__all__ = [
    "INDIVIDUAL_ITEMS",
    "SCALE_ITEMS",
    "CellSummary",
    "Measure",
    "MeasureResult",
    "StudyResults",
    "analyze",
    "cube",
    "factor_levels",
    "measures",
    "prepare",
]
