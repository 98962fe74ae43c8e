"""The study database (SQLAlchemy 2 ORM). Alembic migrations create the same schema.

Integrity lives in the database, not only in the code: unique participant codes, one trial per
participant and position, at most one questionnaire per trial (its primary key *is* the
trial), and CHECK constraints on every answer (1-5) and measure (the trial-log ranges), so a
race or a replayed request cannot store anything twice or out of range.
"""

from __future__ import annotations

from datetime import UTC, datetime
from typing import Any

from sqlalchemy import (
    JSON,
    BigInteger,
    CheckConstraint,
    DateTime,
    Float,
    ForeignKey,
    Index,
    Integer,
    LargeBinary,
    String,
    Text,
    UniqueConstraint,
    text,
)
from sqlalchemy.orm import DeclarativeBase, Mapped, mapped_column, relationship

ITEMS = ("q1", "q2", "q3", "q4", "q5", "i1", "i2", "i3", "i4", "i5")
TRIAL_STATUSES = ("scheduled", "done", "excluded")
TRIAL_SOURCES = ("experimenter", "api", "live", "browser")
TRIAL_MODES = ("lab", "browser")
"""Where a study's trials happen: with the robot in the lab, or played in the browser."""
ATTEMPT_STATUSES = ("running", "finished", "incomplete")
CONSENT_SOURCES = ("page", "paper")
"""How a participant consented: on their page, or on paper (recorded by the experimenter)."""
PROGRESS_STATUSES = ("running", "finished", "failed", "interrupted")
"""How a live trial's run stands: running; finished (every block placed); failed (it ended
without every block placed, e.g. at its time limit); interrupted (the process stopped early:
an error, Ctrl-C, a signal)."""


def utcnow() -> datetime:
    """Now, timezone-aware UTC."""
    return datetime.now(UTC)


class Base(DeclarativeBase):
    """Declarative base of the study tables."""

    type_annotation_map = {dict[str, Any]: JSON}


class Study(Base):
    """A study: its design (factor levels, condition letters), counterbalancing scheme, where
    its trials happen (``trial_mode``: ``lab`` or ``browser``) and its consent text (None:
    the trial mode's default, the study server's ``consent`` module)."""

    __tablename__ = "studies"
    __table_args__ = (CheckConstraint(f"trial_mode IN {TRIAL_MODES}", name="ck_study_trial_mode"),)

    id: Mapped[int] = mapped_column(primary_key=True)
    name: Mapped[str] = mapped_column(String(200), unique=True)
    design: Mapped[dict[str, Any]] = mapped_column(JSON)
    scheme: Mapped[str] = mapped_column(String(40))
    secret: Mapped[str] = mapped_column(String(64))
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    trial_mode: Mapped[str] = mapped_column(String(20), default="lab", server_default="lab")
    consent_text: Mapped[str | None] = mapped_column(Text)

    participants: Mapped[list[Participant]] = relationship(
        back_populates="study", order_by="Participant.position"
    )


class Participant(Base):
    """A participant: a pseudonymous code, a position in the counterbalancing, consent."""

    __tablename__ = "participants"
    __table_args__ = (
        UniqueConstraint("study_id", "position", name="uq_participant_position"),
        CheckConstraint(
            f"consent_source IN {CONSENT_SOURCES}", name="ck_participant_consent_source"
        ),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    study_id: Mapped[int] = mapped_column(ForeignKey("studies.id", ondelete="CASCADE"))
    code: Mapped[str] = mapped_column(String(16), unique=True)
    position: Mapped[int] = mapped_column(Integer)
    created_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    consented_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))
    consent_source: Mapped[str | None] = mapped_column(String(20))

    study: Mapped[Study] = relationship(back_populates="participants")
    trials: Mapped[list[Trial]] = relationship(
        back_populates="participant", order_by="Trial.position"
    )
    demographics: Mapped[Demographics | None] = relationship(back_populates="participant")


class Demographics(Base):
    """The demographic survey, answered once at the start."""

    __tablename__ = "demographics"
    __table_args__ = (CheckConstraint("age BETWEEN 16 AND 120", name="ck_demographics_age"),)

    participant_id: Mapped[int] = mapped_column(
        ForeignKey("participants.id", ondelete="CASCADE"), primary_key=True
    )
    age: Mapped[int] = mapped_column(Integer)
    gender: Mapped[str] = mapped_column(String(40))
    handedness: Mapped[str] = mapped_column(String(20))
    robot_experience: Mapped[int] = mapped_column(Integer)
    submitted_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)

    participant: Mapped[Participant] = relationship(back_populates="demographics")


def _measure_checks() -> tuple[CheckConstraint, ...]:
    return (
        CheckConstraint("safety_stops >= 0", name="ck_trial_stops"),
        CheckConstraint("robot_time_s > 0", name="ck_trial_robot_time"),
        CheckConstraint("human_time_s > 0", name="ck_trial_human_time"),
        CheckConstraint("human_idle_ratio BETWEEN 0 AND 1", name="ck_trial_idle"),
        CheckConstraint("robot_supportive_actions >= 0", name="ck_trial_robot_support"),
        CheckConstraint("human_supportive_actions >= 0", name="ck_trial_human_support"),
        CheckConstraint(f"status IN {TRIAL_STATUSES}", name="ck_trial_status"),
    )


class Trial(Base):
    """One scheduled trial: its condition, letter, status and measures (NULL until recorded)."""

    __tablename__ = "trials"
    __table_args__ = (
        UniqueConstraint("participant_id", "position", name="uq_trial_position"),
        *_measure_checks(),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    participant_id: Mapped[int] = mapped_column(ForeignKey("participants.id", ondelete="CASCADE"))
    position: Mapped[int] = mapped_column(Integer)
    robot: Mapped[str] = mapped_column(String(100))
    scenario: Mapped[str] = mapped_column(String(100))
    letter: Mapped[str] = mapped_column(String(4))
    status: Mapped[str] = mapped_column(String(20), default="scheduled")
    exclusion_reason: Mapped[str | None] = mapped_column(Text)
    safety_stops: Mapped[int | None] = mapped_column(Integer)
    robot_time_s: Mapped[float | None] = mapped_column(Float)
    human_time_s: Mapped[float | None] = mapped_column(Float)
    human_idle_ratio: Mapped[float | None] = mapped_column(Float)
    robot_supportive_actions: Mapped[int | None] = mapped_column(Integer)
    human_supportive_actions: Mapped[int | None] = mapped_column(Integer)
    source: Mapped[str | None] = mapped_column(String(20))
    recorded_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))

    participant: Mapped[Participant] = relationship(back_populates="trials")
    response: Mapped[Response | None] = relationship(back_populates="trial")
    attempts: Mapped[list[PlayAttempt]] = relationship(
        back_populates="trial", order_by="PlayAttempt.number"
    )
    progress: Mapped[TrialProgress | None] = relationship(back_populates="trial")

    @property
    def has_measures(self) -> bool:
        """Whether the six measures are recorded."""
        return self.recorded_at is not None


class Response(Base):
    """The post-trial questionnaire: ten answers 1-5, as answered (not recoded)."""

    __tablename__ = "responses"
    __table_args__ = tuple(
        CheckConstraint(f"{item} BETWEEN 1 AND 5", name=f"ck_response_{item}") for item in ITEMS
    )

    trial_id: Mapped[int] = mapped_column(
        ForeignKey("trials.id", ondelete="CASCADE"), primary_key=True
    )
    q1: Mapped[int] = mapped_column(Integer)
    q2: Mapped[int] = mapped_column(Integer)
    q3: Mapped[int] = mapped_column(Integer)
    q4: Mapped[int] = mapped_column(Integer)
    q5: Mapped[int] = mapped_column(Integer)
    i1: Mapped[int] = mapped_column(Integer)
    i2: Mapped[int] = mapped_column(Integer)
    i3: Mapped[int] = mapped_column(Integer)
    i4: Mapped[int] = mapped_column(Integer)
    i5: Mapped[int] = mapped_column(Integer)
    submitted_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)

    trial: Mapped[Trial] = relationship(back_populates="response")

    def answers(self) -> dict[str, int]:
        """``{"q1": ..., "i5": ...}``."""
        return {item: getattr(self, item) for item in ITEMS}


class PlayAttempt(Base):
    """One attempt at an in-browser trial: its seed, how it ended, the participant's choices.

    A trial is recorded (its measures set) only by a ``finished`` attempt, in the same
    transaction; an attempt that was abandoned (the tab closed, the server stopped) is
    ``incomplete`` with its reason, and the trial stays scheduled for a fresh attempt. At most
    one attempt per trial is ``running`` (a partial unique index).
    """

    __tablename__ = "play_attempts"
    __table_args__ = (
        UniqueConstraint("trial_id", "number", name="uq_attempt_number"),
        CheckConstraint(f"status IN {ATTEMPT_STATUSES}", name="ck_attempt_status"),
        Index(
            "ix_attempt_running",
            "trial_id",
            unique=True,
            sqlite_where=text("status = 'running'"),
            postgresql_where=text("status = 'running'"),
        ),
    )

    id: Mapped[int] = mapped_column(primary_key=True)
    trial_id: Mapped[int] = mapped_column(ForeignKey("trials.id", ondelete="CASCADE"))
    number: Mapped[int] = mapped_column(Integer)
    seed: Mapped[int] = mapped_column(BigInteger)
    status: Mapped[str] = mapped_column(String(20), default="running")
    reason: Mapped[str | None] = mapped_column(Text)
    choices: Mapped[list[str] | None] = mapped_column(JSON)
    started_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    ended_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))

    trial: Mapped[Trial] = relationship(back_populates="attempts")


class TrialProgress(Base):
    """A live trial's run as it goes (``sharedtable live --db``), for the experimenter's page.

    One row per trial, updated in place after every turn
    (:class:`~sharedtable.trials.progress.ProgressPublisher`); ``status`` says how the run
    ended. A new run of the same trial (after one that was interrupted) replaces the row.
    ``board`` maps each block's id to ``[location, x_m, y_m]`` (the perceived board; metres in
    the table frame); ``robot`` is the robot's arm on the table plane (``segments`` [m],
    ``radii`` [m]) and whether the safety path holds it (``stopped``), or None when unknown.
    ``frame_jpeg`` is the overhead camera's last published frame (a downscaled JPEG, taken at
    ``frame_t_s`` [s] on the trial clock, the setup clock before the trial; written at
    ``frame_at``), or None; it is loaded only when asked for (deferred), so the page's
    once-a-second poll does not carry it.
    """

    __tablename__ = "trial_progress"
    __table_args__ = (
        CheckConstraint(f"status IN {PROGRESS_STATUSES}", name="ck_progress_status"),
        CheckConstraint(
            "turn >= 0 AND placed >= 0 AND blocks >= placed AND safety_stops >= 0",
            name="ck_progress_counts",
        ),
    )

    trial_id: Mapped[int] = mapped_column(
        ForeignKey("trials.id", ondelete="CASCADE"), primary_key=True
    )
    status: Mapped[str] = mapped_column(String(20), default="running")
    turn: Mapped[int] = mapped_column(Integer, default=0)
    time_s: Mapped[float] = mapped_column(Float, default=0.0)
    placed: Mapped[int] = mapped_column(Integer, default=0)
    blocks: Mapped[int] = mapped_column(Integer)
    safety_stops: Mapped[int] = mapped_column(Integer, default=0)
    board: Mapped[dict[str, Any]] = mapped_column(JSON)
    robot: Mapped[dict[str, Any] | None] = mapped_column(JSON)
    reason: Mapped[str | None] = mapped_column(Text)
    started_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    updated_at: Mapped[datetime] = mapped_column(DateTime(timezone=True), default=utcnow)
    ended_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))
    frame_jpeg: Mapped[bytes | None] = mapped_column(LargeBinary, deferred=True)
    frame_t_s: Mapped[float | None] = mapped_column(Float)
    frame_at: Mapped[datetime | None] = mapped_column(DateTime(timezone=True))

    trial: Mapped[Trial] = relationship(back_populates="progress")
