"""The CLI: ``sharedtable analyze``, ``study example``, ``study form``; import hygiene."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

from sharedtable.cli import run

CLI_MODULE = Path(__file__).resolve().parents[2] / "src" / "sharedtable" / "cli" / "study.py"
MEASURES = {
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
}


@pytest.fixture(scope="module")
def example_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("study") / "trials.csv"
    assert (
        run(
            [
                "study",
                "example",
                "--participants",
                "18",
                "--excluded",
                "2",
                "--seed",
                "5",
                "-o",
                str(path),
            ]
        )
        == 0
    )
    return path


def test_example_writes_a_labelled_synthetic_log(example_csv, capsys):
    import pandas as pd

    frame = pd.read_csv(example_csv)
    assert len(frame) == 72 and frame["synthetic"].all()
    assert frame["excluded"].sum() == 8


def test_example_refuses_to_overwrite_without_force(example_csv, capsys):
    before = example_csv.read_bytes()
    assert run(["study", "example", "-o", str(example_csv)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "exists; pass --force" in err
    assert example_csv.read_bytes() == before
    assert (
        run(
            [
                "study",
                "example",
                "-o",
                str(example_csv),
                "--seed",
                "9",
                "--force",
                "--participants",
                "18",
                "--excluded",
                "2",
            ]
        )
        == 0
    )
    assert example_csv.read_bytes() != before
    assert (
        run(
            [
                "study",
                "example",
                "-o",
                str(example_csv),
                "--seed",
                "5",
                "--force",
                "--participants",
                "18",
                "--excluded",
                "2",
            ]
        )
        == 0
    )
    assert example_csv.read_bytes() == before  # same seed, same file


def test_example_options_and_errors(tmp_path, capsys):
    null = tmp_path / "null.parquet"
    assert run(["study", "example", "--no-effect", "--participants", "8", "-o", str(null)]) == 0
    assert "8 participants" in capsys.readouterr().out
    assert run(["study", "example", "--participants", "2", "-o", str(tmp_path / "x.csv")]) == 2
    assert "must be 3..100,000" in capsys.readouterr().err
    assert run(["study", "example", "-o", str(tmp_path / "x.txt")]) == 2
    assert "unsupported file type '.txt'" in capsys.readouterr().err
    assert (
        run(
            [
                "study",
                "example",
                "--participants",
                "4",
                "--excluded",
                "2",
                "-o",
                str(tmp_path / "y.csv"),
            ]
        )
        == 2
    )
    assert "at least 3 included participants" in capsys.readouterr().err


def test_analyze_json_parses_and_has_every_measure(example_csv, capsys):
    assert run(["analyze", str(example_csv), "--json", "--bootstrap", "100"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert set(payload["measures"]) == MEASURES
    # Issue 12: the synthetic flag and the exclusions travel with every output, not only md.
    assert payload["synthetic"] is True
    assert payload["participants"]["n_analysed"] == 16
    assert payload["participants"]["excluded"] == [
        {"participant": "P17", "reason": "synthetic: robot failure"},
        {"participant": "P18", "reason": "synthetic: did not follow directions"},
    ]
    assert payload["design"]["levels"] == {
        "robot": ["task-oriented", "supportive"],
        "scenario": ["easy", "hard"],
    }
    payload = payload["measures"]
    robot_time = payload["robot_time_s"]
    assert {"primary", "decision", "reason", "normality", "anova", "wilcoxon"} <= set(robot_time)
    robot = robot_time["anova"]["terms"][0]
    assert robot["source"] == "robot" and (robot["df1"], robot["df2"]) == (1, 15)
    assert robot["p"] < 0.05
    assert payload["proficiency"]["reliability"]["n_boot"] == 100


def test_analyze_prints_the_markdown_report(example_csv, capsys):
    assert run(["analyze", str(example_csv), "--bootstrap", "50", "--method", "paper"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("# User-study analysis")
    assert "SYNTHETIC DATA" in out and "F(1,15)" in out and "F(3,60)" in out
    assert "P17: synthetic: robot failure" in out


def test_analyze_out_writes_the_report_and_refuses_to_overwrite(example_csv, tmp_path, capsys):
    out = tmp_path / "report"
    assert run(["analyze", str(example_csv), "--out", str(out), "--bootstrap", "50"]) == 0
    names = {p.name for p in out.iterdir()}
    assert {
        "report.md",
        "report.html",
        "results.json",
        "fig5_objective.png",
        "fig6_subjective.png",
        "robot_time.png",
    } <= names
    assert "data:image/png;base64," in (out / "report.html").read_text(encoding="utf-8")
    assert "](fig5_objective.png)" in (out / "report.md").read_text(encoding="utf-8")
    saved = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert set(saved["measures"]) == MEASURES
    assert saved["synthetic"] is True and saved["participants"]["n_excluded"] == 2
    assert (out / "fig5_objective.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    capsys.readouterr()
    assert run(["analyze", str(example_csv), "--out", str(out)]) == 2
    assert "exists; pass --force" in capsys.readouterr().err
    assert (
        run(
            [
                "analyze",
                str(example_csv),
                "--out",
                str(out),
                "--force",
                "--json",
                "--bootstrap",
                "50",
            ]
        )
        == 0
    )
    captured = capsys.readouterr()
    assert set(json.loads(captured.out)["measures"]) == MEASURES  # stdout stays pure JSON
    assert "wrote" in captured.err


def test_analyze_bad_inputs_exit_2_without_traceback(example_csv, tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text(
        example_csv.read_text(encoding="utf-8").replace(",hard,", ",medium,", 1), encoding="utf-8"
    )
    cases = [
        (["analyze", str(tmp_path / "missing.csv")], "trial log not found"),
        (["analyze", str(bad)], "column 'scenario', row"),
        (["analyze", str(example_csv), "--method", "magic"], "unknown method 'magic'"),
    ]
    for argv, message in cases:
        assert run(argv) == 2, argv
        err = capsys.readouterr().err
        assert err.startswith("error: ") and message in err
        assert "Traceback" not in err and len(err.strip().splitlines()) == 1


def test_form_exports_markdown_and_html(tmp_path, capsys):
    assert run(["study", "form"]) == 0
    assert capsys.readouterr().out.startswith("# Post-trial questionnaire")
    target = tmp_path / "form.html"
    assert run(["study", "form", "--format", "html", "-o", str(target)]) == 0
    assert target.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    capsys.readouterr()
    assert run(["study", "form", "--format", "html", "-o", str(target)]) == 2
    assert "exists; pass --force" in capsys.readouterr().err
    assert run(["study", "form", "--format", "html", "-o", str(target), "--force"]) == 0
    assert run(["study", "form", "--format", "pdf"]) == 2
    assert "unknown form format 'pdf'" in capsys.readouterr().err


def test_help_lists_the_commands(capsys):
    assert run(["study", "--help"]) == 0
    out = capsys.readouterr().out
    assert "example" in out and "form" in out
    assert run(["--help"]) == 0
    out = capsys.readouterr().out
    assert "analyze" in out and "study" in out


def test_cli_module_has_no_heavy_top_level_imports():
    tree = ast.parse(CLI_MODULE.read_text(encoding="utf-8"))
    top = set()
    for node in tree.body:
        if isinstance(node, ast.Import):
            top |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            top.add((node.module or "").split(".")[0])
    assert top <= {"__future__", "json", "pathlib", "typing", "typer", "sharedtable"}


def test_importing_the_cli_and_light_study_modules_stays_light():
    code = (
        "import sys, sharedtable, sharedtable.cli, sharedtable.study, "
        "sharedtable.study.questionnaire\n"
        "heavy = [m for m in ('pandas', 'matplotlib', 'pingouin', 'scipy', 'statsmodels', "
        "'fastapi', 'sqlalchemy', 'alembic', 'uvicorn', 'jinja2') "  # pydantic is the core's
        "if m in sys.modules]\n"
        "print(','.join(heavy))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == ""


def _one_error_line(capsys, fragment):
    err = capsys.readouterr().err
    assert err.startswith("error: ") and fragment in err, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err


def test_negative_seed_is_one_error_line(example_csv, tmp_path, capsys):
    # Issue 11: a negative --seed gave numpy's traceback.
    assert run(["study", "example", "--seed", "-1", "-o", str(tmp_path / "x.csv")]) == 2
    _one_error_line(capsys, "--seed must be an integer >= 0, got -1")
    assert not (tmp_path / "x.csv").exists()
    assert run(["analyze", str(example_csv), "--seed", "-3"]) == 2
    _one_error_line(capsys, "--seed must be an integer >= 0, got -3")


def test_bad_output_paths_are_one_error_line_and_change_nothing(example_csv, tmp_path, capsys):
    folder = tmp_path / "folder"
    folder.mkdir()
    existing = tmp_path / "existing.csv"
    existing.write_text("keep me", encoding="utf-8")
    cases = [
        (["study", "example", "-o", str(tmp_path / "missing" / "x.csv")], "does not exist"),
        (["study", "example", "-o", str(folder)], "is a folder; give a file name"),
        (["study", "example", "-o", str(existing)], "exists; pass --force"),
        (["study", "form", "-o", str(folder)], "is a folder"),
        (["study", "form", "-o", str(tmp_path / "no" / "form.md")], "does not exist"),
        (["analyze", str(example_csv), "-o", str(existing)], "is a file; give a folder"),
        (["analyze", str(example_csv), "-o", str(tmp_path / "no" / "report")], "does not exist"),
        (["analyze", str(folder)], "unsupported file type"),
    ]
    for argv, fragment in cases:
        assert run(argv) == 2, argv
        _one_error_line(capsys, fragment)
    assert existing.read_text(encoding="utf-8") == "keep me"
    assert list(folder.iterdir()) == []


def test_out_is_the_option_and_output_a_hidden_alias(tmp_path, capsys):
    # Issue 12: one convention, -o/--out; the old --output still works but is not listed.
    assert run(["study", "example", "--out", str(tmp_path / "a.csv"), "--seed", "2"]) == 0
    assert run(["study", "example", "--output", str(tmp_path / "b.csv"), "--seed", "2"]) == 0
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()
    assert run(["study", "form", "--output", str(tmp_path / "f.md")]) == 0
    capsys.readouterr()
    for command in (["study", "example", "--help"], ["study", "form", "--help"]):
        assert run(command) == 0
        out = capsys.readouterr().out
        assert "--out" in out and "--output" not in out
    both = ["study", "form", "-o", str(tmp_path / "g.md"), "--output", str(tmp_path / "h.md")]
    assert run(both) == 2
    _one_error_line(capsys, "give the output once")


def test_form_key_is_for_the_experimenter(capsys):
    assert run(["study", "form", "--key"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("Scoring key (for the experimenter)") and "q4, q5" in out


def test_power_command(capsys):
    assert run(["study", "power", "--datasets", "40", "--seed", "1", "--json"]) == 0
    rows = {r["effect"]: r for r in json.loads(capsys.readouterr().out)}
    assert rows["Robot time: robot"]["power"] == 1.0
    assert all(r["low"] <= r["power"] <= r["high"] for r in rows.values())
    assert run(["study", "power", "--datasets", "40", "--participants", "2"]) == 2
    _one_error_line(capsys, "at least 3 participants")
