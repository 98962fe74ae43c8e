"""Scoring of the questionnaire: reverse coding, the scale score and Cronbach's alpha.

The functions take numpy arrays, so they are easy to test by hand; Cronbach's alpha itself is
pingouin's, and only the participant (cluster) bootstrap of its interval is written out here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sharedtable.errors import SharedTableError


def reverse_code(values: ArrayLike, points: int = 5) -> NDArray[np.float64]:
    """Recode a reverse-keyed item: ``points + 1 - x`` (``6 - x`` on a 5-point scale).

    Args:
        values: Answers in ``1..points`` (NaN is kept as NaN).
        points: Number of response points.

    Returns:
        The recoded answers as floats.

    Raises:
        SharedTableError: If an answer is outside ``1..points``.
    """
    array = np.asarray(values, dtype=float)
    finite = array[~np.isnan(array)]
    if finite.size and (finite.min() < 1 or finite.max() > points):
        raise SharedTableError(f"answers must be in 1..{points} to be reverse-coded")
    return (points + 1) - array


def recode_items(
    items: ArrayLike, reversed_mask: ArrayLike, points: int = 5
) -> NDArray[np.float64]:
    """Reverse-code the marked columns of an ``(observations, items)`` matrix.

    Args:
        items: The answers, one column per item.
        reversed_mask: One boolean per column, true for reverse-keyed items.
        points: Number of response points.

    Returns:
        A new float matrix where every column is keyed "higher is better".
    """
    matrix = np.array(items, dtype=float, ndmin=2)
    mask = np.asarray(reversed_mask, dtype=bool)
    if mask.shape != (matrix.shape[1],):
        raise SharedTableError(
            f"reversed mask has {mask.size} entries for {matrix.shape[1]} item columns"
        )
    matrix[:, mask] = reverse_code(matrix[:, mask], points)
    return matrix


def scale_score(recoded: ArrayLike) -> NDArray[np.float64]:
    """Scale score of each observation: the mean of its (already recoded) items."""
    matrix = np.asarray(recoded, dtype=float)
    return matrix.mean(axis=-1)


def cronbach_alpha(items: ArrayLike) -> float | NDArray[np.float64]:
    """Cronbach's alpha of an ``(..., observations, items)`` array (pingouin).

    Each ``(observations, items)`` matrix goes to ``pingouin.cronbach_alpha``; leading axes
    are independent datasets.

    Args:
        items: Answers (already reverse-coded), at least 2 observations and 2 items.

    Returns:
        Alpha (a float for a 2-D input, an array for batched input). NaN when the total
        score has zero variance.

    Raises:
        SharedTableError: With fewer than 2 items or 2 observations.
    """
    import pandas as pd
    import pingouin as pg

    array = np.asarray(items, dtype=float)
    if array.ndim < 2 or array.shape[-1] < 2 or array.shape[-2] < 2:
        raise SharedTableError("Cronbach's alpha needs at least 2 observations and 2 items")
    flat = array.reshape(-1, *array.shape[-2:])
    out = np.full(flat.shape[0], np.nan)
    for index, matrix in enumerate(flat):
        if matrix.sum(axis=1).var() > 0:  # else alpha is 0/0
            out[index] = pg.cronbach_alpha(data=pd.DataFrame(matrix))[0]
    return float(out[0]) if array.ndim == 2 else out.reshape(array.shape[:-2])


def _alpha_of_resamples(resampled: NDArray[np.float64]) -> NDArray[np.float64]:
    """Alpha of each ``(observations, items)`` resample, vectorised (NaN for zero variance).

    Hand-written on purpose: ``pingouin.cronbach_alpha`` takes one DataFrame at a time and its
    interval is Feldt's parametric one, which assumes independent observations; the cluster
    bootstrap below needs thousands of resamples of participants. Checked against
    :func:`cronbach_alpha` (pingouin) in the tests.
    """
    k = resampled.shape[-1]
    item_var = resampled.var(axis=-2, ddof=1).sum(axis=-1)
    total_var = resampled.sum(axis=-1).var(axis=-1, ddof=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        alpha = k / (k - 1) * (1.0 - item_var / total_var)
    return np.where(total_var > 0, alpha, np.nan)


@dataclass(frozen=True)
class Reliability:
    """Cronbach's alpha with a bootstrap confidence interval.

    Attributes:
        alpha: Point estimate.
        ci_low: Lower bound of the percentile bootstrap interval.
        ci_high: Upper bound.
        confidence: Confidence level of the interval (0.95).
        n_boot: Number of bootstrap resamples.
        n_items: Number of items.
        n_observations: Number of answered questionnaires (participants x trials).
        n_clusters: Number of participants (the resampling unit).
        reported_alpha: Alpha reported in the paper, for comparison.
    """

    alpha: float
    ci_low: float
    ci_high: float
    confidence: float
    n_boot: int
    n_items: int
    n_observations: int
    n_clusters: int
    reported_alpha: float | None = None


def bootstrap_alpha(
    items: ArrayLike,
    clusters: ArrayLike,
    rng: np.random.Generator,
    n_boot: int = 2000,
    confidence: float = 0.95,
    reported_alpha: float | None = None,
) -> Reliability:
    """Cronbach's alpha with a cluster (participant) percentile bootstrap interval.

    Every participant answers the questionnaire four times, so the answers are not
    independent; the bootstrap therefore resamples whole participants with replacement and
    keeps all of a participant's questionnaires together.

    Args:
        items: ``(observations, items)`` answers, already reverse-coded.
        clusters: One participant id per observation.
        rng: Seeded generator (``numpy.random.default_rng(seed)``).
        n_boot: Number of resamples.
        confidence: Confidence level of the interval.
        reported_alpha: Optional published value carried along for the report.

    Returns:
        The :class:`Reliability`.

    Raises:
        SharedTableError: If the shapes disagree, or with fewer than 2 participants.
    """
    matrix = np.asarray(items, dtype=float)
    labels = np.asarray(clusters)
    if matrix.ndim != 2 or labels.shape != (matrix.shape[0],):
        raise SharedTableError("items must be (observations, items) with one cluster each")
    if not 0 < confidence < 1:
        raise SharedTableError(f"confidence must be in (0, 1), got {confidence}")
    if n_boot < 1:
        raise SharedTableError(f"n_boot must be positive, got {n_boot}")
    unique, codes = np.unique(labels, return_inverse=True)
    n_clusters = unique.size
    if n_clusters < 2:
        raise SharedTableError("the alpha bootstrap needs at least 2 participants")
    sizes = np.bincount(codes)
    if np.any(sizes != sizes[0]):
        raise SharedTableError("every participant must have the same number of questionnaires")
    order = np.argsort(codes, kind="stable")
    blocks = matrix[order].reshape(n_clusters, sizes[0], matrix.shape[1])
    estimate = cronbach_alpha(matrix)
    draws = rng.integers(0, n_clusters, size=(n_boot, n_clusters))
    resampled = blocks[draws].reshape(n_boot, n_clusters * sizes[0], matrix.shape[1])
    boot = _alpha_of_resamples(resampled)
    boot = boot[np.isfinite(boot)]
    tail = (1 - confidence) / 2
    if boot.size:
        low, high = np.quantile(boot, [tail, 1 - tail])
    else:
        low = high = float("nan")
    return Reliability(
        alpha=float(estimate),
        ci_low=float(low),
        ci_high=float(high),
        confidence=confidence,
        n_boot=n_boot,
        n_items=matrix.shape[1],
        n_observations=matrix.shape[0],
        n_clusters=n_clusters,
        reported_alpha=reported_alpha,
    )
