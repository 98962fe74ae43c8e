"""The results store: one row per run, in Parquet, never lost, never stale, one writer at a time.

Layout of an output folder::

    results.parquet        the merged table (what users read)
    results.parts/         rows written while runs finish, merged into the table at the end
    .results.lock          held by the process writing the folder (``filelock``)

Rules:

* **Marker.** Every file carries ``sharedtable`` -> ``{"format": "sharedtable-results",
  "version": 2}`` in its Parquet schema metadata. A file without it is *foreign*, one that cannot
  be read is *corrupt*, one that lacks the required columns or has a bad seed is *damaged*: each
  gives a one-line error naming the file and the problem, and is never overwritten.
* **Identity.** A row's ``run_id`` hashes everything that determines the run
  (:mod:`sharedtable.provenance`); resume reuses a row only if its ``run_id`` matches.
* **No loss.** Finished runs are appended as new part files (each written to a unique temporary
  name and renamed), so an interrupted writer, a full disk or a killed process loses at most the
  rows not yet appended; the next run merges the parts it finds. The merge writes the table to a
  unique temporary name and renames it, then removes the merged parts.
* **One writer.** :meth:`ResultsStore.locked` takes the folder's lock, waiting for another
  process that holds it (with a message), so two processes on one folder end with the union of
  their rows, each once.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import sys
from pathlib import Path

from sharedtable.errors import SharedTableError

FORMAT = {"format": "sharedtable-results", "version": 2}
REQUIRED_COLUMNS = (
    "run_id",
    "experiment",
    "layout",
    "robot",
    "human",
    "planner",
    "seed",
    "failed",
    "task_time_s",
    "robot_time_s",
    "human_time_s",
    "safety_stops",
)
TABLE = "results.parquet"
PARTS = "results.parts"
LOCK = ".results.lock"


def read_results(path: Path, required: tuple[str, ...] = REQUIRED_COLUMNS):
    """The results table in one Parquet file (a pandas DataFrame); checks that it is ours.

    Raises:
        SharedTableError: the file is corrupt, foreign, of another format version, or damaged.
    """
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(path)
    except Exception as exc:  # pyarrow raises several types for damaged files
        raise SharedTableError(
            f"{path} is not a readable Parquet file ({type(exc).__name__}); move it away or "
            "choose another --out"
        ) from None
    meta = table.schema.metadata or {}
    try:
        marker = json.loads(meta.get(b"sharedtable", b"{}"))
    except ValueError:
        marker = {}
    if not isinstance(marker, dict) or marker.get("format") != FORMAT["format"]:
        raise SharedTableError(
            f"{path} is not a sharedtable results file (no sharedtable marker); it is left "
            "untouched: choose another --out"
        )
    if marker.get("version") != FORMAT["version"]:
        raise SharedTableError(
            f"{path}: results format version {marker.get('version')} (this sharedtable writes "
            f"version {FORMAT['version']}); its runs cannot be matched, so it is left untouched: "
            "move it away or choose another --out"
        )
    df = table.to_pandas()
    missing = [c for c in required if c not in df.columns]
    if missing:
        raise SharedTableError(f"{path} is damaged: it lacks the columns {', '.join(missing)}")
    bad = [s for s in df["seed"] if not _is_seed(s)]
    if bad:
        raise SharedTableError(f"{path} is damaged: bad seed value {bad[0]!r}")
    if df["run_id"].isna().any():
        raise SharedTableError(f"{path} is damaged: a row has no run_id")
    return df


def _is_seed(value) -> bool:
    try:
        f = float(value)
    except (TypeError, ValueError):
        return False
    return math.isfinite(f) and f >= 0 and f == int(f)


def write_results(df, path: Path) -> None:
    """Write ``df`` to ``path`` atomically, with the format marker.

    Raises:
        SharedTableError: the write failed (disk full, permissions); ``path`` is unchanged.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(df, preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta[b"sharedtable"] = json.dumps(FORMAT).encode()
    table = table.replace_schema_metadata(meta)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise SharedTableError(f"cannot write {path}: {exc.strerror or exc}") from None


class ResultsStore:
    """The results of one output folder (see the module docstring)."""

    def __init__(self, out_dir: Path) -> None:
        self.dir = Path(out_dir)
        self.table = self.dir / TABLE
        self.parts = self.dir / PARTS
        self._n_parts = 0

    @contextlib.contextmanager
    def locked(self, wait_message: bool = True):
        """Hold the folder's lock (waiting for another writer, with a message on stderr)."""
        from filelock import FileLock, Timeout

        lock = FileLock(self.dir / LOCK)
        try:
            lock.acquire(timeout=0)
        except Timeout:
            if wait_message:
                print(
                    f"waiting for another sharedtable process writing {self.dir} ...",
                    file=sys.stderr,
                )
            lock.acquire()
        try:
            yield self
        finally:
            lock.release()

    def part_files(self) -> list[Path]:
        return sorted(self.parts.glob("*.parquet")) if self.parts.is_dir() else []

    def read(self):
        """Every row of the folder (table and parts), each ``run_id`` once (first kept)."""
        import pandas as pd

        frames = [read_results(self.table)] if self.table.exists() else []
        frames += [read_results(p) for p in self.part_files()]
        if not frames:
            return pd.DataFrame(columns=list(REQUIRED_COLUMNS))
        df = pd.concat(frames, ignore_index=True)
        return df.drop_duplicates("run_id", keep="first").reset_index(drop=True)

    def append(self, rows: list[dict]) -> None:
        """Save finished rows as a new part file.

        Raises:
            SharedTableError: the part could not be written (the rows are not saved).
        """
        import pandas as pd

        if not rows:
            return
        if self.parts.exists() and not self.parts.is_dir():
            raise SharedTableError(f"cannot save results: {self.parts} is not a folder")
        self.parts.mkdir(exist_ok=True)
        self._n_parts += 1
        name = f"part-{os.getpid()}-{self._n_parts:06d}.parquet"
        write_results(pd.DataFrame(rows), self.parts / name)

    def merge(self) -> None:
        """Fold every part into the table (atomically), then remove the merged parts."""
        parts = self.part_files()
        if not parts:
            return
        write_results(self.read(), self.table)
        for p in parts:
            with contextlib.suppress(OSError):
                p.unlink()
        with contextlib.suppress(OSError):
            self.parts.rmdir()
