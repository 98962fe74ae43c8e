"""The experimenter's password: pages and API ask for it, participant pages do not."""

from __future__ import annotations

import warnings

import pytest

from sharedtable.cli import run
from sharedtable.errors import SharedTableError

PASSWORD = "correct horse"


@pytest.fixture()
def locked(db_url: str):
    """A test client of a server whose experimenter side needs the password."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from fastapi.testclient import TestClient

    from sharedtable.server.app import create_app

    with TestClient(create_app(db_url, experimenter_password=PASSWORD)) as test_client:
        yield test_client


def test_experimenter_side_needs_the_password(locked):
    for path in ("/experimenter", "/api/export.csv"):
        refused = locked.get(path)
        assert refused.status_code == 401, path
        assert refused.headers["www-authenticate"].startswith("Basic")
        for auth in (("experimenter", "wrong"), ("someone", PASSWORD)):
            assert locked.get(path, auth=auth).status_code == 401, (path, auth)
        assert locked.get(path, auth=("experimenter", PASSWORD)).status_code == 200, path
    assert locked.post("/api/participants", json={}).status_code == 401


def test_participant_pages_stay_open_with_the_password_set(locked):
    enrolled = locked.post("/api/participants", json={}, auth=("experimenter", PASSWORD))
    assert enrolled.status_code == 201, enrolled.text
    code = enrolled.json()["code"]
    page = locked.get(f"/participant/{code}")  # no credentials
    assert page.status_code == 200
    assert "consent" in page.text.lower()


def test_no_password_leaves_the_experimenter_side_open(client):
    assert client.get("/experimenter").status_code == 200


def test_an_empty_password_is_refused(db_url, monkeypatch, capsys):
    from sharedtable.server.app import create_app

    with pytest.raises(SharedTableError, match="password is empty"):
        create_app(db_url, experimenter_password="")
    monkeypatch.setenv("SHAREDTABLE_EXPERIMENTER_PASSWORD", "")
    assert run(["study", "serve", "--db", db_url]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: SHAREDTABLE_EXPERIMENTER_PASSWORD is set but empty")
    assert len(err.strip().splitlines()) == 1


def test_study_serve_takes_the_password_from_the_environment(db_url, monkeypatch):
    import httpx
    from server_helpers import ServerProcess

    monkeypatch.setenv("SHAREDTABLE_EXPERIMENTER_PASSWORD", PASSWORD)
    process = ServerProcess(db_url).start()
    try:
        assert httpx.get(f"{process.url}/experimenter").status_code == 401
        good = httpx.get(f"{process.url}/experimenter", auth=("experimenter", PASSWORD))
        assert good.status_code == 200
    finally:
        process.stop()
