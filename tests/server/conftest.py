"""Shared fixtures of the study-server tests: apps on SQLite files, a server subprocess."""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from pathlib import Path

import pytest

pytest.importorskip("fastapi")
pytest.importorskip("sqlalchemy")

from server_helpers import ServerProcess  # noqa: E402


@pytest.fixture()
def db_url(tmp_path: Path) -> str:
    """A fresh SQLite database file."""
    return f"sqlite:///{tmp_path / 'study.db'}"


@pytest.fixture()
def client(db_url: str):
    """A test client of a server on a fresh SQLite database."""
    with warnings.catch_warnings():  # starlette's note about httpx2
        warnings.simplefilter("ignore")
        from fastapi.testclient import TestClient

    from sharedtable.server.app import create_app

    with TestClient(create_app(db_url)) as test_client:
        yield test_client


@pytest.fixture()
def server(db_url: str) -> Iterator[ServerProcess]:
    """A running server subprocess on a fresh SQLite file."""
    process = ServerProcess(db_url).start()
    yield process
    process.stop()
