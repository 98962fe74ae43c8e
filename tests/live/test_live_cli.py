"""``sharedtable live``: bad input is one error line before anything moves; a trial prints the
keys of ``simulate``, writes its frame log and the dry run's commands, and records into the
study database."""

import json

import numpy as np
import pytest

pytest.importorskip("cv2")
pytest.importorskip("scipy")

from sharedtable.cli import run  # noqa: E402

BASE = ["live", "--layout", "fig2", "--robot", "task-oriented", "--camera", "synthetic"]


def _error(capsys, argv) -> str:
    assert run(argv) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), captured.err
    assert "Traceback" not in captured.err
    return lines[0]


@pytest.mark.parametrize(
    "extra,message",
    [
        (["--backend", "ur9"], "unknown backend 'ur9'"),
        (["--backend", "ur-rtde"], "real robot needs a live camera"),
        (["--backend", "ur-rtde", "--dry-run"], "needs --commands FILE"),
        (["--backend", "sim", "--host", "10.0.0.2"], "are for the ur-rtde backend"),
        (["--backend", "sim", "--calib", "c.json"], "--calib is for a device camera"),
        (["--backend", "sim", "--drop-frames", "1.5"], "--drop-frames must be in [0, 1)"),
        (["--backend", "sim", "--scan-delay", "-1"], "--scan-delay must be in 0..60 s"),
        (["--backend", "sim", "--max-time", "0"], "--max-time must be in (0, 3600]"),
        (["--backend", "sim", "--participant", "ABC"], "go with --db"),
        (["--backend", "sim", "--db", "x.db"], "needs --participant"),
        (["--backend", "sim", "--fps", "0"], "frame rate must be in"),
        (["--backend", "sim", "--resolution", "20x10"], "resolution 20x10 px out of range"),
        (["--backend", "sim", "--safety", "nope"], "unknown safety model 'nope'"),
        (["--backend", "sim", "--safety", "ssm", "--safety-set", "foo=1"], "unknown key 'foo'"),
        (["--backend", "sim", "--safety", "ssm", "--fps", "5"], "shorter than the engine's"),
        (["--backend", "sim", "--engine", "symbolic"], "films the arms of the sim engine's"),
    ],
)
def test_bad_input_is_one_error_line(capsys, extra, message):
    assert message in _error(capsys, BASE + extra)


def test_cameras_that_are_not_a_live_table_are_refused(capsys, tmp_path):
    video = tmp_path / "clip.avi"
    video.write_bytes(b"not really a video")
    argv = ["live", "--layout", "fig2", "--robot", "supportive", "--backend", "sim"]
    assert "not a video" in _error(capsys, argv + ["--camera", str(video)])
    assert "needs --calib" in _error(capsys, argv + ["--camera", "0"])
    calib = tmp_path / "calib.json"
    calib.write_text("{}")
    msg = _error(capsys, argv + ["--camera", "device:0", "--calib", str(calib)])
    assert "sim backend is the simulated table's" in msg
    device = ["live", "--layout", "fig2", "--robot", "supportive", "--backend", "ur5-kinematic"]
    device += ["--camera", "device:0", "--calib", str(calib), "--safety", "ssm"]
    assert "are the simulated table's: --camera synthetic" in _error(capsys, device)


def test_outputs_and_the_database_are_checked_before_the_trial(capsys, tmp_path):
    log = tmp_path / "frames.jsonl"
    log.write_text("old")
    argv = BASE + ["--backend", "sim"]
    assert "exists; pass --force" in _error(capsys, argv + ["--log", str(log)])
    assert log.read_text() == "old"
    assert "folder" in _error(capsys, argv + ["--log", str(tmp_path / "no" / "f.jsonl")])
    msg = _error(capsys, argv + ["--db", str(tmp_path / "none.db"), "--participant", "ABC"])
    assert "no study database at" in msg and not (tmp_path / "none.db").exists()
    assert "must end in" in _error(capsys, argv + ["--video", str(tmp_path / "v.avi")])
    dry = [*BASE, "--backend", "ur-rtde", "--dry-run", "--commands", str(tmp_path / "c.jsonl")]
    msg = _error(capsys, dry + ["--db", str(tmp_path / "lab.db"), "--participant", "ABC"])
    assert "dry run's robot time is not a measurement" in msg


@pytest.mark.slow
def test_a_trial_prints_the_keys_of_simulate_and_writes_its_frame_log(capsys, tmp_path):
    assert (
        run(["simulate", "fig2", "--robot", "task-oriented", "--human", "closest", "--json"]) == 0
    )
    sim = json.loads(capsys.readouterr().out)
    log = tmp_path / "frames.jsonl"
    argv = BASE + ["--backend", "sim", "--human", "closest", "--json", "--log", str(log)]
    assert run(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(sim) - {"parameters"} <= set(out)
    for key in set(sim) - {"parameters"}:
        assert type(out[key]) is type(sim[key]), key
    assert [t["turn"] for t in out["history"]] == list(range(1, out["turns"] + 1))
    assert out["all_placed"] and not out["failed"] and out["collisions"] == 0
    assert out["slowdown_time_s"] == 0.0  # stop never slows
    assert out["min_separation_margin_m"] >= 0.0  # measured (the clearance minus stop distance)
    assert out["task_time_s"] == pytest.approx(sim["task_time_s"], rel=0.1)
    assert out["live"]["frames"] > 100 and out["parameters"]["backend"] == "sim"
    lines = log.read_text().splitlines()
    assert json.loads(lines[0])["log"] == "sharedtable-live"
    assert sum('"frame"' in line for line in lines) == out["live"]["frames"]


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["sim", "ur5-kinematic"])
def test_under_ssm_a_trial_slows_the_robot_and_measures_its_separation_margin(capsys, backend):
    argv = BASE + ["--backend", backend, "--human", "closest", "--safety", "ssm", "--json"]
    assert run([*argv, "--fps", "15"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["all_placed"] and not out["failed"]
    assert out["collisions"] == 0 and out["live"]["true_collisions"] == 0
    assert out["parameters"]["safety"] == "ssm"
    assert out["slowdown_time_s"] > 0.0  # it slowed, not only stopped
    assert out["min_separation_margin_m"] >= 0.0  # measured (not null), never inside S_p


@pytest.mark.slow
def test_a_trial_shows_its_progress_and_a_readable_summary_and_writes_its_video(capsys, tmp_path):
    iio = pytest.importorskip("imageio_ffmpeg")
    video, log = tmp_path / "trial.mp4", tmp_path / "frames.jsonl"
    argv = BASE + ["--backend", "sim", "--human", "closest", "--video", str(video)]
    assert run([*argv, "--log", str(log)]) == 0
    captured = capsys.readouterr()
    out = captured.out.splitlines()
    assert out[0] == (
        "fig2: task-oriented robot, sim backend, synthetic camera, simulated person (closest), "
        "seed 0"
    )
    n = int(out[1].split()[3])
    assert out[1] == f"trial finished after {n} turns; every block placed"
    turns = captured.err.splitlines()  # stderr is not a terminal here: a line per turn
    assert [t.split()[1] for t in turns] == [str(k + 1) for k in range(n)]
    assert "placed 4/4" in turns[-1] and all(t.endswith(" fps") for t in turns)
    rows = {line.split()[0]: line.split()[1] for line in out if line.startswith("  ")}
    assert rows["collisions"] == "0" and rows["true_collisions"] == "0"
    meaning = {line.split()[0]: line for line in out if line.startswith("  ")}
    assert "perceived" in meaning["min_clearance_m"] and "truth" in meaning["true_collisions"]
    # The video: one picture per frame the loop took (all processed, none lost here).
    frames = sum('"frame"' in line for line in log.read_text().splitlines())
    assert rows["frames"] == str(frames) and rows["frames_lost"] == "0"
    reader = iio.read_frames(str(video))
    meta = next(reader)
    assert meta["size"] == (640, 480) and meta["fps"] == 30.0
    assert sum(1 for _ in reader) == frames


@pytest.mark.slow
def test_the_dry_run_writes_its_command_sequence_and_measures_no_robot_time(capsys, tmp_path):
    cmds = tmp_path / "cmds.jsonl"
    argv = [*BASE[:4], "supportive", *BASE[5:], "--backend", "ur-rtde", "--dry-run"]
    argv += ["--commands", str(cmds), "--human", "closest", "--scan-delay", "0", "--json"]
    assert run([*argv, "--quiet"]) == 0
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert captured.err == ""  # --quiet
    calls = [json.loads(line) for line in cmds.read_text().splitlines()]
    assert calls[0]["call"] == "setTcp" and calls[1]["call"] == "moveJ"
    assert sum(c["call"] == "setStandardDigitalOut" for c in calls) == 2 * 2  # two actions
    assert [c["call"] for c in calls[-4:]][1:] == ["stopScript", "disconnect", "disconnect"]
    assert out["all_placed"] and out["contentions"] == 1
    assert out["robot_time_s"] is None and out["live"]["robot_time_measured"] is False
    assert out["collisions"] == 0 and out["live"]["true_collisions"] == 0
    floats = list(_floats(out))
    assert len(floats) > 10 and all(round(v, 9) == v for v in floats)  # rounded, as every JSON


def _floats(obj):
    """Every float in a JSON value."""
    if isinstance(obj, float):
        yield obj
    elif isinstance(obj, dict):
        for v in obj.values():
            yield from _floats(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from _floats(v)


@pytest.fixture()
def study(tmp_path):
    """A study database whose scenarios include fig2, with one participant who consented
    on paper and one who did not."""
    pytest.importorskip("sqlalchemy")
    from sharedtable.server.consent import give_consent
    from sharedtable.server.studies import add_participant, create_study
    from sharedtable.study.design import Design
    from sharedtable.trials.db import Database, make_db_engine
    from sharedtable.trials.migrate import upgrade

    path = tmp_path / "lab.db"
    engine = make_db_engine(str(path))
    upgrade(engine)
    with Database(engine).write() as session:
        st = create_study(
            session, "lab", Design(scenarios=("fig2", "easy")), rng=np.random.default_rng(0)
        )
        p = add_participant(session, st)
        unconsented = add_participant(session, st).code
        give_consent(session, p, "paper")
        schedule = [(t.robot, t.scenario) for t in p.trials]
        code = p.code
    return path, code, schedule, unconsented


@pytest.mark.slow
def test_a_trial_is_recorded_in_the_participants_scheduled_trial(capsys, study):
    path, code, schedule, unconsented = study
    n = schedule.index(("task-oriented", "fig2")) + 1
    refused = _error(
        capsys, BASE + ["--backend", "sim", "--db", str(path), "--participant", unconsented]
    )
    assert f"participant {unconsented} has not consented" in refused
    wrong = schedule.index(("supportive", "fig2")) + 1
    db = ["--db", str(path), "--participant", code.lower()]
    msg = _error(capsys, BASE + ["--backend", "sim", *db, "--trial", str(wrong)])
    assert f"trial {wrong} of {code} is supportive on fig2, not task-oriented on fig2" in msg
    assert run(BASE + ["--backend", "sim", *db, "--trial", str(n), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["recorded"] == {"db": str(path), "participant": code, "trial": n}
    assert "already recorded (live)" in _error(
        capsys, BASE + ["--backend", "sim", *db, "--trial", str(n)]
    )

    from sharedtable.server.export import export_frame
    from sharedtable.server.studies import get_study
    from sharedtable.trials.db import Database, make_db_engine

    with Database(make_db_engine(str(path))).read() as session:
        rows = export_frame(session, get_study(session, "lab"))
    row = rows[rows["order"] == n].iloc[0]
    assert row["safety_stops"] == out["safety_stops"]
    assert row["robot_time_s"] == pytest.approx(out["robot_time_s"])
    assert row["human_time_s"] == pytest.approx(out["human_time_s"])
    assert row["human_idle_ratio"] == pytest.approx(out["human_idle_ratio"])
    assert row["robot_supportive_actions"] == out["supportive_actions"]
    assert row["human_supportive_actions"] == out["human_supportive_actions"]
