"""What publishing a live trial's progress costs the live loop: one write per turn.

Usage: ``python benchmarks/bench_progress.py [--db URL] [--writes N]``

``--db``: a study database to write into (default: a fresh SQLite file in a temporary folder;
a PostgreSQL URL must name a database the role may create tables in). The benchmark creates a
study with one consented participant, starts a progress row and times ``--writes`` calls of
:meth:`~sharedtable.trials.progress.ProgressPublisher.publish` with the ``hard`` layout's board
(24 blocks) and a two-link arm, as ``sharedtable live --db`` makes after every turn. Side by
side, in the same run: the turns of ``simulate``'s ``hard`` x supportive x ``closest`` episode
(seed 0), whose median length [s] the write time is compared with.

The camera's frames (``live/frame_feed.py``): what the frame period pays (the copy of a
640 x 480 frame that :meth:`~sharedtable.live.frame_feed.OverheadFrames.on_frame` keeps) against
the 33.3 ms period at 30 fps, and what the publishing thread pays once a second (encoding the
synthetic camera's frame as a 320 px JPEG, and the write of
:meth:`~sharedtable.trials.progress.ProgressPublisher.publish_frame`), with the JPEG's size.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np


def _publisher(url: str):
    from sharedtable.server.consent import give_consent
    from sharedtable.server.studies import add_participant, create_study
    from sharedtable.trials.db import Database, make_db_engine
    from sharedtable.trials.migrate import upgrade
    from sharedtable.trials.progress import ProgressPublisher

    engine = make_db_engine(url)
    upgrade(engine)
    db = Database(engine)
    with db.write() as session:
        study = create_study(session, f"bench-{time.time_ns()}", rng=np.random.default_rng(0))
        p = add_participant(session, study)
        give_consent(session, p, "paper")
        code = p.code
    return ProgressPublisher.for_trial(db, code, 0, url), engine


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--db", help="database URL (default: a temporary SQLite file)")
    parser.add_argument("--writes", type=int, default=200)
    args = parser.parse_args()
    from sharedtable.layout import load_layout
    from sharedtable.sim.world import simulate_episode
    from sharedtable.trials.db import redact
    from sharedtable.trials.progress import snapshot

    with tempfile.TemporaryDirectory() as folder:
        url = args.db or f"sqlite:///{Path(folder) / 'bench.db'}"
        publisher, engine = _publisher(url)
        lay = load_layout("hard")
        arm = {"segments": [[[0.0, 0.39], [0.2, 0.3]], [[0.2, 0.3], [0.1, 0.1]]]}
        arm |= {"radii": [0.035, 0.035], "stopped": False}
        publisher.start(snapshot(lay.state, lay.geometry))
        times_s = []
        for turn in range(1, args.writes + 1):
            now = snapshot(lay.state, lay.geometry, turn, 3.0 * turn, 0, arm)
            t0 = time.perf_counter()
            publisher.publish(now)
            times_s.append(time.perf_counter() - t0)
        frames = _frame_costs(publisher, lay, args.writes)
        engine.dispose()
    _, episode = simulate_episode(lay, "supportive", "closest", seed=0)
    turn_s = statistics.median(t.duration_s for t in episode.turns)
    write_s = statistics.median(times_s)
    p95_s = sorted(times_s)[int(0.95 * len(times_s)) - 1]
    print(f"database {redact(url) if args.db else 'SQLite file (temporary)'}")
    print(f"progress write: median {write_s * 1e3:.2f} ms, 95th percentile {p95_s * 1e3:.2f} ms")
    print(f"  over {len(times_s)} writes, {publisher.failures} failed")
    print(f"median turn of hard x supportive x closest (simulate, seed 0): {turn_s:.2f} s")
    print(f"write / turn: {write_s / turn_s:.2%}")
    copy_s, encode_s, frame_write_s, size = frames
    print(
        f"camera frame: copy in the frame period {copy_s * 1e3:.3f} ms median "
        f"({copy_s / (1 / 30):.2%} of a 30 fps period); once a second: JPEG "
        f"{encode_s * 1e3:.2f} ms, write {frame_write_s * 1e3:.2f} ms, {size / 1e3:.1f} KB"
    )


def _frame_costs(publisher, lay, n: int) -> tuple[float, float, float, int]:
    """Median [s] of a frame's copy, its JPEG encoding and its write; the JPEG's size [B]."""
    from sharedtable.live.frame_feed import overhead_jpeg
    from sharedtable.live.synthetic_camera import SyntheticCamera, TableSnapshot

    snap = TableSnapshot(lay.state)
    image = SyntheticCamera(lambda: snap, lay.geometry, np.random.default_rng(0)).read().image
    assert image.shape[:2] == (480, 640), image.shape
    copies, encodes, writes = [], [], []
    for k in range(n):
        t0 = time.perf_counter()
        image.copy()
        t1 = time.perf_counter()
        jpeg = overhead_jpeg(image)
        t2 = time.perf_counter()
        publisher.publish_frame(jpeg, 0.1 * k)
        t3 = time.perf_counter()
        copies.append(t1 - t0)
        encodes.append(t2 - t1)
        writes.append(t3 - t2)
    med = statistics.median
    return med(copies), med(encodes), med(writes), len(jpeg)


if __name__ == "__main__":
    main()
