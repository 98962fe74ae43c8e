"""The experimenter's view of a running live trial (``sharedtable live --db``).

The live loop publishes its progress turn by turn (:mod:`sharedtable.trials.progress`); the
experimenter's participant page draws it with the in-browser task's table (``table.js``,
``watch.js``), polling ``GET /api/participants/{id}/live`` every
:data:`POLL_INTERVAL_S`. The answer is ``{"progress": null}`` before any live trial of the
participant ran, else the most recently started one (:func:`progress_json`). While a trial
runs its progress carries ``frame`` (the time of the overhead camera's newest published frame
and its address, ``GET /api/participants/{id}/live/frame``: the JPEG itself, loaded only
there). Like every route outside the participant's pages, both need the experimenter's
credentials.
"""

from __future__ import annotations

import json
from datetime import UTC, datetime
from typing import Any

from fastapi import APIRouter, Request, Response
from sqlalchemy.orm import undefer

from sharedtable.errors import SharedTableError
from sharedtable.server.play_routes import COLORS
from sharedtable.server.play_scene import scene
from sharedtable.server.scenarios import Scenarios
from sharedtable.server.studies import NotFound, participant_by_id
from sharedtable.trials.models import Participant, TrialProgress, utcnow
from sharedtable.trials.progress import latest_progress

router = APIRouter(prefix="/api", tags=["api"])

POLL_INTERVAL_S = 1.0
"""[s] how often the page asks for the live trial's progress."""
QUIET_S = 120.0
"""[s] a running trial not heard from for this long is shown as possibly stopped (the live
loop reports once per turn; a turn with the real robot takes some 10-40 s)."""


def _utc(moment: datetime) -> datetime:
    """``moment`` as timezone-aware UTC (SQLite hands back naive UTC times)."""
    return moment.replace(tzinfo=UTC) if moment.tzinfo is None else moment.astimezone(UTC)


def progress_json(row: TrialProgress, now: datetime) -> dict[str, Any]:
    """A progress row for the page: its trial (number from 1, letter, condition), how the
    run stands, its counts and board, the robot's arm, the update's age [s] at ``now``, and
    the camera's newest frame (its trial time [s], age [s] and address) or None."""
    trial = row.trial
    updated = _utc(row.updated_at)
    frame = None
    if row.frame_at is not None:
        at = _utc(row.frame_at)
        frame = {
            "url": f"/api/participants/{trial.participant_id}/live/frame",
            "t_s": row.frame_t_s,
            "at": at.isoformat(),
            "age_s": round(max(0.0, (now - at).total_seconds()), 1),
        }
    return {
        "trial": trial.position + 1,
        "letter": trial.letter,
        "robot_mode": trial.robot,
        "scenario": trial.scenario,
        "status": row.status,
        "reason": row.reason,
        "turn": row.turn,
        "time_s": row.time_s,
        "placed": row.placed,
        "blocks": row.blocks,
        "safety_stops": row.safety_stops,
        "board": row.board,
        "arm": row.robot,
        "started_at": _utc(row.started_at).isoformat(),
        "updated_at": updated.isoformat(),
        "ended_at": _utc(row.ended_at).isoformat() if row.ended_at else None,
        "age_s": round(max(0.0, (now - updated).total_seconds()), 1),
        "quiet": row.status == "running" and (now - updated).total_seconds() > QUIET_S,
        "frame": frame,
    }


def scenes_json(participant: Participant, scenarios: Scenarios) -> str:
    """The table of each scenario of the participant's trials, for the page's ``<script
    type="application/json">`` (null for a scenario this server cannot load: the page then
    lists the blocks' places instead of drawing them)."""
    scenes: dict[str, Any] = {}
    for name in sorted({t.scenario for t in participant.trials}):
        try:
            scenes[name] = scene(scenarios.load(name)) | {"colors": COLORS}
        except SharedTableError:
            scenes[name] = None
    # Inside <script>: no "<" may appear raw (a "</script>" in a block id would end it).
    return json.dumps(scenes).replace("<", "\\u003c")


@router.get("/participants/{participant_id}/live")
def live_progress(request: Request, participant_id: int) -> dict[str, Any]:
    """The participant's most recently started live trial, as it runs (or ``null``)."""
    with request.app.state.db.read() as session:
        row = latest_progress(session, participant_by_id(session, participant_id))
        return {"progress": None if row is None else progress_json(row, utcnow())}


@router.get("/participants/{participant_id}/live/frame")
def live_frame(request: Request, participant_id: int) -> Response:
    """The overhead camera's newest frame of the participant's running live trial (JPEG);
    404 when there is none (no live trial, frames not published, or the run has ended)."""
    with request.app.state.db.read() as session:
        row = latest_progress(
            session, participant_by_id(session, participant_id), undefer(TrialProgress.frame_jpeg)
        )
        jpeg = None if row is None else row.frame_jpeg
    if jpeg is None:
        raise NotFound(f"no camera frame of a running live trial of participant {participant_id}")
    return Response(jpeg, media_type="image/jpeg", headers={"Cache-Control": "no-store"})
