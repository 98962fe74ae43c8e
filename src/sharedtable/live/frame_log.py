"""The live loop's per-frame log, for replay (JSON lines).

Line 1 is a header: ``{"log": "sharedtable-live", "version": 1, "layout", "board", ...}`` with
the board the trial starts from. Then one line per frame the loop took: ``frame`` (the camera's
index), ``t_s`` (trial clock [s]; the frames before turn 1, while the loop homes the robot and
checks the table, are on the setup clock), ``turn``, and either ``"lost": true`` or the frame's
reading: ``clearance_m`` (perceived glove-to-robot, null without a glove), ``safety``
(``running`` / ``stopped``), ``cells`` and ``slots`` (occupied and hidden places by name),
``robot`` (the arm's status), and when they happen ``event`` (a stop or resume command with its
latency) and ``moves`` (board changes the filter accepted). Lines without ``frame`` mark what
happens between frames: ``turn_start`` (with the robot's action), ``moves`` accepted on the
arm's report of a release, and ``turn_end`` (with the turn's outcome). The board at any line is
the header's board with the moves so far applied.

The file is streamed to a temporary file next to the target and renamed onto it when the trial
ends, so an existing log is never half-overwritten (the path is checked, as every output, by
:func:`sharedtable.outputs.output_file` first). If the trial fails, what was logged is kept as
``FILE.partial``.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

from sharedtable.errors import SharedTableError

FORMAT = "sharedtable-live"
VERSION = 1


class FrameLog:
    """JSON lines written as the trial runs (see the module docstring).

    Args:
        path: the log file (already checked by :func:`sharedtable.outputs.output_file`).
        header: fields of the first line (``layout``, ``board``, parameters).
    """

    def __init__(self, path: str | Path, header: dict[str, Any]) -> None:
        self.path = Path(path)
        try:
            fd, tmp = tempfile.mkstemp(
                dir=self.path.parent, prefix=f".{self.path.name}.", suffix=".tmp"
            )
        except OSError as exc:
            raise SharedTableError(f"cannot write {self.path}: {exc.strerror or exc}") from None
        self._tmp = Path(tmp)
        self._out = os.fdopen(fd, "w", encoding="utf-8")
        self.lines = 0
        self.write({"log": FORMAT, "version": VERSION} | header)

    def write(self, entry: dict[str, Any]) -> None:
        """One line."""
        self._out.write(json.dumps(entry, separators=(",", ":")) + "\n")
        self.lines += 1

    def close(self, ok: bool = True) -> Path:
        """Finish: rename onto the target (``ok``) or keep as ``FILE.partial``; returns the
        path written."""
        if self._out.closed:
            return self.path
        self._out.close()
        target = self.path if ok else self.path.with_name(self.path.name + ".partial")
        try:
            os.replace(self._tmp, target)
        except OSError as exc:
            self._tmp.unlink(missing_ok=True)
            raise SharedTableError(f"cannot write {target}: {exc.strerror or exc}") from None
        return target


def read_frame_log(path: str | Path) -> tuple[dict, list[dict]]:
    """The header and the frame entries of a log.

    Raises:
        SharedTableError: not a live-loop log.
    """
    lines = Path(path).read_text(encoding="utf-8").splitlines()
    try:
        entries = [json.loads(line) for line in lines if line.strip()]
    except json.JSONDecodeError as exc:
        raise SharedTableError(f"{path}: not JSON lines ({exc})") from None
    if not entries or entries[0].get("log") != FORMAT:
        raise SharedTableError(f"{path}: not a live-loop frame log")
    return entries[0], entries[1:]
