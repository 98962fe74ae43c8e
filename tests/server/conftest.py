"""Shared fixtures of the study-server tests: apps on SQLite files, a server subprocess,
headless Chromium (Playwright) and the screenshot folder."""

from __future__ import annotations

import os
import shutil
import warnings
from collections.abc import Iterator
from pathlib import Path

import pytest

pytest.importorskip("fastapi")
pytest.importorskip("sqlalchemy")

from server_helpers import CHROMIUM, CHROMIUM_ARGS, ServerProcess  # noqa: E402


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


@pytest.fixture(scope="module")
def browser():
    """Headless Debian chromium; skips without it unless ``SHAREDTABLE_REQUIRE_CHROMIUM=1``."""
    reason = ""
    if not (Path(CHROMIUM).is_file() or shutil.which(CHROMIUM)):
        reason = f"chromium not found at {CHROMIUM} (apt-get install chromium)"
    sync_api = pytest.importorskip("playwright.sync_api")
    if reason:
        if os.environ.get("SHAREDTABLE_REQUIRE_CHROMIUM") == "1":
            pytest.fail(reason)
        pytest.skip(reason)
    with sync_api.sync_playwright() as playwright:
        instance = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield instance
        instance.close()


@pytest.fixture()
def shots(tmp_path) -> Path:
    """Where screenshots go: ``$SHAREDTABLE_SCREENSHOTS`` (e.g. ``docs/img``), else a tmp dir."""
    folder = Path(os.environ.get("SHAREDTABLE_SCREENSHOTS", tmp_path / "shots"))
    folder.mkdir(parents=True, exist_ok=True)
    return folder
