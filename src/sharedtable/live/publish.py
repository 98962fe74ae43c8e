"""A running live trial's progress, into the study database (``sharedtable live --db``).

:class:`ProgressFeed` is the live loop's ``on_turn`` callback: after every turn it publishes
the perceived board, the turn, the blocks placed, the safety stops and the robot's arm on the
table plane (with the safety path's state) through
:class:`~sharedtable.trials.progress.ProgressPublisher`, so the experimenter's participant page
shows the trial as it runs. :meth:`ProgressFeed.close` marks how the run ended: ``finished``
(every block placed), ``failed`` (ended without, e.g. at the time limit) or ``interrupted``
(an error, Ctrl-C, a signal). The CLI closes the feed after the robot was stopped, so a slow
database never delays a stop. With ``frames`` the feed also takes the live loop's frames
(:meth:`ProgressFeed.on_frame`) and publishes the overhead camera's newest one about once a
second from a thread of its own (:class:`~sharedtable.live.frame_feed.OverheadFrames`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from sharedtable.errors import SharedTableError
from sharedtable.kernel.turn import TurnOutcome
from sharedtable.shutdown import Terminated

if TYPE_CHECKING:  # pragma: no cover
    from sharedtable.live.frame_feed import OverheadFrames
    from sharedtable.live.progress import LiveFrame
    from sharedtable.live.record import TrialSlot
    from sharedtable.live.rig import LiveRig
    from sharedtable.trials.progress import ProgressPublisher


def describe(error: BaseException | None) -> str:
    """Why a run stopped early, in one line."""
    if isinstance(error, KeyboardInterrupt):
        return "stopped with Ctrl-C"
    if isinstance(error, Terminated):
        return f"the process was {error}"  # e.g. "terminated by SIGTERM"
    if isinstance(error, SystemExit):
        return f"the process was stopped (exit {error.code})"
    if isinstance(error, SharedTableError):
        return str(error)
    if error is None:
        return "the process stopped"
    return f"{type(error).__name__}: {error}"


class ProgressFeed:
    """Publishes one live trial's progress, turn by turn (see the module docstring).

    Args:
        publisher: writes the trial's progress row.
        rig: the live trial's parts (its layout, engine and arm).
        frames: publishes the overhead camera's frames, or None (no frames in the database).
    """

    def __init__(
        self, publisher: ProgressPublisher, rig: LiveRig, frames: OverheadFrames | None = None
    ) -> None:
        self.publisher = publisher
        self.rig = rig
        self.frames = frames
        self.turns = 0
        self.safety_stops = 0
        self.last: TurnOutcome | None = None

    @classmethod
    def open(cls, slot: TrialSlot, rig: LiveRig, frames: bool = True) -> ProgressFeed:
        """The feed of the trial in ``slot``, started: the row shows the layout, ``running``
        (and, with ``frames``, the overhead camera's newest frame about once a second).

        Raises:
            SharedTableError: the database refuses (nothing has moved yet).
        """
        from sharedtable.live import frame_feed
        from sharedtable.trials.migrate import open_current
        from sharedtable.trials.progress import ProgressPublisher

        db = open_current(slot.url)
        feed = cls(ProgressPublisher.for_trial(db, slot.code, slot.index, slot.url), rig)
        feed.publisher.start(feed._snapshot(rig.layout.state, 0.0))
        if frames:
            publish = feed.publisher.publish_frame
            feed.frames = frame_feed.OverheadFrames(publish, frame_feed.FRAME_INTERVAL_S).start()
        return feed

    def on_frame(self, frame: LiveFrame) -> None:
        """The live loop's frame callback: the newest frame, for the page (with ``frames``)."""
        if self.frames is not None:
            self.frames.on_frame(frame)

    def __call__(self, outcome: TurnOutcome) -> None:
        """A turn ended: publish where the trial stands."""
        self.turns += 1
        self.safety_stops += outcome.safety_stops
        self.last = outcome
        self.publisher.publish(self._snapshot(outcome.state, outcome.end_s))

    def close(self, completed: bool, error: BaseException | None = None) -> None:
        """The run ended: ``completed`` (the loop returned) or stopped by ``error``. The frames
        stop first, so none is written after the ending."""
        if self.frames is not None:
            self.frames.close()
        if not completed:
            self.publisher.end("interrupted", describe(error))
            return
        state = self.last.state if self.last is not None else self.rig.layout.state
        if state.done():
            self.publisher.end("finished")
            return
        placed = sum(b.placed for b in state.blocks)
        limit = " at its time limit" if self.last is not None and self.last.failed else ""
        self.publisher.end(
            "failed", f"the trial ended{limit} with {placed} of {len(state.blocks)} blocks placed"
        )

    # ------------------------------------------------------------------ internals
    def _snapshot(self, state, time_s: float):
        from sharedtable.trials.progress import snapshot

        return snapshot(
            state, self.rig.layout.geometry, self.turns, time_s, self.safety_stops, self._robot()
        )

    def _robot(self) -> dict[str, Any] | None:
        """The robot's arm on the table plane and whether the safety path holds it; None if
        the backend does not know its pose."""
        try:
            segments, radii = self.rig.arm.planar_capsules()
        except SharedTableError:
            return None
        return {
            "segments": [[[round(float(v), 5) for v in p] for p in seg] for seg in segments],
            "radii": [round(float(r), 5) for r in radii],
            "stopped": self.rig.engine.monitor.stopped,
        }
