"""The live in-browser trials of one server: each a :class:`~.play.PlaySession` stepped in
real time by a server-side task, shown on every page that watches it.

* **One live trial per participant and trial**, owned by its task (:class:`LiveTrial`): the
  task paces the session with a :class:`~.play.Pacer` and runs the simulation in a worker
  thread (planning a motion takes milliseconds; the event loop keeps serving other trials),
  under the trial's lock, which the participant's choices take too.
* **Pages are subscribers** (:class:`Subscriber`): each has an outbox that keeps messages in
  order and coalesces consecutive frames (a slow page gets the newest frame, never a backlog),
  so the simulation never waits for a network.
* **A reload resumes**: a page that connects to a live trial gets its current frame. **A
  closed tab** leaves the trial running to the end of its turn; if no page is back within
  ``disconnect_timeout_s``, or no block is chosen within ``choice_timeout_s``, the attempt
  is closed *incomplete* and nothing is recorded (:mod:`~.attempts`); the next visit starts
  afresh. **The end** records the measures and closes the attempt in one transaction; a
  trial is recorded once.
* **Bounded**: at most ``max_sessions`` live trials; the next one is refused with a message
  saying to try again shortly (``busy``), and nothing is started.

Messages (JSON) from the page: ``{"type": "start"}``, ``{"type": "choose", "turn": T,
"block": ID, "id": N}``. To the page: ``ready`` (nothing live yet), ``frame`` (see
:meth:`.PlaySession.frame`, plus ``server_ms``, the server's wall clock [ms] when the step
was done), ``accepted`` / ``refused`` (answers to a message, with its ``id``), ``busy``,
``finished`` (recorded: the questions come next), ``incomplete`` (with the reason).
"""

from __future__ import annotations

import asyncio
import json
import logging
import secrets
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

from sharedtable.errors import SharedTableError
from sharedtable.server.attempts import (
    PlayTicket,
    abandon_attempt,
    abandon_running,
    finish_attempt,
    play_ticket,
    start_attempt,
)
from sharedtable.server.db import Database
from sharedtable.server.play import ChoiceRefused, Pacer, PlayPhase, PlaySession
from sharedtable.sim.config import SimConfig

log = logging.getLogger(__name__)
SEED_BOUND = 2**31  # seeds are drawn in [0, 2^31) and stored with the attempt
WATCH_INTERVAL_S = 0.5  # [s] how often a waiting trial checks its timeouts


@dataclass(frozen=True)
class PlayLimits:
    """How one server runs in-browser trials.

    Attributes:
        max_sessions: Live trials at once; one more is refused with ``busy``.
        speed: Simulated seconds per wall-clock second (1: real time; tests run faster).
        frame_hz: [1/s] at most this many frames per second to the pages.
        disconnect_timeout_s: [s] a trial with no page connected for this long is abandoned.
        choice_timeout_s: [s] a turn with no block chosen for this long abandons the trial.
        config: Simulator parameters (defaults if None).
    """

    max_sessions: int = 32
    speed: float = 1.0
    frame_hz: float = 50.0
    disconnect_timeout_s: float = 30.0
    choice_timeout_s: float = 300.0
    config: SimConfig | None = None

    def __post_init__(self) -> None:
        if self.max_sessions < 1:
            raise SharedTableError(f"max_sessions must be >= 1, got {self.max_sessions}")
        for name in ("speed", "frame_hz", "disconnect_timeout_s", "choice_timeout_s"):
            if not getattr(self, name) > 0:
                raise SharedTableError(f"{name} must be > 0, got {getattr(self, name)}")


class Socket(Protocol):
    """What a subscriber sends through (Starlette's ``WebSocket``)."""

    async def send_text(self, data: str) -> None: ...


class Abandoned(Exception):
    """A live trial ends without a result (the reason is the message)."""


class Subscriber:
    """One open page: an ordered outbox in which consecutive frames coalesce."""

    def __init__(self, socket: Socket) -> None:
        self.socket = socket
        self._box: deque[dict[str, Any]] = deque()
        self._wake = asyncio.Event()
        self.closed = False

    def put(self, message: dict[str, Any]) -> None:
        """Queue ``message`` (a frame replaces a frame queued just before it)."""
        if self.closed:
            return
        if message["type"] == "frame" and self._box and self._box[-1]["type"] == "frame":
            self._box[-1] = message
        else:
            self._box.append(message)
        self._wake.set()

    async def run(self) -> None:
        """Send queued messages until the socket fails or the task is cancelled."""
        try:
            while True:
                await self._wake.wait()
                self._wake.clear()
                while self._box:
                    await self.socket.send_text(json.dumps(self._box.popleft()))
        except Exception:  # the page went away: its reader sees the disconnect
            self.closed = True


class LiveTrial:
    """One in-browser trial being played: its session, pages, pacing and ending."""

    def __init__(
        self,
        hub: PlayHub,
        ticket: PlayTicket,
        attempt_id: int,
        session: PlaySession,
    ) -> None:
        self.hub = hub
        self.ticket = ticket
        self.attempt_id = attempt_id
        self.session = session
        self.lock = asyncio.Lock()
        self.subscribers: set[Subscriber] = set()
        self.pacer = Pacer(session.world.config.control_step_s, hub.limits.speed)
        self._chosen = asyncio.Event()
        self._turn_started_s = 0.0
        self._alone_since_s: float | None = None
        self.task: asyncio.Task | None = None
        self.last_frame = self._stamped(session.frame())

    # --------------------------------------------------------------- pages
    def attach(self, subscriber: Subscriber) -> None:
        """A page watches this trial from now on (it gets the current frame at once)."""
        self.subscribers.add(subscriber)
        self._alone_since_s = None
        subscriber.put(self.last_frame)

    def detach(self, subscriber: Subscriber) -> None:
        """A page went away."""
        self.subscribers.discard(subscriber)
        if not self.subscribers:
            self._alone_since_s = self.hub.clock()

    def broadcast(self, message: dict[str, Any]) -> None:
        """Queue a message to every page (a frame also becomes the one a new page gets)."""
        if message["type"] == "frame":
            self.last_frame = message
        for subscriber in list(self.subscribers):
            subscriber.put(message)

    @staticmethod
    def _stamped(frame: dict[str, Any]) -> dict[str, Any]:
        frame["server_ms"] = time.time() * 1000.0
        return frame

    # --------------------------------------------------------------- choices
    async def choose(self, subscriber: Subscriber, message: dict[str, Any]) -> None:
        """The participant's choice from one page: accepted (the turn starts) or refused."""
        reply = {"id": message.get("id")}
        turn = message.get("turn")
        block = message.get("block")
        if not isinstance(block, str) or not isinstance(turn, int) or isinstance(turn, bool):
            subscriber.put(
                reply | {"type": "refused", "message": "a choice names a block and its turn"}
            )
            return
        async with self.lock:
            try:
                await asyncio.to_thread(self.session.choose, block, turn)
            except ChoiceRefused as exc:
                subscriber.put(reply | {"type": "refused", "message": str(exc)})
                return
            self._turn_started_s = self.hub.clock()
            frame = self._stamped(self.session.frame())
        self._chosen.set()
        subscriber.put(reply | {"type": "accepted", "turn": turn, "block": block})
        self.broadcast(frame)

    # --------------------------------------------------------------- the task
    def _check_alone(self) -> None:
        limit = self.hub.limits.disconnect_timeout_s
        since = self._alone_since_s
        if since is not None and self.hub.clock() - since > limit:
            raise Abandoned(f"the page was closed and did not come back within {limit:g} s")

    async def _await_choice(self) -> None:
        limit = self.hub.limits.choice_timeout_s
        prompted = self.hub.clock()
        while not self._chosen.is_set():
            self._check_alone()
            if self.hub.clock() - prompted > limit:
                raise Abandoned(f"no block was chosen within {limit:g} s")
            try:
                await asyncio.wait_for(self._chosen.wait(), WATCH_INTERVAL_S)
            except TimeoutError:
                continue

    async def run(self) -> None:
        """Play to the end: prompt, wait for the choice, step in real time, record."""
        session, clock = self.session, self.hub.clock
        frame_gap_s = 1.0 / self.hub.limits.frame_hz
        last_frame_s = -frame_gap_s
        try:
            while not session.finished:
                if session.phase is PlayPhase.CHOOSE:
                    await self._await_choice()
                    self._chosen.clear()
                    self.pacer.resume(self._turn_started_s)
                    continue
                wake = max(self.pacer.next_due_s(), last_frame_s + frame_gap_s)
                await asyncio.sleep(max(0.0, wake - clock()))
                self._check_alone()
                due = self.pacer.due(clock())
                if due == 0:
                    continue
                async with self.lock:
                    taken = await asyncio.to_thread(session.advance, due)
                    self.pacer.took(taken)
                    frame = self._stamped(session.frame())
                last_frame_s = clock()
                self.broadcast(frame)
            await self._finish()
        except Abandoned as exc:
            await self._abandon(str(exc))
        except asyncio.CancelledError:
            await asyncio.shield(self._abandon("the server stopped during the trial"))
            raise
        except Exception as exc:  # a bug must not leave a running attempt behind
            log.exception("in-browser trial %s failed", self.ticket.key)
            await self._abandon(f"internal error: {type(exc).__name__}: {exc}")
        finally:
            self.hub.forget(self)

    async def _finish(self) -> None:
        try:
            measures = self.session.measures()
        except SharedTableError as exc:
            await self._abandon(str(exc))
            return
        choices = list(self.session.choices)
        try:
            await asyncio.to_thread(self.hub.record, self.attempt_id, measures, choices)
        except SharedTableError as exc:  # recorded or excluded meanwhile: nothing stored
            await self._abandon(str(exc))
            return
        self.broadcast(
            {
                "type": "finished",
                "next": f"/participant/{self.ticket.code}",
                "turns": len(self.session.turns),
            }
        )

    async def _abandon(self, reason: str) -> None:
        choices = list(self.session.choices)
        try:
            await asyncio.to_thread(self.hub.abandon, self.attempt_id, reason, choices)
        finally:
            self.broadcast(
                {
                    "type": "incomplete",
                    "message": f"This trial stopped: {reason}. Nothing of it was saved; "
                    "reload the page to play it again from the start.",
                }
            )


class PlayHub:
    """Every live in-browser trial of one server (at most ``limits.max_sessions``).

    Args:
        db: The study database.
        limits: How trials run (:class:`PlayLimits`).
        seeds: Draws each attempt's seed (default: ``secrets``; tests pass their own).
        clock: A monotonic clock [s] (default ``time.monotonic``).
    """

    def __init__(
        self,
        db: Database,
        limits: PlayLimits | None = None,
        seeds: Callable[[], int] | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.db = db
        self.limits = limits or PlayLimits()
        self.seeds = seeds or (lambda: secrets.randbelow(SEED_BOUND))
        self.clock = clock
        self.live: dict[tuple[int, int], LiveTrial] = {}
        self._starting = asyncio.Lock()

    # --------------------------------------------------------------- database (threads)
    def ticket(self, code: str, k: int, token: str) -> PlayTicket:
        """Check a page's request to play (see :func:`~.attempts.play_ticket`)."""
        with self.db.read() as session:
            return play_ticket(session, code, k, token)

    def record(self, attempt_id: int, measures, choices: list[str | None]) -> None:
        """Record a finished attempt's measures (one transaction)."""
        with self.db.write() as session:
            finish_attempt(session, attempt_id, measures, choices)

    def abandon(self, attempt_id: int, reason: str, choices: list[str | None]) -> None:
        """Close an attempt as incomplete (one transaction)."""
        with self.db.write() as session:
            abandon_attempt(session, attempt_id, reason, choices)

    def abandon_all(self, reason: str) -> int:
        """Close every running attempt of the database (at start: left by a killed server)."""
        with self.db.write() as session:
            return abandon_running(session, reason)

    # --------------------------------------------------------------- pages
    def open(self, ticket: PlayTicket, subscriber: Subscriber) -> None:
        """A page connected: resume a live trial, or say it may start."""
        live = self.live.get(ticket.key)
        if live is not None:
            live.attach(subscriber)
        else:
            subscriber.put({"type": "ready"})

    def leave(self, ticket: PlayTicket, subscriber: Subscriber) -> None:
        """A page disconnected."""
        live = self.live.get(ticket.key)
        if live is not None:
            live.detach(subscriber)

    async def start(self, ticket: PlayTicket, subscriber: Subscriber) -> None:
        """Start the ticket's trial (or join it if it is live already), within the bound."""
        async with self._starting:
            live = self.live.get(ticket.key)
            if live is not None:
                live.attach(subscriber)
                return
            limit = self.limits.max_sessions
            if len(self.live) >= limit:
                subscriber.put(
                    {
                        "type": "busy",
                        "message": f"The server is running as many trials as it can at once "
                        f"({limit}). Please wait a minute, then press Start again; nothing "
                        "was lost.",
                    }
                )
                return
            seed = int(self.seeds())
            try:
                live = await asyncio.to_thread(self._new_trial, ticket, seed)
            except SharedTableError as exc:
                subscriber.put({"type": "refused", "message": str(exc)})
                return
            self.live[ticket.key] = live
            live.attach(subscriber)
            live.task = asyncio.create_task(live.run(), name=f"play-{ticket.key}")

    def _new_trial(self, ticket: PlayTicket, seed: int) -> LiveTrial:
        from sharedtable.layout import load_layout

        layout = load_layout(ticket.scenario)
        session = PlaySession(layout, ticket.robot, seed, self.limits.config)
        with self.db.write() as db:
            attempt_id = start_attempt(db, ticket, seed).id
        return LiveTrial(self, ticket, attempt_id, session)

    async def handle(self, ticket: PlayTicket, subscriber: Subscriber, text: str) -> None:
        """One message from a page."""
        try:
            message = json.loads(text)
        except ValueError:
            message = None
        if not isinstance(message, dict) or message.get("type") not in ("start", "choose"):
            subscriber.put({"type": "refused", "message": 'expected {"type": "start"} or "choose"'})
            return
        if message["type"] == "start":
            await self.start(ticket, subscriber)
            return
        live = self.live.get(ticket.key)
        if live is None:
            subscriber.put(
                {
                    "type": "refused",
                    "id": message.get("id"),
                    "message": "this trial is not being played now; nothing was changed",
                }
            )
            return
        await live.choose(subscriber, message)

    def forget(self, live: LiveTrial) -> None:
        """A live trial ended."""
        if self.live.get(live.ticket.key) is live:
            del self.live[live.ticket.key]

    async def close(self) -> None:
        """Stop every live trial (each is closed incomplete)."""
        tasks = [live.task for live in self.live.values() if live.task is not None]
        for task in tasks:
            task.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)

    def status(self) -> dict[str, Any]:
        """How many trials are live, and the bound."""
        return {"live": len(self.live), "max_sessions": self.limits.max_sessions}
