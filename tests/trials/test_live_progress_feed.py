"""``sharedtable live --db`` publishes its progress per turn (live/publish.py) and marks how
the run ended: finished, failed at the time limit, or interrupted (after the robot's stop)."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("cv2")
pytest.importorskip("scipy")

from sharedtable.board import Owner  # noqa: E402
from sharedtable.cli import run  # noqa: E402
from sharedtable.layout import load_layout  # noqa: E402
from sharedtable.trials.models import TrialProgress  # noqa: E402

BASE = ["live", "--layout", "fig2", "--robot", "task-oriented", "--camera", "synthetic"]
BASE += ["--backend", "sim", "--fps", "15"]


def _argv(study, *extra: str) -> list[str]:
    n = study.schedule.index(("task-oriented", "fig2")) + 1
    return [*BASE, "--db", study.path, "--participant", study.code, "--trial", str(n), *extra]


def _progress(study) -> TrialProgress:
    with study.db.read() as session:
        rows = session.query(TrialProgress).all()
    assert len(rows) == 1
    return rows[0]


@pytest.mark.slow
def test_a_finished_trial_leaves_its_last_turn_and_finished(capsys, lab_study):
    assert run([*_argv(lab_study), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    row = _progress(lab_study)
    assert (row.status, row.reason) == ("finished", None)
    assert row.turn == out["turns"] and row.safety_stops == out["safety_stops"]
    lay = load_layout("fig2")
    assert row.placed == row.blocks == len(lay.state.blocks)
    assert {b: place for b, (place, _, _) in row.board.items()} == {
        b.id: str(b.destination) for b in lay.state.blocks
    }
    assert len(row.robot["segments"]) == len(row.robot["radii"]) == 2  # the planar robot
    robot_base = lay.geometry.arm(Owner.ROBOT).base_xy
    assert row.robot["segments"][0][0] == pytest.approx(list(robot_base))  # its shoulder
    assert row.time_s == pytest.approx(out["task_time_s"], abs=0.2)
    assert row.ended_at is not None and row.ended_at >= row.started_at


@pytest.mark.slow
def test_a_trial_at_its_time_limit_is_marked_failed(capsys, lab_study):
    assert run(_argv(lab_study, "--max-time", "3")) == 2
    assert "the trial did not finish" in capsys.readouterr().err
    row = _progress(lab_study)
    assert row.status == "failed" and "at its time limit" in row.reason
    assert row.placed < row.blocks


@pytest.mark.slow
def test_an_error_mid_trial_stops_the_robot_then_marks_the_run_interrupted(
    capsys, lab_study, monkeypatch
):
    import sharedtable.live.rig as rig_module
    from sharedtable.errors import SharedTableError
    from sharedtable.trials.progress import ProgressPublisher

    events = []
    real_run, real_end = rig_module.run_trial, ProgressPublisher.end

    def one_turn_then_fail(rig, robot, seed=0, robot_options=None, on_turn=None):
        real_stop = rig.arm.stop
        rig.arm.stop = lambda: (events.append("robot stop"), real_stop())

        def turn(outcome):
            on_turn(outcome)
            events.append("turn published")
            raise SharedTableError("the camera stream ended during the trial")

        return real_run(rig, robot, seed, robot_options, on_turn=turn)

    monkeypatch.setattr(rig_module, "run_trial", one_turn_then_fail)
    monkeypatch.setattr(
        ProgressPublisher, "end", lambda self, *a: (events.append("ended"), real_end(self, *a))
    )
    assert run(_argv(lab_study)) == 2
    assert "the camera stream ended" in capsys.readouterr().err
    assert events == ["turn published", "robot stop", "ended"]
    row = _progress(lab_study)
    assert (row.status, row.turn) == ("interrupted", 1)
    assert row.reason == "the camera stream ended during the trial"


@pytest.mark.slow
def test_the_camera_frames_are_published_while_the_trial_runs_and_deleted_at_its_end(
    capsys, lab_study, monkeypatch
):
    import cv2
    import numpy as np

    from sharedtable.live import frame_feed
    from sharedtable.trials.progress import ProgressPublisher

    frames: list[tuple[bytes, float, str]] = []  # each published frame and the row's status
    real_publish = ProgressPublisher.publish_frame

    def publish_frame(self, jpeg, t_s):
        real_publish(self, jpeg, t_s)
        with self.db.read() as session:
            row = session.get(TrialProgress, self.trial_id)
            frames.append((row.frame_jpeg, row.frame_t_s, row.status))

    monkeypatch.setattr(frame_feed, "FRAME_INTERVAL_S", 0.02)  # several in a quick trial
    monkeypatch.setattr(ProgressPublisher, "publish_frame", publish_frame)
    assert run(_argv(lab_study)) == 0
    assert len(frames) >= 2, "fewer than two frames published during the trial"
    for jpeg, _, status in frames:  # as written into the row: the camera's picture, small
        image = cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)
        assert status == "running" and image.shape[1] == frame_feed.FRAME_WIDTH_PX
    assert all(t >= 0 for _, t, _ in frames)  # the setup clock, then the trial clock
    with lab_study.db.read() as session:
        row = session.query(TrialProgress).one()
        assert row.status == "finished" and (row.frame_jpeg, row.frame_at) == (None, None)

    frames.clear()  # --no-db-frames: the same trial publishes none
    n = lab_study.schedule.index(("task-oriented", "easy")) + 1
    argv = [*BASE, "--db", lab_study.path, "--participant", lab_study.code, "--trial", str(n)]
    assert run([*argv, "--layout", "easy", "--max-time", "2", "--no-db-frames"]) == 2
    assert frames == []
    capsys.readouterr()


def test_no_db_frames_goes_with_db(capsys):
    assert run([*BASE, "--no-db-frames"]) == 2
    assert "--no-db-frames go with --db" in capsys.readouterr().err
