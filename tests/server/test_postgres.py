"""The same server on PostgreSQL (psycopg 3), when a server is reachable.

The URL comes from ``SHAREDTABLE_TEST_POSTGRES`` (default
``postgresql://sharedtable:sharedtable@127.0.0.1:5432/postgres``, the role ``.ci/run`` creates).
Each test run makes its own database and drops it. Without a reachable server the tests skip,
unless ``SHAREDTABLE_REQUIRE_POSTGRES=1`` (set by ``.ci/run``), where they fail.
"""

from __future__ import annotations

import importlib
import os
import secrets
from concurrent.futures import ThreadPoolExecutor

import pytest
from server_helpers import ANSWERS, MEASURES, consent, enrol, logged_in, staff_post

from sharedtable.trials.db import redact

DEFAULT_URL = "postgresql://sharedtable:sharedtable@127.0.0.1:5432/postgres"


REQUIRED = os.environ.get("SHAREDTABLE_REQUIRE_POSTGRES") == "1"


@pytest.fixture(scope="module")
def pg_url():
    # The REQUIRE check first: in CI (.ci/run) a missing psycopg fails instead of skipping.
    psycopg = importlib.import_module("psycopg") if REQUIRED else pytest.importorskip("psycopg")
    admin = os.environ.get("SHAREDTABLE_TEST_POSTGRES", DEFAULT_URL)
    try:
        connection = psycopg.connect(admin, connect_timeout=5, autocommit=True)
    except psycopg.OperationalError as exc:
        reason = f"no PostgreSQL server at {redact(admin)} ({str(exc).strip().splitlines()[0]})"
        if REQUIRED:
            pytest.fail(reason)
        pytest.skip(reason)
    name = f"sharedtable_test_{secrets.token_hex(4)}"
    with connection:
        connection.execute(f'CREATE DATABASE "{name}"')
        base, _, _ = admin.rpartition("/")
        yield f"{base}/{name}"
        connection.execute(f'DROP DATABASE "{name}" WITH (FORCE)')


@pytest.fixture()
def pg_client(pg_url):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from fastapi.testclient import TestClient

    from sharedtable.server.app import create_app

    app = create_app(pg_url)
    assert app.state.engine.dialect.name == "postgresql"
    assert app.state.engine.dialect.driver == "psycopg"
    with logged_in(TestClient(app)) as client:
        yield client
    app.state.engine.dispose()


def test_a_study_on_postgresql(pg_client, tmp_path):
    from sharedtable.study.schema import read_trials

    people = [enrol(pg_client) for _ in range(4)]
    for p in people:
        for k in range(4):
            url = f"/api/participants/{p['id']}/trials/{k}"
            assert pg_client.post(f"{url}/measures", json=MEASURES).status_code == 201
            assert pg_client.post(f"{url}/responses", json=ANSWERS).status_code == 201
    url = f"/api/participants/{people[0]['id']}/trials/0"
    assert pg_client.post(f"{url}/responses", json=ANSWERS).status_code == 409
    assert pg_client.post(f"{url}/measures", json=MEASURES).status_code == 409
    forged = pg_client.post(
        f"/api/participants/{people[1]['id']}/trials/0/responses",
        json={**ANSWERS, "code": people[2]["code"]},
    )
    assert forged.status_code == 403
    bad = pg_client.post(f"/api/participants/{people[1]['id']}/trials/0/responses", json={})
    assert bad.status_code == 422
    target = tmp_path / "pg.csv"
    target.write_text(pg_client.get("/api/export.csv").text, encoding="utf-8")
    trials = read_trials(target)
    assert len(trials) == 16 and not trials["excluded"].any()


def test_concurrent_duplicates_store_exactly_one_on_postgresql(pg_client):
    p = enrol(pg_client)
    url = f"/api/participants/{p['id']}/trials/1/responses"
    with ThreadPoolExecutor(8) as pool:
        codes = list(pool.map(lambda q: pg_client.post(url, json={**ANSWERS, "q2": q}).status_code,
                              [1, 2, 3, 4, 5, 1, 2, 3]))  # fmt: skip
    assert sorted(codes) == [201] + [409] * 7


def test_the_database_constraints_refuse_what_the_code_would_refuse(pg_client, pg_url):
    # Integrity lives in the schema too: a direct insert of a 6 fails in the database.
    from sqlalchemy import text
    from sqlalchemy.exc import IntegrityError

    from sharedtable.trials.db import make_db_engine

    pg_client.post("/api/participants", json={})
    engine = make_db_engine(pg_url)
    with engine.connect() as db:
        trial = db.execute(text("SELECT id FROM trials ORDER BY id LIMIT 1")).scalar_one()
        columns = ", ".join(ANSWERS)
        values = ", ".join(str(v) for v in {**ANSWERS, "q1": 6}.values())
        with pytest.raises(IntegrityError, match="ck_response_q1"):
            db.execute(text(
                f"INSERT INTO responses (trial_id, {columns}, submitted_at) "
                f"VALUES ({trial}, {values}, now())"
            ))  # fmt: skip
    engine.dispose()


def test_concurrent_enrolments_take_distinct_positions_on_postgresql(pg_client):
    with ThreadPoolExecutor(8) as pool:
        people = list(pool.map(lambda _: pg_client.post("/api/participants", json={}), range(16)))
    assert [r.status_code for r in people] == [201] * 16
    _no_position_twice(pg_client)


def _no_position_twice(client) -> None:
    from collections import Counter

    from sqlalchemy import text

    with client.app.state.db.read() as session:
        rows = session.execute(text("SELECT position FROM participants")).scalars().all()
    positions = Counter(rows)
    assert max(positions.values()) == 1  # no position twice


def test_an_in_browser_trial_on_postgresql(pg_url):
    """Migration 0003 (a column added in place, a partial unique index) and one attempt."""
    import warnings

    from sqlalchemy.exc import IntegrityError

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from fastapi.testclient import TestClient

    from sharedtable.server.app import create_app
    from sharedtable.server.attempts import finish_attempt, play_purpose, play_ticket, start_attempt
    from sharedtable.server.responses import DemographicAnswers, form_token, record_demographics
    from sharedtable.server.studies import participant_by_id
    from sharedtable.trials.models import PlayAttempt
    from sharedtable.trials.records import Measures

    app = create_app(pg_url)
    with logged_in(TestClient(app)) as client:
        made = staff_post(client, "/experimenter/studies", {"name": "pg", "trial_mode": "browser"})
        assert made.status_code == 200 and "played in the browser" in made.text
        p = client.post("/api/participants", json={"study": "pg"}).json()
        assert consent(client, p["code"]).status_code == 200
        db = app.state.db
        with db.write() as session:
            person = participant_by_id(session, p["id"])
            token = form_token(person, play_purpose(0))
            answers = DemographicAnswers(
                age=40, gender="female", handedness="right", robot_experience=3
            )
            record_demographics(session, person, answers)
        with db.write() as session:
            attempt = start_attempt(session, play_ticket(session, p["code"], 0, token), seed=5)
        with pytest.raises(IntegrityError), db.write() as session:  # one running attempt
            session.add(PlayAttempt(trial_id=attempt.trial_id, number=9, seed=1, status="running"))
        with db.write() as session:
            finish_attempt(session, attempt.id, Measures(**MEASURES), ["H1"])
        with db.read() as session:
            trial = participant_by_id(session, p["id"]).trials[0]
            assert (trial.status, trial.source, trial.safety_stops) == ("done", "browser", 2)
            assert [a.status for a in trial.attempts] == ["finished"]
    app.state.engine.dispose()


def test_study_serve_on_postgresql_prints_the_url_without_its_password(pg_url):
    """The start line names the database with its password as ``***`` (issue 24)."""
    from server_helpers import ServerProcess
    from sqlalchemy.engine import make_url

    password = make_url(pg_url).password
    assert password
    server = ServerProcess(pg_url).start()
    server.stop()
    log = server.process.stderr.read().decode()
    assert f"(database {redact(pg_url)})" in log and ":***@" in log
    assert all(f":{password}@" not in line for line in log.splitlines()), log


def test_a_live_trials_progress_round_trips_on_postgresql(pg_client):
    """The progress row's JSON and times on PostgreSQL, read back by the experimenter's route."""
    from sharedtable.layout import load_layout
    from sharedtable.trials.progress import ProgressPublisher, board_cells, snapshot

    p = enrol(pg_client)
    lay = load_layout(p["schedule"][0]["scenario"])
    publisher = ProgressPublisher.for_trial(pg_client.app.state.db, p["code"], 0)
    publisher.start(snapshot(lay.state, lay.geometry))
    arm = {"segments": [[[0.0, 0.39], [0.2, 0.3]]], "radii": [0.035], "stopped": False}
    publisher.publish(snapshot(lay.state, lay.geometry, 1, 4.5, 1, arm))
    jpeg = bytes(range(256)) * 40  # every byte value (bytea), 10 KB
    publisher.publish_frame(jpeg, 4.75)
    running = pg_client.get(f"/api/participants/{p['id']}/live").json()["progress"]
    assert running["frame"]["t_s"] == 4.75 and running["frame"]["at"].endswith("+00:00")
    assert pg_client.get(running["frame"]["url"]).content == jpeg
    publisher.end("finished")
    assert pg_client.get(running["frame"]["url"]).status_code == 404  # deleted at the end
    progress = pg_client.get(f"/api/participants/{p['id']}/live").json()["progress"]
    assert (progress["status"], progress["turn"], progress["safety_stops"]) == ("finished", 1, 1)
    assert progress["board"] == board_cells(lay.state, lay.geometry) and progress["arm"] == arm
    assert progress["updated_at"].endswith("+00:00") and 0 <= progress["age_s"] < 60
