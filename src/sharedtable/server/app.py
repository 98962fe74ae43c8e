"""The ASGI application: FastAPI with server-rendered Jinja2 pages over SQLAlchemy.

Why FastAPI: its request bodies are pydantic models (pydantic is already the project's
validation library, so the API's 1-5 and measure ranges are declared once, in
:mod:`~sharedtable.server.trials` and :mod:`~sharedtable.server.responses`), it serves an
OpenAPI description of the JSON API at ``/openapi.json`` for automation, and it is Starlette
underneath, so the pages are plain Jinja2 templates and forms with no JavaScript framework.

Every handler runs one transaction and commits it *before* the response is built, so an
answer the participant saw accepted survives a killed server. Errors answer with one clear
sentence: JSON ``{"error": ...}`` under ``/api``, an HTML page elsewhere.

The app holds the server's live in-browser trials (``app.state.play``, a
:class:`~sharedtable.server.play_hub.PlayHub`): at start it closes, as incomplete, any attempt
a previous server process left running; at shutdown it stops the live ones the same way.
"""

from __future__ import annotations

from collections.abc import AsyncIterator, Callable
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import HTMLResponse, JSONResponse, RedirectResponse
from fastapi.templating import Jinja2Templates
from sqlalchemy import Engine

from sharedtable.errors import SharedTableError
from sharedtable.server.attempts import NotPlayable
from sharedtable.server.db import DEFAULT_DB, Database, make_engine
from sharedtable.server.migrate import upgrade
from sharedtable.server.play_hub import PlayHub, PlayLimits
from sharedtable.server.responses import ForgedSubmission
from sharedtable.server.studies import NotFound
from sharedtable.server.trials import TrialConflict

TEMPLATES = Jinja2Templates(directory=str(Path(__file__).with_name("templates")))


def status_of(error: SharedTableError) -> int:
    """The HTTP status of a refused request."""
    if isinstance(error, NotFound):
        return 404
    if isinstance(error, TrialConflict | NotPlayable):
        return 409
    if isinstance(error, ForgedSubmission):
        return 403
    return 400


def _validation_message(error: RequestValidationError) -> str:
    parts = []
    for problem in error.errors():
        where = ".".join(str(p) for p in problem.get("loc", ()) if p != "body") or "body"
        given = f" (got {problem['input']!r})" if problem.get("type") != "missing" else ""
        parts.append(f"{where}: {problem.get('msg', 'invalid')}{given}")
    return "; ".join(parts) + "; nothing was stored"


def render(request: Request, name: str, status_code: int = 200, **context: Any) -> HTMLResponse:
    """A page from the templates."""
    return TEMPLATES.TemplateResponse(request, name, context, status_code=status_code)


def create_app(
    db: str | Engine = DEFAULT_DB,
    migrate: bool = True,
    play: PlayLimits | None = None,
    play_seeds: Callable[[], int] | None = None,
    experimenter_password: str | None = None,
) -> FastAPI:
    """The study server for database ``db`` (a URL, a path, or an engine).

    Args:
        db: Where the study lives.
        migrate: Bring the schema to the newest migration first.
        play: How in-browser trials run (defaults: :class:`PlayLimits`).
        play_seeds: Draws each in-browser attempt's seed (default: at random; tests pass one).
        experimenter_password: If given, the experimenter's pages and the JSON API ask for HTTP
            Basic credentials (user ``experimenter``; :mod:`~sharedtable.server.auth`).

    Raises:
        SharedTableError: For a bad database URL.
    """
    from fastapi import Depends

    from sharedtable.server import api, experimenter, participant, play_routes
    from sharedtable.server.auth import experimenter_guard

    if experimenter_password is not None and not experimenter_password:
        raise SharedTableError("the experimenter's password is empty")

    engine = db if isinstance(db, Engine) else make_engine(db)
    if migrate:
        upgrade(engine)
    database = Database(engine)
    hub = PlayHub(database, play, play_seeds)

    @asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        hub.abandon_all("the server restarted during the trial")
        try:
            yield
        finally:
            await hub.close()
            hub.abandon_all("the server stopped during the trial")

    app = FastAPI(
        title="sharedtable study server", docs_url="/api/docs", redoc_url=None, lifespan=lifespan
    )
    app.state.engine = engine
    app.state.db = database
    app.state.play = hub

    @app.exception_handler(SharedTableError)
    async def _refused(request: Request, error: SharedTableError) -> Any:
        if request.url.path.startswith("/api/"):
            return JSONResponse({"error": str(error)}, status_code=status_of(error))
        return render(request, "error.html", status_of(error), message=str(error))

    @app.exception_handler(RequestValidationError)
    async def _invalid(request: Request, error: RequestValidationError) -> Any:
        message = _validation_message(error)
        if request.url.path.startswith("/api/"):
            return JSONResponse({"error": message}, status_code=422)
        return render(request, "error.html", 422, message=message)

    @app.get("/", include_in_schema=False)
    def _home() -> RedirectResponse:
        return RedirectResponse("/experimenter", status_code=303)

    guard = (
        []
        if experimenter_password is None
        else [Depends(experimenter_guard(experimenter_password))]
    )
    app.include_router(api.router, dependencies=guard)
    app.include_router(experimenter.router, dependencies=guard)
    app.include_router(participant.router)
    app.include_router(play_routes.router)
    return app
