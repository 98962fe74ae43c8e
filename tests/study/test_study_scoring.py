"""Reverse coding, scale score and Cronbach's alpha."""

from __future__ import annotations

import numpy as np
import pytest

from sharedtable.errors import SharedTableError
from sharedtable.study.scoring import (
    bootstrap_alpha,
    cronbach_alpha,
    recode_items,
    reverse_code,
    scale_score,
)

# Hand-computed example: 4 respondents x 3 items.
# item variances (ddof 1): 5/3, 8/3, 4/3 -> sum 17/3; totals 4, 7, 10, 13 -> variance 15;
# alpha = 3/2 * (1 - (17/3) / 15) = 3/2 * 28/45 = 14/15.
HAND = np.array([[1, 1, 2], [2, 3, 2], [3, 3, 4], [4, 5, 4]], dtype=float)


def test_alpha_matches_the_hand_computation():
    assert cronbach_alpha(HAND) == pytest.approx(14 / 15, abs=1e-12)


def test_alpha_agrees_with_pingouin():
    import pandas as pd
    import pingouin as pg

    rng = np.random.default_rng(3)
    items = np.clip(np.rint(3 + rng.normal(size=(40, 1)) + rng.normal(size=(40, 5))), 1, 5)
    expected, _ = pg.cronbach_alpha(data=pd.DataFrame(items))
    assert cronbach_alpha(items) == pytest.approx(expected, abs=1e-12)


def test_alpha_is_batched_over_leading_axes():
    batch = np.stack([HAND, HAND[:, ::-1], HAND + 1])
    assert np.allclose(cronbach_alpha(batch), 14 / 15)


def test_alpha_needs_two_items_and_two_observations():
    with pytest.raises(SharedTableError, match="at least 2 observations and 2 items"):
        cronbach_alpha(np.ones((5, 1)))
    assert np.isnan(cronbach_alpha(np.ones((4, 3))))


def test_reverse_code_is_six_minus_x_on_five_points():
    assert reverse_code([1, 2, 3, 4, 5]).tolist() == [5, 4, 3, 2, 1]
    assert reverse_code([1, 7], points=7).tolist() == [7, 1]
    with pytest.raises(SharedTableError, match="in 1..5"):
        reverse_code([0, 3])


def test_recode_items_only_touches_the_reversed_columns():
    answers = np.array([[5, 4, 1, 2], [1, 2, 5, 4]])
    recoded = recode_items(answers, [False, False, True, True])
    assert recoded.tolist() == [[5, 4, 5, 4], [1, 2, 1, 2]]
    assert answers.tolist() == [[5, 4, 1, 2], [1, 2, 5, 4]]  # input untouched
    assert scale_score(recoded).tolist() == [4.5, 1.5]
    # An unrecoded reversed item would have pulled alpha down; recoded it is consistent.
    rng = np.random.default_rng(0)
    latent = rng.normal(3, 1, size=(200, 1))
    keyed = np.clip(np.rint(latent + rng.normal(0, 0.5, size=(200, 3))), 1, 5)
    answered = keyed.copy()
    answered[:, 2] = 6 - answered[:, 2]
    assert cronbach_alpha(recode_items(answered, [False, False, True])) > 0.8
    assert cronbach_alpha(answered) < 0.3
    with pytest.raises(SharedTableError, match="reversed mask"):
        recode_items(answers, [True])


def test_bootstrap_is_seeded_and_brackets_the_estimate():
    rng = np.random.default_rng(1)
    latent = np.repeat(rng.normal(size=(20, 1)), 4, axis=0)
    items = latent + rng.normal(0, 0.8, size=(80, 5))
    clusters = np.repeat(np.arange(20), 4)
    a = bootstrap_alpha(items, clusters, np.random.default_rng(5), n_boot=400)
    b = bootstrap_alpha(items, clusters, np.random.default_rng(5), n_boot=400)
    assert a == b
    assert a.ci_low < a.alpha < a.ci_high
    assert (a.n_clusters, a.n_observations, a.n_items) == (20, 80, 5)
    with pytest.raises(SharedTableError, match="same number of questionnaires"):
        bootstrap_alpha(items[:-1], clusters[:-1], np.random.default_rng(0))


def test_the_bootstraps_vectorised_alpha_equals_pingouin_on_every_resample():
    from sharedtable.study.scoring import _alpha_of_resamples

    rng = np.random.default_rng(8)
    latent = rng.normal(size=(30, 1))
    items = np.clip(np.rint(3 + latent + rng.normal(size=(30, 5))), 1, 5)
    resamples = items[rng.integers(0, 30, size=(25, 30))]
    assert np.allclose(_alpha_of_resamples(resamples), cronbach_alpha(resamples), atol=1e-12)
