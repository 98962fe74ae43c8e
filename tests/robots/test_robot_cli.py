"""`sharedtable robot reach / trial`: outputs and one-line errors."""

import json
import math

import numpy as np
import pytest

from sharedtable.cli import run
from sharedtable.robots.placement import TablePlacement, rot_z


def _err(capsys):
    cap = capsys.readouterr()
    assert cap.err.startswith("error:") and "Traceback" not in cap.err
    lines = cap.err.strip().splitlines()  # one error line, and at most a pointer to --help
    assert len(lines) == 1 or (len(lines) == 2 and lines[1].startswith("(see:"))
    return cap.err


def test_reach_reports_every_cell_and_slot(capsys):
    assert run(["robot", "reach", "--layout", "easy"]) == 0
    assert capsys.readouterr().out.startswith("111/111 cells and slots reachable")
    assert run(["robot", "reach", "--json"]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert len(rows) == 111 and all(r["ok"] for r in rows)


def test_reach_refuses_a_placement_out_of_reach(tmp_path, capsys):
    far = TablePlacement(rot_z(math.pi / 2), -rot_z(math.pi / 2) @ np.array([0.0, 1.2, 0.0]))
    far.save(tmp_path / "far.json")
    assert run(["robot", "reach", "--placement", str(tmp_path / "far.json")]) == 2
    assert "out of the UR5's reach" in _err(capsys)


def test_trial_json(capsys):
    argv = ["robot", "trial", "--layout", "hard", "--robot", "supportive", "--json"]
    assert run(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["robot_actions"] == 8 and out["supportive_actions"] == 2
    total = sum(a["duration_s"] for a in out["actions"])
    assert out["robot_time_s"] == pytest.approx(total, abs=1e-3)
    assert out["joint_speed_rad_s"] == 0.314
    assert run([*argv, "--joint-speed", "0.628"]) == 0
    faster = json.loads(capsys.readouterr().out)
    assert faster["robot_time_s"] < out["robot_time_s"]


@pytest.mark.parametrize(
    "extra, expect",
    [
        (["--seed", "-3"], "--seed"),
        (["--joint-speed", "0"], "--joint-speed"),
        (["--joint-speed", "nan"], "--joint-speed"),
        (["--joint-speed", "4"], "pi rad/s"),
        (["--hover", "nan"], "hover_height_m"),
        (["--hover", "0.01"], "hover height"),
        (["--gripper", "-1"], "gripper_time_s"),
        (["--backend", "nope"], "unknown robot backend"),
        (["--backend", "ur-rtde"], "--dry-run"),
        (["--backend", "ur-rtde", "--dry-run"], "--commands"),
        (["--dry-run"], "ur-rtde"),
        (["--backend", "ur-rtde", "--dry-run", "--commands", "cmds.txt"], "must end in"),
        (["--placement", "missing.json"], "not found"),
        (["--robot", "clever"], "unknown robot policy"),
    ],
)
def test_trial_bad_inputs(extra, expect, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert run(["robot", "trial", *extra]) == 2
    assert expect in _err(capsys)
    assert list(tmp_path.iterdir()) == []


def test_corrupt_placement_file(tmp_path, capsys):
    bad = tmp_path / "p.json"
    bad.write_text('{"format": "sharedtable-robot-placement", "version": 1, "rotation": [[2]]}')
    assert run(["robot", "trial", "--placement", str(bad)]) == 2
    assert "p.json" in _err(capsys)
    bad.write_text("{")
    assert run(["robot", "reach", "--placement", str(bad)]) == 2
    assert "corrupt" in _err(capsys)
