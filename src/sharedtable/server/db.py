"""Database engines and sessions: a SQLite file by default, PostgreSQL by URL (psycopg 3).

Every write is one transaction committed before the server answers, so an answer the
participant saw accepted is on disk: SQLite runs in WAL mode with ``synchronous=FULL`` and a
busy timeout (concurrent writers wait instead of failing), foreign keys on.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from sqlalchemy import Engine, create_engine, event
from sqlalchemy.engine import make_url
from sqlalchemy.exc import ArgumentError
from sqlalchemy.orm import Session, sessionmaker

from sharedtable.errors import SharedTableError

DEFAULT_DB = "sqlite:///sharedtable-study.db"
"""The default database: a SQLite file in the current folder."""

SQLITE_BUSY_TIMEOUT_MS = 10_000


def normalize_url(url: str) -> str:
    """A SQLAlchemy URL: a plain path means a SQLite file, ``postgresql://`` uses psycopg 3.

    Raises:
        SharedTableError: For a URL SQLAlchemy cannot parse or a database we do not support.
    """
    text = url.strip()
    if "://" not in text:
        return f"sqlite:///{Path(text).expanduser()}"
    try:
        parsed = make_url(text)
    except ArgumentError as exc:
        raise SharedTableError(f"cannot parse database URL {url!r}") from exc
    if parsed.drivername in ("postgresql", "postgres"):
        return parsed.set(drivername="postgresql+psycopg").render_as_string(hide_password=False)
    if parsed.drivername not in ("sqlite", "postgresql+psycopg"):
        raise SharedTableError(
            f"unsupported database {parsed.drivername!r}; use sqlite:///FILE or postgresql://..."
        )
    return text


def _sqlite_pragmas(connection: Any, _record: Any) -> None:
    cursor = connection.cursor()
    cursor.execute("PRAGMA journal_mode=WAL")
    cursor.execute("PRAGMA synchronous=FULL")
    cursor.execute(f"PRAGMA busy_timeout={SQLITE_BUSY_TIMEOUT_MS}")
    cursor.execute("PRAGMA foreign_keys=ON")
    cursor.close()


def make_engine(url: str = DEFAULT_DB) -> Engine:
    """An engine for ``url`` (see :func:`normalize_url`).

    Raises:
        SharedTableError: If the URL is bad or a SQLite file's folder does not exist.
    """
    full = normalize_url(url)
    parsed = make_url(full)
    if parsed.drivername == "sqlite":
        database = parsed.database or ""
        if database and database != ":memory:" and not Path(database).parent.is_dir():
            raise SharedTableError(f"database folder {Path(database).parent} does not exist")
        engine = create_engine(full, connect_args={"check_same_thread": False, "timeout": 10})
        event.listen(engine, "connect", _sqlite_pragmas)
        return engine
    return create_engine(full, pool_pre_ping=True, pool_size=10, max_overflow=20)


def session_factory(engine: Engine) -> sessionmaker[Session]:
    """Sessions that keep loaded objects usable after commit."""
    return sessionmaker(engine, expire_on_commit=False)


@contextmanager
def transaction(factory: sessionmaker[Session]) -> Iterator[Session]:
    """One unit of work: commit on success, roll back on any error."""
    with factory() as session, session.begin():
        yield session
