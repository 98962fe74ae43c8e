"""Statistical primitives of the study analysis, with their result types.

* two-way repeated-measures ANOVA: :func:`rm_anova` (pingouin), :func:`rm_anova_statsmodels`
  (statsmodels ``AnovaRM``, used as an independent cross-check) and :func:`rm_anova_2x2`
  (closed-form numpy for the 2 x 2 case, vectorised over many datasets);
* Wilcoxon signed-rank test with the matched-pairs rank-biserial correlation
  (:func:`wilcoxon_signed_rank`), Holm's step-down adjustment (:func:`holm`);
* Shapiro-Wilk normality check (:func:`shapiro_wilk`).

scipy, pandas, pingouin and statsmodels are imported inside the functions.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sharedtable.errors import SharedTableError

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd


def jsonable(value: Any) -> Any:
    """JSON-friendly copy: NaN/inf become None, numpy scalars become Python numbers."""
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


@dataclass(frozen=True)
class AnovaTerm:
    """One effect of a repeated-measures ANOVA.

    Attributes:
        source: ``robot``, ``scenario`` or ``robot:scenario`` (factor names of the call).
        f: F statistic.
        df1: Numerator degrees of freedom.
        df2: Denominator (error) degrees of freedom.
        p: Uncorrected p-value (sphericity holds trivially for two-level factors).
        np2: Partial eta squared, ``SS_effect / (SS_effect + SS_error)``.
        ng2: Generalized eta squared (Olejnik & Algina 2003; Bakeman 2005).
    """

    source: str
    f: float
    df1: float
    df2: float
    p: float
    np2: float
    ng2: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly dict."""
        return jsonable(asdict(self))


@dataclass(frozen=True)
class AnovaResult:
    """A two-way repeated-measures ANOVA table.

    Attributes:
        dv: Name of the dependent variable.
        terms: The two main effects and the interaction.
        implementation: Which library computed it.
        n_subjects: Number of subjects.
    """

    dv: str
    terms: tuple[AnovaTerm, ...]
    implementation: str
    n_subjects: int

    def term(self, source: str) -> AnovaTerm:
        """The term named ``source``.

        Raises:
            SharedTableError: If there is no such term.
        """
        for term in self.terms:
            if term.source == source:
                return term
        raise SharedTableError(f"no ANOVA term {source!r} (have {[t.source for t in self.terms]})")

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly dict."""
        return {
            "implementation": self.implementation,
            "n_subjects": self.n_subjects,
            "terms": [t.to_dict() for t in self.terms],
        }


def _partial_eta(f: float, df1: float, df2: float) -> float:
    if not math.isfinite(f) or f < 0:
        return float("nan")
    return f * df1 / (f * df1 + df2)


def _no_variation(values: NDArray[np.float64]) -> bool:
    """True when the values are constant up to round-off (no test is defined on them)."""
    scale = max(1.0, float(np.abs(values).max())) if values.size else 1.0
    return values.size == 0 or float(np.ptp(values)) <= 1e-12 * scale


def _undefined_terms(within: Sequence[str], n: int, levels: Sequence[int]) -> tuple[AnovaTerm, ...]:
    """The terms of an ANOVA of constant data: dfs as usual, every statistic NaN."""
    a, b = levels
    nan = math.nan
    dfs = {within[0]: a - 1, within[1]: b - 1, _interaction_name(within): (a - 1) * (b - 1)}
    return tuple(
        AnovaTerm(source, nan, float(df), float(df * (n - 1)), nan, nan, nan)
        for source, df in dfs.items()
    )


def _interaction_name(within: Sequence[str]) -> str:
    return ":".join(within)


def _check_long(data: pd.DataFrame, dv: str, within: Sequence[str], subject: str) -> None:
    missing = [c for c in (dv, subject, *within) if c not in data.columns]
    if missing:
        raise SharedTableError(f"ANOVA input lacks column(s) {missing}")
    if len(within) != 2:
        raise SharedTableError("the ANOVA here is two-way: give exactly two within factors")
    if data[dv].isna().any():
        raise SharedTableError(f"ANOVA input: {dv!r} has missing values")
    counts = data.groupby([subject, *within], observed=True).size()
    if (counts != 1).any():
        raise SharedTableError("ANOVA input must have exactly one value per subject and cell")
    cells = data.groupby(list(within), observed=True).ngroups
    subjects = data[subject].nunique()
    if len(data) != cells * subjects:
        raise SharedTableError("ANOVA input is unbalanced: every subject needs every cell")
    if subjects < 2:
        raise SharedTableError("the ANOVA needs at least 2 subjects")


def rm_anova(data: pd.DataFrame, dv: str, within: Sequence[str], subject: str) -> AnovaResult:
    """Two-way repeated-measures ANOVA with pingouin (``pingouin.rm_anova``).

    Args:
        data: Long format, one row per subject x cell.
        dv: Dependent variable column.
        within: The two within-subject factor columns.
        subject: Subject column.

    Returns:
        The ANOVA table; ``df1``/``df2`` are the uncorrected degrees of freedom
        (for a 2 x 2 design with N subjects: 1 and N - 1).

    Raises:
        SharedTableError: If the data are not a complete, balanced within-subject design.
    """
    import pingouin as pg

    _check_long(data, dv, within, subject)
    frame = data[[subject, *within, dv]].copy()
    frame[dv] = frame[dv].astype(float)
    n_subjects = int(frame[subject].nunique())
    if _no_variation(frame[dv].to_numpy()):  # F is 0/0: report no test instead of noise
        levels = [int(frame[w].nunique()) for w in within]
        terms = _undefined_terms(within, n_subjects, levels)
        return AnovaResult(dv, terms, "none (no variation)", n_subjects)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        table = pg.rm_anova(
            data=frame,
            dv=dv,
            within=list(within),
            subject=subject,
            detailed=True,
            effsize="ng2",
        )
    p_col = "p_unc" if "p_unc" in table.columns else "p-unc"
    names = {within[0]: within[0], within[1]: within[1]}
    names[f"{within[0]} * {within[1]}"] = _interaction_name(within)
    terms = []
    for _, row in table.iterrows():
        source = names.get(str(row["Source"]))
        if source is None:  # pragma: no cover - pingouin adds no other rows for within-only
            continue
        f = float(row["F"])
        df1, df2 = float(row["ddof1"]), float(row["ddof2"])
        terms.append(
            AnovaTerm(
                source=source,
                f=f,
                df1=df1,
                df2=df2,
                p=float(row[p_col]),
                np2=_partial_eta(f, df1, df2),
                ng2=float(row["ng2"]),
            )
        )
    return AnovaResult(dv, tuple(terms), "pingouin.rm_anova", int(frame[subject].nunique()))


def rm_anova_statsmodels(
    data: pd.DataFrame, dv: str, within: Sequence[str], subject: str
) -> AnovaResult:
    """The same ANOVA with statsmodels' ``AnovaRM`` (an independent implementation).

    ``AnovaRM`` reports F, dfs and p; partial eta squared is derived from them and the
    generalized eta squared is left as NaN.
    """
    from statsmodels.stats.anova import AnovaRM

    _check_long(data, dv, within, subject)
    frame = data[[subject, *within, dv]].copy()
    frame[dv] = frame[dv].astype(float)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        table = AnovaRM(frame, dv, subject, within=list(within)).fit().anova_table
    terms = []
    for source, row in table.iterrows():
        name = str(source)
        name = _interaction_name(within) if ":" in name else name
        f = float(row["F Value"])
        df1, df2 = float(row["Num DF"]), float(row["Den DF"])
        terms.append(
            AnovaTerm(name, f, df1, df2, float(row["Pr > F"]), _partial_eta(f, df1, df2), math.nan)
        )
    return AnovaResult(dv, tuple(terms), "statsmodels.AnovaRM", int(frame[subject].nunique()))


_CONTRASTS: dict[str, NDArray[np.float64]] = {
    "a": np.array([[-1.0, -1.0], [1.0, 1.0]]),
    "b": np.array([[-1.0, 1.0], [-1.0, 1.0]]),
    "ab": np.array([[1.0, -1.0], [-1.0, 1.0]]),
}


def rm_anova_2x2(cube: ArrayLike) -> dict[str, dict[str, NDArray[np.float64]]]:
    """Closed-form two-way repeated-measures ANOVA of a 2 x 2 design, vectorised.

    For two-level factors each effect is a single contrast ``c_i`` per subject (weights
    +-1 over the four cells) and ``F = n * mean(c)^2 / var(c)`` with ``(1, n - 1)`` degrees of
    freedom, i.e. the squared paired t statistic of the contrast.

    Args:
        cube: ``(..., n_subjects, 2, 2)`` values indexed ``[subject, a, b]``; leading axes
            are independent datasets.

    Returns:
        ``{"a" | "b" | "ab": {"f", "p", "np2", "ng2", "df1", "df2"}}`` with arrays of the
        leading shape.
    """
    from scipy import stats

    y = np.asarray(cube, dtype=float)
    if y.ndim < 3 or y.shape[-2:] != (2, 2):
        raise SharedTableError("rm_anova_2x2 needs an array of shape (..., n, 2, 2)")
    n = y.shape[-3]
    if n < 2:
        raise SharedTableError("the ANOVA needs at least 2 subjects")
    subject_means = y.mean(axis=(-1, -2))
    ss_subjects = 4.0 * ((subject_means - subject_means.mean(axis=-1, keepdims=True)) ** 2).sum(
        axis=-1
    )
    ss: dict[str, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
    for name, weights in _CONTRASTS.items():
        c = (y * weights).sum(axis=(-1, -2))
        mean = c.mean(axis=-1)
        ss_effect = n * mean**2 / 4.0
        ss_error = ((c - mean[..., None]) ** 2).sum(axis=-1) / 4.0
        ss[name] = (ss_effect, ss_error)
    ss_all_errors = sum(err for _, err in ss.values())
    out: dict[str, dict[str, NDArray[np.float64]]] = {}
    df1, df2 = 1.0, float(n - 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        for name, (ss_effect, ss_error) in ss.items():
            f = ss_effect / (ss_error / df2)
            out[name] = {
                "f": f,
                "p": stats.f.sf(f, df1, df2),
                "np2": ss_effect / (ss_effect + ss_error),
                "ng2": ss_effect / (ss_effect + ss_subjects + ss_all_errors),
                "df1": np.full_like(f, df1),
                "df2": np.full_like(f, df2),
            }
    return out


@dataclass(frozen=True)
class WilcoxonResult:
    """A Wilcoxon signed-rank test of paired values ``first - second``.

    Attributes:
        comparison: Human-readable label, e.g. ``supportive vs task-oriented (hard)``.
        factor: The factor compared (``robot`` or ``scenario``).
        level: The level of the other factor held fixed.
        first: Level whose values are ``first`` in ``first - second``.
        second: The reference level.
        statistic: W = min(R+, R-), as scipy and the paper report it.
        r_plus: Sum of the ranks of positive differences.
        r_minus: Sum of the ranks of negative differences.
        n: Number of non-zero differences (zeros are dropped, Wilcoxon's method).
        n_pairs: Number of pairs.
        p: Two-sided p-value (NaN when every difference is zero).
        p_holm: Holm-adjusted p-value within the measure's family of comparisons.
        rbc: Matched-pairs rank-biserial correlation ``(R+ - R-) / (R+ + R-)``; positive when
            ``first`` tends to be larger.
        median_difference: Median of ``first - second``.
        method: ``exact`` or ``normal approximation``.
        note: Anything unusual (e.g. all differences zero).
    """

    comparison: str
    factor: str
    level: str
    first: str
    second: str
    statistic: float
    r_plus: float
    r_minus: float
    n: int
    n_pairs: int
    p: float
    p_holm: float
    rbc: float
    median_difference: float
    method: str
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly dict."""
        return jsonable(asdict(self))


def _pingouin_wilcoxon(d: NDArray[np.float64], method: str) -> tuple[float, float, float]:
    """W, p and the matched-pairs rank-biserial correlation of ``d`` (pingouin, scipy)."""
    import pingouin as pg

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        table = pg.wilcoxon(d, zero_method="wilcox", method=method, correction=False)
    row = table.iloc[0]
    return float(row["W_val"]), float(row["p_val"]), float(row["RBC"])


def rank_biserial(differences: ArrayLike) -> float:
    """Matched-pairs rank-biserial correlation of paired differences (Kerby 2014; pingouin).

    Zero differences are dropped; ties get average ranks.

    Returns:
        ``(R+ - R-) / (R+ + R-)`` in [-1, 1], NaN if every difference is zero.
    """
    d = np.asarray(differences, dtype=float)
    if not np.any(d != 0):
        return float("nan")
    return _pingouin_wilcoxon(d, "approx")[2]


def wilcoxon_signed_rank(
    first: ArrayLike,
    second: ArrayLike,
    *,
    comparison: str = "",
    factor: str = "",
    level: str = "",
    first_label: str = "",
    second_label: str = "",
) -> WilcoxonResult:
    """Two-sided Wilcoxon signed-rank test of ``first - second`` (pingouin over scipy).

    Zero differences are dropped (``zero_method="wilcox"``). The exact null distribution is
    used when there are at most 50 non-zero differences without ties, otherwise the normal
    approximation with tie correction and no continuity correction. ``R+`` and ``R-`` follow
    from pingouin's rank-biserial correlation ``r``: they sum to ``n(n + 1) / 2`` (average
    ranks keep that sum), so ``R+ = T (1 + r) / 2``.

    Raises:
        SharedTableError: If the inputs differ in length or contain NaN.
    """
    x = np.asarray(first, dtype=float)
    y = np.asarray(second, dtype=float)
    if x.shape != y.shape or x.ndim != 1:
        raise SharedTableError("the Wilcoxon test needs two 1-D samples of the same length")
    if np.isnan(x).any() or np.isnan(y).any():
        raise SharedTableError("the Wilcoxon test got missing values")
    d = x - y
    nonzero = d[d != 0]
    common = {
        "comparison": comparison,
        "factor": factor,
        "level": level,
        "first": first_label,
        "second": second_label,
        "n": int(nonzero.size),
        "n_pairs": int(d.size),
        "median_difference": float(np.median(d)) if d.size else math.nan,
    }
    if nonzero.size == 0:
        return WilcoxonResult(
            statistic=math.nan,
            r_plus=0.0,
            r_minus=0.0,
            p=math.nan,
            p_holm=math.nan,
            rbc=math.nan,
            method="none",
            note="all paired differences are zero: no test possible",
            **common,
        )
    ties = np.unique(np.abs(nonzero)).size < nonzero.size
    exact = nonzero.size <= 50 and not ties and nonzero.size == d.size
    statistic, p, rbc = _pingouin_wilcoxon(d, "exact" if exact else "approx")
    total = nonzero.size * (nonzero.size + 1) / 2  # rank sums are multiples of 1/2:
    r_plus = round(total * (1 + rbc)) / 2  # round away the float error of r
    note = "" if nonzero.size >= 6 else "fewer than 6 non-zero differences: very low power"
    return WilcoxonResult(
        statistic=statistic,
        r_plus=r_plus,
        r_minus=total - r_plus,
        p=p,
        p_holm=p,
        rbc=rbc,
        method="exact" if exact else "normal approximation",
        note=note,
        **common,
    )


def holm(pvalues: Sequence[float]) -> list[float]:
    """Holm's step-down adjusted p-values (statsmodels ``multipletests``).

    NaN entries (comparisons without a test) are left out of the family and stay NaN.

    Returns:
        Adjusted p-values in the input order, capped at 1.
    """
    from statsmodels.stats.multitest import multipletests

    values = np.asarray(pvalues, dtype=float)
    adjusted = np.full(values.shape, np.nan)
    finite = np.isfinite(values)
    if finite.any():
        adjusted[finite] = multipletests(values[finite], method="holm")[1]
    return [float(v) for v in adjusted]


@dataclass(frozen=True)
class NormalityCheck:
    """A Shapiro-Wilk test.

    Attributes:
        data: What was tested, e.g. ``differences supportive - task-oriented (easy)``.
        w: The W statistic.
        p: Its p-value.
        n: Sample size.
        normal: False when normality is rejected at the chosen level, or not testable.
        note: Why the test could not be run, if so.
    """

    data: str
    w: float
    p: float
    n: int
    normal: bool
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-friendly dict."""
        return jsonable(asdict(self))


def shapiro_wilk(values: ArrayLike, label: str, alpha: float = 0.05) -> NormalityCheck:
    """Shapiro-Wilk normality test (scipy); constant or too-short data count as non-normal.

    Args:
        values: The sample.
        label: What the sample is (for the report).
        alpha: Level below which normality is rejected.
    """
    from scipy import stats

    x = np.asarray(values, dtype=float).ravel()
    x = x[np.isfinite(x)]
    if x.size < 3:
        return NormalityCheck(label, math.nan, math.nan, int(x.size), False, "fewer than 3 values")
    if np.ptp(x) <= 1e-12 * max(1.0, float(np.abs(x).max())):
        return NormalityCheck(label, math.nan, math.nan, int(x.size), False, "constant values")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        w, p = stats.shapiro(x)
    return NormalityCheck(label, float(w), float(p), int(x.size), bool(p >= alpha))


def rm_residuals(cube: ArrayLike) -> NDArray[np.float64]:
    """Residuals of the additive model ``subject + cell`` of an ``(n, a, b)`` array.

    ``e = y - subject mean - cell mean + grand mean``; their pooled variance is the error
    term of the repeated-measures ANOVA.
    """
    y = np.asarray(cube, dtype=float)
    subject = y.mean(axis=(1, 2), keepdims=True)
    cell = y.mean(axis=0, keepdims=True)
    return (y - subject - cell + y.mean()).ravel()
