"""The trial-log schema: every validation error, the exclusion rule, CSV/Parquet I/O."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from sharedtable.errors import SharedTableError
from sharedtable.study.schema import (
    COLUMNS,
    ROBOTS,
    exclusions,
    included_trials,
    is_synthetic,
    levels,
    read_trials,
    validate_trials,
    write_trials,
)

DOCS = Path(__file__).resolve().parents[2] / "docs" / "study.md"


def _included(raw: pd.DataFrame) -> pd.DataFrame:
    return raw[raw["excluded"] == "false"].drop(columns=["excluded", "exclusion_reason"])


def test_valid_log_round_trips_with_canonical_types(raw):
    clean = validate_trials(raw)
    assert list(clean.columns) == [c.name for c in COLUMNS]
    assert str(clean["q1"].dtype) == "Int64"
    assert clean["robot_time_s"].dtype == "float64"
    assert clean["excluded"].dtype == bool
    assert len(included_trials(clean)) == 16 * 4
    assert exclusions(clean) == {
        "P17": "synthetic: robot failure",
        "P18": "synthetic: did not follow directions",
    }
    assert is_synthetic(clean)


def test_minimal_log_without_optional_columns(raw):
    clean = validate_trials(_included(raw).drop(columns=["synthetic"]))
    assert not clean["excluded"].any()
    assert not is_synthetic(clean)
    assert exclusions(clean) == {}


def test_unknown_column(raw):
    with pytest.raises(SharedTableError, match=r"unknown column\(s\) 'q6', 'notes'"):
        validate_trials(raw.assign(q6="1", notes="x"))


def test_missing_columns_are_listed_in_schema_order(raw):
    with pytest.raises(SharedTableError, match=r"missing required column\(s\) order, i5$"):
        validate_trials(raw.drop(columns=["i5", "order"]))


@pytest.mark.parametrize(
    ("column", "value", "message"),
    [
        ("q3", "three", r"column 'q3', row 1: expected an integer in 1\.\.5, got 'three'"),
        ("q3", "2.5", r"column 'q3', row 1: expected an integer"),
        ("safety_stops", "many", r"column 'safety_stops', row 1: expected an integer >= 0"),
        ("robot_time_s", "fast", r"column 'robot_time_s', row 1: expected a number > 0"),
        ("excluded", "maybe", r"column 'excluded', row 1: expected true or false"),
    ],
)
def test_wrong_types(raw, column, value, message):
    raw.loc[0, column] = value
    with pytest.raises(SharedTableError, match=message):
        validate_trials(raw)


@pytest.mark.parametrize(
    ("column", "value", "message"),
    [
        ("q1", "6", r"column 'q1', row 1: value 6 out of range, expected an integer in 1\.\.5"),
        ("i4", "0", r"column 'i4', row 1: value 0 out of range"),
        ("human_idle_ratio", "1.5", r"'human_idle_ratio', row 1: value 1\.5 out of range"),
        ("safety_stops", "-1", r"'safety_stops', row 1: value -1 out of range"),
        ("robot_time_s", "0", r"'robot_time_s', row 1: value 0\.0 out of range, expected a"),
        ("order", "5", r"'order', row 1: value 5 out of range, expected an integer in 1\.\.4"),
    ],
)
def test_out_of_range_answers(raw, column, value, message):
    raw.loc[0, column] = value
    with pytest.raises(SharedTableError, match=message):
        validate_trials(raw)


@pytest.mark.parametrize(
    ("column", "value", "levels"),
    [
        ("robot", "helpful", "task-oriented, supportive, helpful"),
        ("scenario", "medium", "easy, hard, medium"),
    ],
)
def test_a_level_few_participants_have_is_reported_as_a_typo(raw, column, value, levels):
    # Factor levels are the names in the data; one odd cell is caught as a level that most
    # participants never met, naming the column and the row.
    raw.loc[0, column] = value
    with pytest.raises(
        SharedTableError,
        match=rf"column '{column}', row 1: level '{value}' is met by 1 of 16 included "
        rf"participants \(levels {levels}\)",
    ):
        validate_trials(raw)


def test_levels_are_named_by_the_data(raw):
    # Issue 12: scenario=crossing is a design like the paper's; three levels work too.
    crossing = raw.replace({"scenario": {"hard": "crossing"}})
    clean = validate_trials(crossing)
    assert levels(clean) == {"robot": ROBOTS, "scenario": ("easy", "crossing")}
    third = crossing[crossing["scenario"] == "easy"].assign(scenario="wide")
    third["order"] = (third.groupby("participant").cumcount() + 5).astype(str)
    clean = validate_trials(pd.concat([crossing, third], ignore_index=True))
    assert levels(clean)["scenario"] == ("easy", "crossing", "wide")
    with pytest.raises(SharedTableError, match="one level \\('easy'\\) among included"):
        validate_trials(raw[raw["scenario"] == "easy"])


def test_error_lists_several_rows(raw):
    raw.loc[[2, 5, 9, 11, 12], "q2"] = "9"
    with pytest.raises(SharedTableError, match=r"rows 3, 6, 10 and 2 more"):
        validate_trials(raw)


def test_participant_missing_a_condition(raw):
    raw = raw.drop(index=raw.index[(raw["participant"] == "P03") & (raw["scenario"] == "hard")])
    with pytest.raises(
        SharedTableError,
        match=r"participant 'P03' is missing condition\(s\) supportive/hard, task-oriented/hard",
    ):
        validate_trials(raw)


def test_duplicated_rows(raw):
    raw = pd.concat([raw, raw.iloc[[4]]], ignore_index=True)
    with pytest.raises(
        SharedTableError,
        match=r"duplicated trial: participant 'P02', robot 'supportive', scenario 'easy' "
        r"appears 2 times \(rows 5, 73\)",
    ):
        validate_trials(raw)


def test_duplicated_order_within_a_participant(raw):
    raw.loc[1, "order"] = raw.loc[0, "order"]
    with pytest.raises(SharedTableError, match=r"participant 'P01' has order 1 on 2 trials"):
        validate_trials(raw)


def test_blank_value_in_an_included_row(raw):
    raw.loc[3, "human_time_s"] = ""
    with pytest.raises(SharedTableError, match=r"column 'human_time_s', row 4: empty"):
        validate_trials(raw)
    raw.loc[3, "human_time_s"] = "50"
    raw.loc[3, "participant"] = " "
    with pytest.raises(SharedTableError, match=r"column 'participant', row 4: empty"):
        validate_trials(raw)


def test_excluded_participants_may_be_incomplete(raw):
    # The paper removed a participant after a robot failure: the record may lack trials and
    # values, but stays in the file with excluded = true and is ignored by the analysis.
    p17 = raw.index[raw["participant"] == "P17"]
    raw = raw.drop(index=p17[-1])
    raw.loc[p17[0], ["human_time_s", "q1"]] = ""
    clean = validate_trials(raw)
    assert set(included_trials(clean)["participant"]) == {f"P{i:02d}" for i in range(1, 17)}
    assert "P17" in exclusions(clean)
    assert clean["q1"].isna().sum() == 1
    pd.testing.assert_frame_equal(validate_trials(clean), clean)  # NA survives re-validation


def test_excluded_flag_must_be_constant_per_participant(raw):
    raw.loc[raw.index[raw["participant"] == "P05"][0], "excluded"] = "true"
    with pytest.raises(SharedTableError, match=r"participant 'P05' is marked excluded in some"):
        validate_trials(raw)


def test_empty_table_and_repeated_column(raw):
    with pytest.raises(SharedTableError, match="no rows"):
        validate_trials(raw.iloc[:0])
    doubled = pd.concat([raw, raw[["q1"]]], axis=1)
    with pytest.raises(SharedTableError, match="given twice: q1"):
        validate_trials(doubled)


def test_csv_and_parquet_round_trip(trials, tmp_path):
    for name in ("log.csv", "log.parquet"):
        path = write_trials(trials, tmp_path / name)
        back = read_trials(path)
        pd.testing.assert_frame_equal(back, trials)


def test_reading_errors(tmp_path, trials):
    with pytest.raises(SharedTableError, match="trial log not found"):
        read_trials(tmp_path / "absent.csv")
    with pytest.raises(SharedTableError, match=r"unsupported file type '\.xlsx'"):
        read_trials(tmp_path / "log.xlsx")
    empty = tmp_path / "empty.csv"
    empty.write_text("", encoding="utf-8")
    with pytest.raises(SharedTableError, match="empty file"):
        read_trials(empty)
    junk = tmp_path / "junk.parquet"
    junk.write_bytes(b"not parquet")
    with pytest.raises(SharedTableError, match="cannot read parquet"):
        read_trials(junk)
    bad = tmp_path / "bad.csv"
    trials.to_csv(bad, index=False)
    text = bad.read_text(encoding="utf-8").replace("task-oriented", "baseline", 1)
    bad.write_text(text, encoding="utf-8")
    with pytest.raises(SharedTableError, match=rf"{bad.name}: column 'robot', row 1"):
        read_trials(bad)


def test_write_refuses_to_overwrite(trials, tmp_path):
    path = write_trials(trials, tmp_path / "log.csv")
    with pytest.raises(SharedTableError, match="exists; pass --force"):
        write_trials(trials, path)
    write_trials(trials, path, force=True)


def test_docs_document_every_column():
    text = DOCS.read_text(encoding="utf-8")
    for column in COLUMNS:
        assert f"`{column.name}`" in text, column.name
