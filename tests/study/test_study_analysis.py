"""The paper's analysis on synthetic data: known effects are found, null data stay null."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from sharedtable.errors import SharedTableError
from sharedtable.study.analysis import analyze, cube, measures, prepare
from sharedtable.study.schema import validate_trials
from sharedtable.study.scoring import cronbach_alpha
from sharedtable.study.stats import rm_anova_2x2, rm_anova_statsmodels
from sharedtable.study.synthetic import SyntheticEffects, generate, session_order, simulate

MEASURE_KEYS = [
    "proficiency",
    "robot_time_s",
    "human_idle_ratio",
    "safety_stops",
    "human_time_s",
    "i1",
    "i2",
    "i3",
    "i4",
    "i5",
]


def test_results_cover_every_measure_and_serialise(results):
    assert list(results.measures) == MEASURE_KEYS == [m.key for m in measures()]
    payload = json.loads(json.dumps(results.to_dict(), allow_nan=False))["measures"]
    assert list(payload) == MEASURE_KEYS
    for key in ("robot_time_s", "human_idle_ratio", "proficiency"):
        terms = payload[key]["anova"]["terms"]
        assert [t["source"] for t in terms] == ["robot", "scenario", "robot:scenario"]
        for term in terms:
            assert {"f", "df1", "df2", "p", "np2", "ng2"} <= set(term)
            assert (term["df1"], term["df2"]) == (1, 15)  # N = 16 after the 2 exclusions
    for key in MEASURE_KEYS:
        assert len(payload[key]["wilcoxon"]) == 4
        assert {"statistic", "n", "p", "p_holm", "rbc"} <= set(payload[key]["wilcoxon"][0])
        assert payload[key]["n_participants"] == 16
    assert payload["proficiency"]["reliability"]["n_observations"] == 64
    assert results.excluded == {
        "P17": "synthetic: robot failure",
        "P18": "synthetic: did not follow directions",
    }
    assert results.synthetic


def test_default_synthetic_effects_are_found(results):
    # The generator's defaults mimic the paper: supportive robot slower, more idle time,
    # fewer stops in 'hard', preferred in 'hard' (interaction), 'hard' more effortful.
    robot_time = results["robot_time_s"].anova
    assert robot_time.term("robot").p < 1e-6 and robot_time.term("robot").np2 > 0.9
    assert results["human_idle_ratio"].anova.term("robot").p < 0.05
    assert results["human_idle_ratio"].anova.term("scenario").p < 0.05
    assert results["proficiency"].anova.term("robot:scenario").p < 0.05
    stops = results["safety_stops"].comparison("robot", "hard")
    assert stops.p < 0.05 and stops.rbc < 0  # fewer stops with the supportive robot
    effort = results["i2"].comparison("scenario", "task-oriented")
    assert effort.p < 0.05 and effort.rbc < 0  # recoded I2: hard is rated "harder" (lower)
    alpha = results["proficiency"].reliability
    assert 0.6 < alpha.alpha < 0.95 and alpha.ci_low < alpha.alpha < alpha.ci_high


def test_large_effects_are_detected_by_both_families():
    big = SyntheticEffects(
        robot_time_s=60,
        human_time_s=-25,
        idle_robot=0.15,
        stops_hard=-3,
        proficiency_easy=1.5,
        proficiency_hard=1.5,
        difficulty=2.5,
    )
    res = analyze(
        generate(16, np.random.default_rng(42), big), rng=np.random.default_rng(0), n_boot=100
    )
    for key in ("robot_time_s", "human_time_s", "human_idle_ratio", "proficiency"):
        assert res[key].anova.term("robot").p < 0.05, key
        for scenario in ("easy", "hard"):
            assert res[key].comparison("robot", scenario).p < 0.05, (key, scenario)
    assert res["safety_stops"].comparison("robot", "hard").p < 0.05
    for robot in ("task-oriented", "supportive"):
        assert res["i2"].comparison("scenario", robot).p < 0.05


def test_false_positive_rate_is_near_nominal_on_null_data():
    # 200 seeds of data with every effect zero, through the same generator; the closed-form
    # 2 x 2 ANOVA (checked against pingouin and statsmodels in test_study_stats) keeps it fast.
    seeds = range(200)
    draws = [simulate(16, np.random.default_rng(seed), SyntheticEffects.none()) for seed in seeds]
    rates = {}
    for column in ("robot_time_s", "human_idle_ratio", "human_time_s"):
        stacked = np.stack([d[column] for d in draws])
        anova = rm_anova_2x2(stacked)
        for term in ("a", "b", "ab"):
            rates[(column, term)] = float(np.mean(anova[term]["p"] < 0.05))
    items = np.stack([np.stack([d[f"q{k}"] for k in range(1, 6)], axis=-1) for d in draws])
    items[..., 3:] = 6 - items[..., 3:]  # q4, q5 reversed
    scale = rm_anova_2x2(items.mean(axis=-1))
    rates[("proficiency", "ab")] = float(np.mean(scale["ab"]["p"] < 0.05))
    from scipy import stats

    human = np.stack([d["human_time_s"] for d in draws])
    wilcoxon_p = stats.wilcoxon(human[:, :, 1, 1] - human[:, :, 0, 1], axis=1).pvalue
    rates[("human_time_s", "wilcoxon hard")] = float(np.mean(wilcoxon_p < 0.05))
    for key, rate in rates.items():
        assert 0.01 <= rate <= 0.10, (key, rate)
    assert 0.03 <= np.mean(list(rates.values())) <= 0.07


def test_closed_form_matches_pingouin_on_the_synthetic_cube(trials):
    prepared = prepare(trials)
    from sharedtable.study.stats import rm_anova

    for key in ("robot_time_s", "proficiency"):
        fast = rm_anova_2x2(cube(prepared, key))
        slow = rm_anova(prepared, key, ("robot", "scenario"), "participant")
        other = rm_anova_statsmodels(prepared, key, ("robot", "scenario"), "participant")
        for term, name in (("a", "robot"), ("b", "scenario"), ("ab", "robot:scenario")):
            assert float(fast[term]["f"]) == pytest.approx(slow.term(name).f, rel=1e-9)
            assert other.term(name).f == pytest.approx(slow.term(name).f, rel=1e-9)


def test_prepare_recodes_reversed_items_and_scores_the_scale(trials):
    prepared = prepare(trials)
    row = prepared.iloc[5]
    raw_row = trials[
        (trials["participant"] == row["participant"])
        & (trials["robot"] == row["robot"])
        & (trials["scenario"] == row["scenario"])
    ].iloc[0]
    assert row["q4"] == 6 - raw_row["q4"] and row["q5"] == 6 - raw_row["q5"]
    assert row["i2"] == 6 - raw_row["i2"] and row["i4"] == 6 - raw_row["i4"]
    assert row["q1"] == raw_row["q1"] and row["i3"] == raw_row["i3"]
    expected = np.mean(
        [raw_row["q1"], raw_row["q2"], raw_row["q3"], 6 - raw_row["q4"], 6 - raw_row["q5"]]
    )
    assert row["proficiency"] == pytest.approx(expected)
    assert len(prepared) == 64 and "P17" not in set(prepared["participant"])


def test_normality_decides_and_says_so(results, trials):
    for key in ("robot_time_s", "human_idle_ratio", "proficiency", "safety_stops"):
        r = results[key]
        normal = all(c.normal for c in r.normality)
        assert r.primary == ("anova" if normal else "wilcoxon")
        assert r.decision == ("parametric" if normal else "non-parametric")
        assert "Shapiro-Wilk" in r.reason
        assert len(r.normality) == 3
    assert results["i3"].primary == "wilcoxon" and "ordinal" in results["i3"].reason
    # Skewed data: a few huge human times make the paired differences non-normal.
    skewed = trials.copy()
    skewed.loc[skewed.index[:3], "human_time_s"] = [900.0, 1500.0, 2500.0]
    res = analyze(validate_trials(skewed), rng=np.random.default_rng(0), n_boot=50)
    assert res["human_time_s"].primary == "wilcoxon"
    assert "rejects normality" in res["human_time_s"].reason
    paper = analyze(
        validate_trials(skewed), rng=np.random.default_rng(0), n_boot=50, method="paper"
    )
    assert paper["human_time_s"].primary == "wilcoxon"  # the paper's choice
    assert paper["robot_time_s"].primary == "anova"
    assert "method 'paper'" in paper["robot_time_s"].reason


def test_all_zero_safety_stops_do_not_crash(trials):
    flat = trials.copy()
    flat["safety_stops"] = 0
    res = analyze(validate_trials(flat), rng=np.random.default_rng(0), n_boot=50)
    stops = res["safety_stops"]
    assert stops.primary == "wilcoxon"
    assert all(math.isnan(w.p) for w in stops.wilcoxon)
    json.dumps(res.to_dict(), allow_nan=False)


def test_analysis_errors(trials):
    with pytest.raises(SharedTableError, match="unknown method 'bayes'"):
        analyze(trials, rng=np.random.default_rng(0), method="bayes")
    few = trials[trials["participant"].isin(["P01", "P02"])]
    with pytest.raises(
        SharedTableError, match="at least 3 included participants for the analysis, got 2"
    ):
        analyze(validate_trials(few), rng=np.random.default_rng(0))
    with pytest.raises(SharedTableError, match="alpha must be in"):
        analyze(trials, rng=np.random.default_rng(0), alpha=1.5)


def test_synthetic_generator_is_seeded_labelled_and_counterbalanced():
    a = generate(6, np.random.default_rng(3))
    b = generate(6, np.random.default_rng(3))
    assert a.equals(b)
    assert not a.equals(generate(6, np.random.default_rng(4)))
    assert a["synthetic"].all()
    assert session_order(0)[0] == ("task-oriented", "easy")
    assert session_order(1)[0] == ("supportive", "easy")
    first = a[a["order"] == 1]["robot"].value_counts()
    assert first["task-oriented"] == first["supportive"] == 3
    with pytest.raises(SharedTableError, match="at least 3 included participants"):
        generate(4, np.random.default_rng(0), n_excluded=2)
    null = simulate(400, np.random.default_rng(0), SyntheticEffects.none())
    assert abs(np.mean(null["robot_time_s"][:, 1] - null["robot_time_s"][:, 0])) < 1.5
    items = np.stack([null[f"q{k}"].ravel() for k in range(1, 6)], axis=-1)
    items[:, 3:] = 6 - items[:, 3:]
    assert 0.6 < cronbach_alpha(items) < 0.95


@pytest.mark.parametrize("column", ["human_idle_ratio", "robot_time_s", "human_time_s"])
def test_a_constant_non_integer_measure_reports_no_test(trials, column):
    # Issue 11: a constant 0.3 made pingouin return round-off F < 0 and the effect size
    # divided by zero. Constant data have no test: NaN statistics, Wilcoxon as primary.
    flat = trials.copy()
    flat[column] = 0.3
    res = analyze(validate_trials(flat), rng=np.random.default_rng(0), n_boot=20)[column]
    assert res.anova.implementation == "none (no variation)"
    assert all(math.isnan(t.f) and math.isnan(t.np2) for t in res.anova.terms)
    assert [(t.df1, t.df2) for t in res.anova.terms] == [(1, 15)] * 3
    assert res.primary == "wilcoxon" and all(math.isnan(w.p) for w in res.wilcoxon)
    json.dumps(res.to_dict(), allow_nan=False)
