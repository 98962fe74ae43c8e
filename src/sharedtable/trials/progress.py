"""A running live trial's progress, published turn by turn for the experimenter's page.

``sharedtable live --db`` keeps the trial's row of ``trial_progress``
(:class:`~sharedtable.trials.models.TrialProgress`) up to date: :meth:`ProgressPublisher.start`
before the robot moves (the board as laid out, status ``running``), :meth:`~ProgressPublisher.
publish` after every turn (the perceived board, turn, blocks placed, safety stops, the robot's
arm, and the time of the update: the heartbeat), and :meth:`~ProgressPublisher.end` however
the run ends (``finished``, ``failed`` or ``interrupted``). Beside the turns,
:meth:`~ProgressPublisher.publish_frame` replaces the overhead camera's last frame (a small
JPEG, about once a second: :class:`~sharedtable.live.frame_feed.OverheadFrames`); the row
keeps only the newest, and none once the run has ended (the database keeps no camera image of
a participant after the trial). The study server reads the newest
row of a participant (:func:`latest_progress`) and the experimenter's page draws it.

Publishing never stops a trial: after the start, a write that fails (the database busy or
gone) is logged and skipped, and the trial's measures are still recorded at its end as before.
A run killed outright (``SIGKILL``, a power cut) leaves its row ``running``; its heartbeat then
stops, which the page shows.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime
from typing import Any

from sqlalchemy import select
from sqlalchemy.exc import DBAPIError, SQLAlchemyError
from sqlalchemy.orm import Session

from sharedtable.board import BoardState
from sharedtable.errors import SharedTableError
from sharedtable.geometry import TableGeometry
from sharedtable.trials.db import Database, redact, scrub
from sharedtable.trials.models import PROGRESS_STATUSES, Participant, Trial, TrialProgress, utcnow

log = logging.getLogger(__name__)
ENDINGS = tuple(s for s in PROGRESS_STATUSES if s != "running")


@dataclass(frozen=True)
class Snapshot:
    """Where a live trial stands after a turn (turn 0: before the first).

    Attributes:
        turn: turns played.
        time_s: [s] the trial clock.
        board: each block's id -> ``[location, x_m, y_m]`` (:func:`board_cells`).
        placed: blocks on their destinations (both agents').
        blocks: blocks on the table.
        safety_stops: safety stops so far.
        robot: the robot's arm on the table plane and its safety state (``segments`` [m],
            ``radii`` [m], ``stopped``), or None when unknown.
    """

    turn: int
    time_s: float
    board: dict[str, list[Any]]
    placed: int
    blocks: int
    safety_stops: int
    robot: dict[str, Any] | None = field(default=None)


def board_cells(state: BoardState, geometry: TableGeometry) -> dict[str, list[Any]]:
    """Each block's id -> ``[location, x_m, y_m]``: its cell or slot and that place's centre
    [m] in the table frame, rounded to 10 um."""
    cells = {}
    for b in state.blocks:
        x, y = geometry.location_xy(b.location)
        cells[b.id] = [str(b.location), round(float(x), 5), round(float(y), 5)]
    return cells


def snapshot(
    state: BoardState,
    geometry: TableGeometry,
    turn: int = 0,
    time_s: float = 0.0,
    safety_stops: int = 0,
    robot: dict[str, Any] | None = None,
) -> Snapshot:
    """The :class:`Snapshot` of a board (blocks placed counted on it)."""
    placed = sum(b.placed for b in state.blocks)
    return Snapshot(
        turn, round(float(time_s), 3), board_cells(state, geometry), placed,
        len(state.blocks), safety_stops, robot,
    )  # fmt: skip


class ProgressPublisher:
    """Writes one live trial's progress into its ``trial_progress`` row.

    Args:
        db: the study database.
        trial_id: the trial's database id (:meth:`for_trial` finds it).
        url: the database URL, for messages (its password is never shown).
        clock: now, timezone-aware UTC (tests pass their own).
    """

    def __init__(
        self,
        db: Database,
        trial_id: int,
        url: str = "",
        clock: Callable[[], datetime] = utcnow,
    ) -> None:
        self.db = db
        self.trial_id = trial_id
        self.url = url
        self.clock = clock
        self.failures = 0  # writes that failed and were skipped
        self.ended: str | None = None

    @classmethod
    def for_trial(cls, db: Database, code: str, index: int, url: str = "") -> ProgressPublisher:
        """The publisher of trial ``index`` (from 0) of the participant with ``code``.

        Raises:
            SharedTableError: no such participant or trial, or no consent.
        """
        from sharedtable.trials.records import participant_by_code, require_consent, trial_at

        with db.read() as session:
            p = participant_by_code(session, code)
            if p is None:
                raise SharedTableError(f"no participant with code {code!r} in {redact(url)}")
            require_consent(p)
            return cls(db, trial_at(p, index).id, url)

    def start(self, first: Snapshot) -> None:
        """The run starts: the row shows ``first`` (replacing an earlier run's), ``running``.

        Raises:
            SharedTableError: if the database refuses the write (the robot has not moved).
        """
        try:
            with self.db.write() as session:
                row = session.get(TrialProgress, self.trial_id)
                if row is None:
                    row = TrialProgress(trial_id=self.trial_id)
                    session.add(row)
                now = self.clock()
                row.status, row.reason, row.ended_at = "running", None, None
                row.frame_jpeg = row.frame_t_s = row.frame_at = None  # an earlier run's
                row.started_at = now
                self._fill(row, first, now)
        except SQLAlchemyError as exc:
            raise SharedTableError(
                f"cannot publish the trial's progress in {redact(self.url)}: {self._why(exc)}"
            ) from None

    def publish(self, now: Snapshot) -> None:
        """After a turn: the row shows ``now`` (a failed write is logged and skipped)."""
        self._write(lambda row, t: self._fill(row, now, t))

    def publish_frame(self, jpeg: bytes, t_s: float) -> None:
        """The overhead camera's newest frame, ``jpeg`` (taken at ``t_s`` [s] on the trial
        clock; the setup clock before the trial), replaces the row's; a failed write is
        logged and skipped, and a frame after the run's end is dropped. The heartbeat
        (``updated_at``) stays the turns'."""
        if self.ended is not None:
            return

        def frame(row: TrialProgress, t: datetime) -> None:
            if row.status != "running":  # ended (or replaced) meanwhile
                return
            row.frame_jpeg, row.frame_t_s, row.frame_at = jpeg, round(float(t_s), 3), t

        self._write(frame)

    def end(self, status: str, reason: str | None = None) -> None:
        """The run ended (``finished``, ``failed`` or ``interrupted``, with a reason), and its
        camera frame is deleted; a failed write is logged and skipped. Only the first call
        counts."""
        if status not in ENDINGS:
            raise SharedTableError(f"unknown ending {status!r}; expected one of {ENDINGS}")
        if self.ended is not None:
            return
        self.ended = status

        def ending(row: TrialProgress, t: datetime) -> None:
            row.status, row.reason = status, reason[:2000] if reason else None
            row.ended_at = row.updated_at = t
            row.frame_jpeg = row.frame_t_s = row.frame_at = None

        self._write(ending)

    # ------------------------------------------------------------------ internals
    @staticmethod
    def _fill(row: TrialProgress, s: Snapshot, t: datetime) -> None:
        row.turn, row.time_s, row.board = s.turn, s.time_s, s.board
        row.placed, row.blocks, row.safety_stops, row.robot = (
            s.placed, s.blocks, s.safety_stops, s.robot,
        )  # fmt: skip
        row.updated_at = t

    def _write(self, change: Callable[[TrialProgress, datetime], None]) -> None:
        try:
            with self.db.write() as session:
                row = session.get(TrialProgress, self.trial_id)
                if row is not None:
                    change(row, self.clock())
        except SQLAlchemyError as exc:
            self.failures += 1
            log.warning(
                "the trial's progress was not published (%s); the trial goes on and its "
                "measures are recorded at its end",
                self._why(exc),
            )

    def _why(self, exc: SQLAlchemyError) -> str:
        """The driver's first line of the error, passwords hidden."""
        cause = exc.orig if isinstance(exc, DBAPIError) else exc
        text = (str(cause).splitlines() or [type(cause).__name__])[0]
        return scrub(text, self.url) if self.url else redact(text)


def latest_progress(
    session: Session, participant: Participant, *options: Any
) -> TrialProgress | None:
    """The participant's most recently started live trial's progress, or None (``options``:
    loader options, e.g. ``undefer(TrialProgress.frame_jpeg)`` for the camera frame)."""
    return session.scalar(
        select(TrialProgress)
        .options(*options)
        .join(Trial, Trial.id == TrialProgress.trial_id)
        .where(Trial.participant_id == participant.id)
        .order_by(TrialProgress.started_at.desc(), TrialProgress.trial_id.desc())
        .limit(1)
    )
