"""A live trial's progress rows (trials/progress.py): started, updated in place per turn,
ended once, replaced by a new run of the same trial, refused without consent, and a failed
write skipped without stopping the trial."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta

import pytest

pytest.importorskip("sqlalchemy")

from sqlalchemy import text  # noqa: E402
from sqlalchemy.exc import IntegrityError  # noqa: E402

from sharedtable.errors import SharedTableError  # noqa: E402
from sharedtable.layout import load_layout  # noqa: E402
from sharedtable.trials.db import Database  # noqa: E402
from sharedtable.trials.models import TrialProgress  # noqa: E402
from sharedtable.trials.progress import (  # noqa: E402
    ProgressPublisher,
    board_cells,
    latest_progress,
    snapshot,
)
from sharedtable.trials.records import NoConsent, participant_by_code  # noqa: E402


class Clock:
    """A settable UTC clock."""

    def __init__(self) -> None:
        self.now = datetime(2026, 5, 4, 10, 0, tzinfo=UTC)

    def __call__(self) -> datetime:
        return self.now

    def advance(self, seconds: float) -> None:
        self.now += timedelta(seconds=seconds)


@pytest.fixture()
def study(lab_study):
    return lab_study.db, lab_study.url, (lab_study.code, lab_study.unconsented)


def _row(db: Database, trial_id: int) -> TrialProgress:
    with db.read() as session:
        return session.get(TrialProgress, trial_id)


def test_a_board_snapshot_places_each_block_at_its_centre_and_counts_the_placed_ones():
    lay = load_layout("fig2")
    cells = board_cells(lay.state, lay.geometry)
    assert set(cells) == {b.id for b in lay.state.blocks}
    for b in lay.state.blocks:
        where, x, y = cells[b.id]
        assert where == str(b.location)
        assert (x, y) == pytest.approx(tuple(lay.geometry.location_xy(b.location)), abs=1e-5)
    first = snapshot(lay.state, lay.geometry)
    assert (first.turn, first.placed, first.blocks) == (0, 0, len(lay.state.blocks))
    final = lay.state
    for b in lay.state.blocks:  # every block on its destination
        final = final.moved(b.id, b.destination)
    assert snapshot(final, lay.geometry, 2, 7.4567).placed == len(lay.state.blocks)
    assert snapshot(final, lay.geometry, 2, 7.4567).time_s == 7.457


def test_a_run_is_started_updated_in_place_and_ended_once(study):
    db, url, (code, _) = study
    clock = Clock()
    lay = load_layout("fig2")
    publisher = ProgressPublisher.for_trial(db, code, 1, url)
    publisher.clock = clock
    publisher.start(snapshot(lay.state, lay.geometry))
    row = _row(db, publisher.trial_id)
    assert (row.status, row.turn, row.placed, row.robot) == ("running", 0, 0, None)
    arm = {"segments": [[[0.0, 0.39], [0.1, 0.2]]], "radii": [0.035], "stopped": True}
    for turn in (1, 2):
        clock.advance(5.0)
        publisher.publish(snapshot(lay.state, lay.geometry, turn, 3.5 * turn, turn + 1, arm))
    row = _row(db, publisher.trial_id)
    assert (row.status, row.turn, row.time_s, row.safety_stops) == ("running", 2, 7.0, 3)
    assert row.robot == arm and row.board == board_cells(lay.state, lay.geometry)
    assert row.updated_at.replace(tzinfo=UTC) == clock.now
    assert row.started_at.replace(tzinfo=UTC) == clock.now - timedelta(seconds=10)
    clock.advance(1.0)
    publisher.end("failed", "the trial ended at its time limit with 0 of 4 blocks placed")
    publisher.end("interrupted", "stopped with Ctrl-C")  # only the first ending counts
    row = _row(db, publisher.trial_id)
    assert row.status == "failed" and row.reason.startswith("the trial ended at its time limit")
    assert row.ended_at.replace(tzinfo=UTC) == clock.now
    with db.read() as session:
        assert session.query(TrialProgress).count() == 1
    with pytest.raises(SharedTableError, match="unknown ending 'done'"):
        ProgressPublisher(db, publisher.trial_id).end("done")


def test_a_new_run_of_the_trial_replaces_the_row_and_the_newest_run_is_the_latest(study):
    db, url, (code, _) = study
    lay = load_layout("fig2")
    clock = Clock()
    runs = {}
    for k in (2, 0, 2):  # trial 3, trial 1, trial 3 again
        clock.advance(60.0)
        publisher = ProgressPublisher.for_trial(db, code, k)
        publisher.clock = clock
        publisher.start(snapshot(lay.state, lay.geometry))
        runs[k] = publisher
    runs[0].end("interrupted", "stopped with Ctrl-C")
    row = _row(db, runs[2].trial_id)
    assert row.status == "running" and row.ended_at is None and row.reason is None
    with db.read() as session:
        assert session.query(TrialProgress).count() == 2
        newest = latest_progress(session, participant_by_code(session, code))
        assert newest.trial_id == runs[2].trial_id  # trial 3's second run started last
        assert newest.trial.position == 2


def test_nothing_is_published_for_a_participant_who_has_not_consented(study):
    db, url, (_, unconsented) = study
    with pytest.raises(NoConsent, match="has not consented"):
        ProgressPublisher.for_trial(db, unconsented, 0, url)
    with pytest.raises(SharedTableError, match="no participant with code 'NOSUCH'"):
        ProgressPublisher.for_trial(db, "NOSUCH", 0, url)


def test_a_failed_write_is_skipped_and_counted_and_the_trial_goes_on(study, caplog):
    db, url, (code, _) = study
    lay = load_layout("fig2")
    publisher = ProgressPublisher.for_trial(db, code, 0, url)
    publisher.start(snapshot(lay.state, lay.geometry))
    with db.write() as session:  # the table goes away under the running trial
        session.execute(text("DROP TABLE trial_progress"))
    publisher.publish(snapshot(lay.state, lay.geometry, 1))  # no exception
    publisher.end("finished")
    assert publisher.failures == 2
    assert "no such table: trial_progress" in caplog.text
    assert "the trial goes on" in caplog.text


def test_a_start_that_fails_is_one_error_before_the_robot_moves(study):
    db, url, (code, _) = study
    lay = load_layout("fig2")
    publisher = ProgressPublisher.for_trial(db, code, 0, url)
    with db.write() as session:
        session.execute(text("DROP TABLE trial_progress"))
    with pytest.raises(SharedTableError, match="cannot publish the trial's progress in"):
        publisher.start(snapshot(lay.state, lay.geometry))


def test_the_schema_refuses_more_blocks_placed_than_on_the_table(study):
    db, url, (code, _) = study
    lay = load_layout("fig2")
    publisher = ProgressPublisher.for_trial(db, code, 0, url)
    publisher.start(snapshot(lay.state, lay.geometry))
    with pytest.raises(IntegrityError, match="ck_progress_counts"), db.write() as session:
        session.execute(text("UPDATE trial_progress SET placed = blocks + 1"))


def test_a_camera_frame_is_kept_newest_only_while_the_run_runs_and_deleted_at_its_end(study):
    db, url, (code, _) = study
    clock = Clock()
    lay = load_layout("fig2")
    publisher = ProgressPublisher.for_trial(db, code, 1, url)
    publisher.clock = clock
    publisher.start(snapshot(lay.state, lay.geometry))
    row = _row(db, publisher.trial_id)
    assert (row.frame_t_s, row.frame_at) == (None, None)
    clock.advance(2.0)
    publisher.publish_frame(b"\xff\xd8first", 1.23456)
    clock.advance(1.0)
    publisher.publish_frame(b"\xff\xd8second", 2.5)  # replaces the first
    with db.read() as session:
        row = session.get(TrialProgress, publisher.trial_id)
        assert "frame_jpeg" not in row.__dict__  # deferred: a poll does not load the image
        assert row.frame_jpeg == b"\xff\xd8second"  # loaded when asked for
        assert row.frame_t_s == 2.5 and row.frame_at.replace(tzinfo=UTC) == clock.now
        assert row.updated_at.replace(tzinfo=UTC) == clock.now - timedelta(seconds=3)  # turns'
    publisher.end("finished")
    publisher.publish_frame(b"\xff\xd8late", 9.0)  # after the end: dropped
    with db.read() as session:
        row = session.get(TrialProgress, publisher.trial_id)
        assert (row.frame_jpeg, row.frame_t_s, row.frame_at) == (None, None, None)
    again = ProgressPublisher.for_trial(db, code, 1, url)  # a new run starts without a frame
    again.start(snapshot(lay.state, lay.geometry))
    ProgressPublisher(db, again.trial_id).publish_frame(b"\xff\xd8new", 0.5)
    again.start(snapshot(lay.state, lay.geometry))  # and a restart clears the earlier one
    with db.read() as session:
        assert session.get(TrialProgress, again.trial_id).frame_jpeg is None
