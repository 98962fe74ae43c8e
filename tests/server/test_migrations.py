"""Alembic: a database made by the first migration upgrades with its data; models == migrations."""

from __future__ import annotations

from sqlalchemy import inspect, text


def test_a_database_of_the_first_migration_upgrades_keeping_its_data(tmp_path):
    from sharedtable.trials.db import make_db_engine
    from sharedtable.trials.migrate import current_revision, head_revision, upgrade

    engine = make_db_engine(f"sqlite:///{tmp_path / 'old.db'}")
    assert upgrade(engine, "0001") == "0001"
    assert "demographics" not in inspect(engine).get_table_names()
    with engine.begin() as db:  # a study run under the first schema
        db.execute(text(
            "INSERT INTO studies (id, name, design, scheme, secret, created_at) VALUES (1, 'old', "
            "'{\"robot\": [\"task-oriented\", \"supportive\"], \"scenario\": [\"easy\", \"hard\"],"
            " \"letters\": {}}', 'paper', 'x', '2026-01-01')"
        ))  # fmt: skip
        db.execute(text(
            "INSERT INTO participants (id, study_id, code, position, created_at, consented_at) "
            "VALUES (1, 1, 'ABCDEF', 0, '2026-01-01', '2026-01-01')"
        ))  # fmt: skip
        db.execute(text(
            "INSERT INTO trials (id, participant_id, position, robot, scenario, letter, status, "
            "safety_stops, robot_time_s, human_time_s, human_idle_ratio, "
            "robot_supportive_actions, human_supportive_actions, recorded_at) VALUES "
            "(1, 1, 0, 'supportive', 'hard', 'B', 'done', 3, 200.5, 70.0, 0.3, 2, 0, '2026-01-01')"
        ))  # fmt: skip
    assert upgrade(engine) == head_revision() == current_revision(engine)
    assert {"demographics", "trial_progress"} <= set(inspect(engine).get_table_names())
    with engine.connect() as db:
        row = db.execute(text("SELECT code, consent_source FROM participants")).one()
        trial = db.execute(text("SELECT robot_time_s, source FROM trials")).one()
    assert (row.code, row.consent_source) == ("ABCDEF", "page")  # consented before 0004
    assert (trial.robot_time_s, trial.source) == (200.5, "experimenter")
    assert upgrade(engine) == head_revision()  # idempotent


def test_the_migrations_build_exactly_the_models(tmp_path):
    from alembic.autogenerate import compare_metadata
    from alembic.runtime.migration import MigrationContext

    from sharedtable.trials.db import make_db_engine
    from sharedtable.trials.migrate import upgrade
    from sharedtable.trials.models import Base

    engine = make_db_engine(f"sqlite:///{tmp_path / 'new.db'}")
    upgrade(engine)
    with engine.connect() as db:
        assert compare_metadata(MigrationContext.configure(db), Base.metadata) == []
    checks = {c["name"] for c in inspect(engine).get_check_constraints("responses")}
    assert {f"ck_response_{i}" for i in ("q1", "i5")} <= checks


def test_the_cli_upgrades_and_exports(tmp_path, capsys):
    from sharedtable.cli import run

    db = f"sqlite:///{tmp_path / 'cli.db'}"
    assert run(["study", "upgrade", "--db", db]) == 0
    assert "schema empty -> 0006" in capsys.readouterr().out
    assert run(["study", "export", "--db", db, "-o", str(tmp_path / "t.csv")]) == 2
    assert "no study named 'default'" in capsys.readouterr().err
    assert run(["study", "export", "--db", "mysql://x/y", "-o", str(tmp_path / "t.csv")]) == 2
    assert "unsupported database 'mysql'" in capsys.readouterr().err
    missing = f"sqlite:///{tmp_path / 'no' / 'x.db'}"
    assert run(["study", "upgrade", "--db", missing]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_study_export_writes_csv_and_parquet_that_analyze_reads(client, db_url, tmp_path, capsys):
    from server_helpers import ANSWERS, MEASURES, enrol

    from sharedtable.cli import run
    from sharedtable.study.schema import read_trials

    for index in range(3):
        p = enrol(client)
        for k in range(4):
            url = f"/api/participants/{p['id']}/trials/{k}"
            client.post(f"{url}/measures", json={**MEASURES, "safety_stops": index + k})
            client.post(f"{url}/responses", json={**ANSWERS, "q2": 1 + (index + k) % 5})
    csv_file, parquet_file = tmp_path / "t.csv", tmp_path / "t.parquet"
    for target in (csv_file, parquet_file):
        assert run(["study", "export", "--db", db_url, "-o", str(target)]) == 0
        assert "wrote 12 trials of study 'default'" in capsys.readouterr().out
    a, b = read_trials(csv_file), read_trials(parquet_file)
    assert len(a) == 12 and a["safety_stops"].tolist() == b["safety_stops"].tolist()
    assert run(["study", "export", "--db", db_url, "-o", str(csv_file)]) == 2
    assert "exists; pass --force" in capsys.readouterr().err
    assert run(["analyze", str(parquet_file), "--bootstrap", "20"]) == 0
    assert "N = 3 (12 trials)" in capsys.readouterr().out


def test_a_live_trials_progress_row_of_0005_keeps_its_data_and_gets_no_frame(tmp_path):
    from sharedtable.trials.db import make_db_engine
    from sharedtable.trials.migrate import upgrade

    engine = make_db_engine(f"sqlite:///{tmp_path / 'progress.db'}")
    assert upgrade(engine, "0005") == "0005"
    with engine.begin() as db:
        db.execute(text(
            "INSERT INTO studies (id, name, design, scheme, secret, created_at) VALUES (1, 'lab', "
            "'{}', 'paper', 'x', '2026-01-01')"
        ))  # fmt: skip
        db.execute(text(
            "INSERT INTO participants (id, study_id, code, position, created_at) "
            "VALUES (1, 1, 'ABCDEF', 0, '2026-01-01')"
        ))  # fmt: skip
        db.execute(text(
            "INSERT INTO trials (id, participant_id, position, robot, scenario, letter, status) "
            "VALUES (1, 1, 0, 'supportive', 'easy', 'B', 'scheduled')"
        ))  # fmt: skip
        db.execute(text(
            "INSERT INTO trial_progress (trial_id, status, turn, time_s, placed, blocks, "
            "safety_stops, board, started_at, updated_at) VALUES (1, 'running', 3, 12.5, 2, 12, "
            "1, '{}', '2026-01-01', '2026-01-01')"
        ))  # fmt: skip
    assert upgrade(engine) == "0006"
    with engine.connect() as db:
        row = db.execute(text("SELECT turn, time_s, frame_jpeg, frame_at FROM trial_progress"))
        assert row.one() == (3, 12.5, None, None)
