"""The trial-log schema: one row per participant x trial, long format, CSV or Parquet.

:data:`COLUMNS` is the single source of truth (``docs/study.md`` documents the same table).
:func:`validate_trials` checks a raw table and returns a typed, canonical copy; every problem is
reported as one :class:`~sharedtable.errors.SharedTableError` line naming the column, the row
(counted from 1 after the header) and the offending value. Cells are parsed by a pydantic model
built from :data:`COLUMNS`; the checks across rows (one ``excluded`` flag per participant, no
trial twice, every condition once) are not per-row constraints, so they are written out here.

Design: the two within-subject factors are the columns ``robot`` and ``scenario``; their levels
are the names found in the data (at least two each), the paper's ``task-oriented, supportive``
and ``easy, hard`` being the default and coming first as reference levels (:func:`levels`).

Exclusion rule: participants are excluded with the optional boolean column ``excluded`` (and
an optional free-text ``exclusion_reason``), constant over the participant's rows. Excluded rows
stay in the file, may be incomplete (missing trials, blank measures), and are dropped before any
statistic; see :func:`included_trials`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

from sharedtable.errors import SharedTableError
from sharedtable.study.design import FACTORS, PAPER_ROBOTS, PAPER_SCENARIOS

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

ROBOTS: tuple[str, str] = PAPER_ROBOTS
"""The paper's levels of the robot factor, reference level first (the default design)."""

SCENARIOS: tuple[str, str] = PAPER_SCENARIOS
"""The paper's levels of the scenario factor, reference level first (the default design)."""

SCALE_ITEMS: tuple[str, ...] = ("q1", "q2", "q3", "q4", "q5")
INDIVIDUAL_ITEMS: tuple[str, ...] = ("i1", "i2", "i3", "i4", "i5")
MEASURE_COLUMNS: tuple[str, ...] = (
    "safety_stops",
    "robot_time_s",
    "human_time_s",
    "human_idle_ratio",
    "robot_supportive_actions",
    "human_supportive_actions",
)
"""The objective measures of a trial, as the study server's API names them too."""

TRIALS_PER_PARTICIPANT = len(ROBOTS) * len(SCENARIOS)
"""Trials per participant in the paper's design."""


@dataclass(frozen=True)
class Column:
    """Specification of one column of the trial log.

    Attributes:
        name: Column name.
        kind: ``str``, ``int``, ``float`` or ``bool``.
        description: One line for the documentation.
        required: Whether the column must be present.
        minimum: Smallest allowed value (numbers).
        maximum: Largest allowed value (numbers).
        exclusive_minimum: Whether ``minimum`` itself is not allowed.
    """

    name: str
    kind: str
    description: str
    required: bool = True
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: bool = False

    def expectation(self) -> str:
        """Describe the accepted values in a few words (used in error messages)."""
        if self.kind == "bool":
            return "true or false"
        if self.kind == "str":
            return "a non-empty string"
        noun = "an integer" if self.kind == "int" else "a number"
        if self.minimum is not None and self.maximum is not None:
            return f"{noun} in {_fmt(self.minimum)}..{_fmt(self.maximum)}"
        if self.minimum is not None:
            return f"{noun} {'>' if self.exclusive_minimum else '>='} {_fmt(self.minimum)}"
        return noun


def _fmt(value: float) -> str:
    return str(int(value)) if float(value).is_integer() else str(value)


def _likert(name: str, what: str) -> Column:
    return Column(name, "int", what, minimum=1, maximum=5)


COLUMNS: tuple[Column, ...] = (
    Column("participant", "str", "Participant identifier (kept as text: 'P01', '7')."),
    Column("robot", "str", "Robot mode of the trial (a level of the robot factor)."),
    Column("scenario", "str", "Block configuration of the trial (a level of the scenario factor)."),
    Column("order", "int", "Position of the trial in the session (1 = first).", minimum=1),
    Column("safety_stops", "int", "Number of robot safety stops in the trial.", minimum=0),
    Column(
        "robot_time_s",
        "float",
        "Robot task completion time, seconds.",
        minimum=0,
        exclusive_minimum=True,
    ),
    Column(
        "human_time_s",
        "float",
        "Human task completion time, seconds.",
        minimum=0,
        exclusive_minimum=True,
    ),
    Column(
        "human_idle_ratio",
        "float",
        "Accumulated human waiting time / human task time.",
        minimum=0,
        maximum=1,
    ),
    Column("robot_supportive_actions", "int", "Supportive actions taken by the robot.", minimum=0),
    Column("human_supportive_actions", "int", "Supportive actions taken by the human.", minimum=0),
    *(_likert(f"q{k}", f"Proficiency scale item {k} as answered (1-5).") for k in range(1, 6)),
    *(_likert(f"i{k}", f"Individual item I{k} as answered (1-5).") for k in range(1, 6)),
    Column(
        "excluded",
        "bool",
        "Participant excluded from the analysis (constant per participant).",
        required=False,
    ),
    Column(
        "exclusion_reason", "str", "Why the participant was excluded (free text).", required=False
    ),
    Column(
        "synthetic", "bool", "True for data made by 'sharedtable study example'.", required=False
    ),
)
"""Every column of the trial log, in canonical order."""

COLUMN_BY_NAME: dict[str, Column] = {c.name: c for c in COLUMNS}
REQUIRED_COLUMNS: tuple[str, ...] = tuple(c.name for c in COLUMNS if c.required)
KEY_COLUMNS: tuple[str, str, str] = ("participant", *FACTORS)

_TRUE = {"true", "t", "yes", "y", "1"}
_FALSE = {"false", "f", "no", "n", "0"}
_RANGE_ERRORS = {"greater_than", "greater_than_equal", "less_than", "less_than_equal"}
_MAX_SHOWN = 3


def _rows(positions: Sequence[int]) -> str:
    shown = ", ".join(str(p + 1) for p in positions[:_MAX_SHOWN])
    more = f" and {len(positions) - _MAX_SHOWN} more" if len(positions) > _MAX_SHOWN else ""
    return f"row{'s' if len(positions) > 1 else ''} {shown}{more}"


def _is_blank(value: Any) -> bool:
    if value is None:
        return True
    if isinstance(value, str):
        return value.strip() == ""
    if type(value).__name__ in ("NAType", "NaTType"):  # pandas.NA, pandas.NaT
        return True
    try:
        return bool(value != value)  # NaN
    except (TypeError, ValueError):
        return False


def _is_bool(value: Any) -> bool:
    return isinstance(value, bool) or type(value).__name__ == "bool_"


def _number(value: Any) -> float:
    """A finite float from a cell (``'3'``, ``'3.0'``, ``3``); booleans are not numbers."""
    if _is_bool(value):
        raise ValueError("a boolean is not a number")
    number = float(value.strip()) if isinstance(value, str) else float(value)
    if not math.isfinite(number):
        raise ValueError("not finite")
    return number


def _text(value: Any) -> str:
    if isinstance(value, float) and value.is_integer():
        value = int(value)
    return str(value).strip()


def _boolean(value: Any) -> bool:
    if _is_bool(value):
        return bool(value)
    text = str(value).strip().lower()
    if text in _TRUE | _FALSE:
        return text in _TRUE
    raise ValueError("not a boolean")


def _row_model() -> Any:
    """The pydantic model of one row, built from :data:`COLUMNS` (cells blank -> None)."""
    from pydantic import BeforeValidator, ConfigDict, Field, create_model

    fields: dict[str, Any] = {}
    for c in COLUMNS:
        if c.kind == "str":
            kind: Any = Annotated[str, BeforeValidator(_text)]
        elif c.kind == "bool":
            kind = Annotated[bool, BeforeValidator(_boolean)]
        else:
            bounds = {"le": c.maximum}
            bounds["gt" if c.exclusive_minimum else "ge"] = c.minimum
            base = int if c.kind == "int" else float
            kind = Annotated[base, BeforeValidator(_number), Field(**bounds)]
        fields[c.name] = (kind | None, None)
    return create_model("TrialRow", __config__=ConfigDict(extra="forbid"), **fields)


def _parse_cells(frame: pd.DataFrame, source: str) -> dict[str, list[Any]]:
    """Parse every cell with the row model; raise on the first column (schema order) in error."""
    from pydantic import ValidationError

    model = _row_model()
    names = [c for c in frame.columns]
    parsed: dict[str, list[Any]] = {name: [] for name in names}
    problems: dict[str, dict[str, list[int]]] = {}
    for position, row in enumerate(frame.itertuples(index=False, name=None)):
        cells = {name: None if _is_blank(v) else v for name, v in zip(names, row, strict=True)}
        try:
            values = model.model_validate(cells).model_dump()
        except ValidationError as exc:
            values = dict(cells)
            for error in exc.errors():
                name = str(error["loc"][0])
                kind = "range" if error["type"] in _RANGE_ERRORS else "type"
                problems.setdefault(name, {}).setdefault(kind, []).append(position)
                values[name] = None
        for name in names:
            parsed[name].append(values[name])
    for column in COLUMNS:
        found = problems.get(column.name, {})
        if found.get("type"):
            bad = found["type"]
            raise SharedTableError(
                f"{source}: column {column.name!r}, {_rows(bad)}: expected "
                f"{column.expectation()}, got {frame[column.name].iloc[bad[0]]!r}"
            )
        if found.get("range"):
            bad = found["range"]
            value = _number(frame[column.name].iloc[bad[0]])
            shown = int(value) if column.kind == "int" else value
            raise SharedTableError(
                f"{source}: column {column.name!r}, {_rows(bad)}: value {shown!r} out "
                f"of range, expected {column.expectation()}"
            )
    return parsed


def _ordered(seen: Iterable[str], preferred: Sequence[str]) -> tuple[str, ...]:
    """The levels in ``seen``: known (paper) levels first in their order, then first seen."""
    unique = list(dict.fromkeys(seen))
    return tuple(
        [lv for lv in preferred if lv in unique] + [lv for lv in unique if lv not in preferred]
    )


def _check_design(
    parsed: dict[str, list[Any]], excluded: list[bool], source: str
) -> dict[str, tuple[str, ...]]:
    """Every included participant has every robot x scenario condition; return the levels."""
    rows = [p for p in range(len(excluded)) if not excluded[p]]
    participants = parsed["participant"]
    if not rows:  # everyone excluded (e.g. a study in progress): nothing to check
        return {
            factor: _ordered(parsed[factor], default)
            for factor, default in zip(FACTORS, (ROBOTS, SCENARIOS), strict=True)
        }
    found = {
        factor: _ordered((parsed[factor][p] for p in rows), default)
        for factor, default in zip(FACTORS, (ROBOTS, SCENARIOS), strict=True)
    }
    people = sorted({participants[p] for p in rows})
    for factor, levels in found.items():
        if len(levels) < 2:
            raise SharedTableError(
                f"{source}: column {factor!r} has one level ({levels[0]!r}) among included "
                "participants; a within-subject factor needs at least 2"
            )
        for level in levels:  # a level most participants lack is most likely a typo
            holders = {participants[p] for p in rows if parsed[factor][p] == level}
            if len(holders) * 2 < len(people):
                where = [p for p in rows if parsed[factor][p] == level]
                raise SharedTableError(
                    f"{source}: column {factor!r}, {_rows(where)}: level {level!r} is met by "
                    f"{len(holders)} of {len(people)} included participants (levels "
                    f"{', '.join(levels)}); every participant needs every condition once"
                )
    n_cells = len(found["robot"]) * len(found["scenario"])
    for position, order in enumerate(parsed["order"]):
        if order is not None and order > n_cells:
            raise SharedTableError(
                f"{source}: column 'order', {_rows([position])}: value {order} out of range, "
                f"expected an integer in 1..{n_cells}"
            )
    expected = {(r, s) for r in found["robot"] for s in found["scenario"]}
    seen: dict[str, set[tuple[str, str]]] = {}
    for p in rows:
        seen.setdefault(participants[p], set()).add((parsed["robot"][p], parsed["scenario"][p]))
    for pid, conditions in seen.items():
        lacking = sorted(expected - conditions)
        if lacking:
            listed = ", ".join(f"{r}/{s}" for r, s in lacking)
            raise SharedTableError(
                f"{source}: participant {pid!r} is missing condition(s) {listed}; every "
                f"included participant needs all {n_cells} robot x scenario trials (mark the "
                "participant excluded=true to keep an incomplete record)"
            )
    return found


def validate_trials(raw: pd.DataFrame, source: str = "trial log") -> pd.DataFrame:
    """Validate a raw trial log and return a typed, canonical copy.

    Checks, in order: unknown columns, missing columns, cell types and ranges, blank keys, the
    ``excluded`` flag being constant per participant, blanks, duplicated trials, duplicated
    ``order`` within a participant, and every included participant having every condition.

    Args:
        raw: The table as read (any dtypes; strings are parsed).
        source: Name of the file, used as the prefix of error messages.

    Returns:
        A new frame with the columns in canonical order, ``excluded`` (bool) always present,
        integer columns as nullable ``Int64``, float columns as ``float64``, text as ``str``.
        ``frame.attrs["levels"]`` holds the factor levels (see :func:`levels`).

    Raises:
        SharedTableError: On the first problem found, in one line.
    """
    import pandas as pd

    names = [str(c) for c in raw.columns]
    unknown = [c for c in names if c not in COLUMN_BY_NAME]
    if unknown:
        raise SharedTableError(
            f"{source}: unknown column(s) {', '.join(repr(c) for c in unknown)}; "
            f"expected {', '.join(REQUIRED_COLUMNS)} (optional: excluded, exclusion_reason, "
            "synthetic)"
        )
    repeated = sorted({c for c in names if names.count(c) > 1})
    if repeated:
        raise SharedTableError(f"{source}: column(s) given twice: {', '.join(repeated)}")
    missing = [c for c in REQUIRED_COLUMNS if c not in names]
    if missing:
        raise SharedTableError(f"{source}: missing required column(s) {', '.join(missing)}")
    if len(raw) == 0:
        raise SharedTableError(f"{source}: no rows")

    frame = raw.reset_index(drop=True)
    frame.columns = names
    parsed = _parse_cells(frame, source)
    for key in KEY_COLUMNS:
        blank = [p for p, v in enumerate(parsed[key]) if v in (None, "")]
        if blank:
            raise SharedTableError(
                f"{source}: column {key!r}, {_rows(blank)}: empty; expected "
                f"{COLUMN_BY_NAME[key].expectation()}"
            )
    n_rows = len(frame)
    excluded = [bool(flag) for flag in parsed.get("excluded", [False] * n_rows)]
    participants = parsed["participant"]

    flags: dict[str, set[bool]] = {}
    for pid, flag in zip(participants, excluded, strict=True):
        flags.setdefault(pid, set()).add(flag)
    mixed = [pid for pid, seen in flags.items() if len(seen) > 1]
    if mixed:
        raise SharedTableError(
            f"{source}: participant {mixed[0]!r} is marked excluded in some rows but not in "
            "others; 'excluded' must be the same on all rows of a participant"
        )

    for column in COLUMNS:
        if not column.required or column.name in KEY_COLUMNS:
            continue
        empty = [p for p, v in enumerate(parsed[column.name]) if v is None and not excluded[p]]
        if empty:
            raise SharedTableError(
                f"{source}: column {column.name!r}, {_rows(empty)}: empty; expected "
                f"{column.expectation()} (only excluded participants may have blanks)"
            )

    keys: dict[tuple[str, str, str], list[int]] = {}
    for position in range(n_rows):
        key = (participants[position], parsed["robot"][position], parsed["scenario"][position])
        keys.setdefault(key, []).append(position)
    for (pid, robot, scenario), positions in keys.items():
        if len(positions) > 1:
            raise SharedTableError(
                f"{source}: duplicated trial: participant {pid!r}, robot {robot!r}, scenario "
                f"{scenario!r} appears {len(positions)} times ({_rows(positions)})"
            )

    orders: dict[tuple[str, int], list[int]] = {}
    for position, order in enumerate(parsed["order"]):
        if order is not None:
            orders.setdefault((participants[position], order), []).append(position)
    for (pid, order), positions in orders.items():
        if len(positions) > 1:
            raise SharedTableError(
                f"{source}: participant {pid!r} has order {order} on {len(positions)} trials "
                f"({_rows(positions)}); each trial needs its own position in the session"
            )
    found = _check_design(parsed, excluded, source)

    out: dict[str, Any] = {}
    for column in COLUMNS:
        if column.name == "excluded":
            out["excluded"] = pd.Series(excluded, dtype=bool)
        elif column.name not in parsed:
            continue
        elif column.kind == "int":
            out[column.name] = pd.array(parsed[column.name], dtype="Int64")
        elif column.kind == "float":
            values = [math.nan if v is None else v for v in parsed[column.name]]
            out[column.name] = pd.Series(values, dtype="float64")
        elif column.kind == "bool":
            out[column.name] = pd.Series([bool(v) for v in parsed[column.name]], dtype=bool)
        else:
            values = ["" if v is None else v for v in parsed[column.name]]
            out[column.name] = pd.Series(values, dtype=str)
    clean = pd.DataFrame(out)
    clean.attrs["levels"] = {factor: list(lv) for factor, lv in found.items()}
    return clean


def levels(trials: pd.DataFrame) -> dict[str, tuple[str, ...]]:
    """The levels of ``robot`` and ``scenario`` among included participants, reference first.

    The paper's levels, where present, come first in the paper's order (so the default design
    reads ``task-oriented, supportive`` and ``easy, hard``); other names follow in the order of
    their first row.
    """
    data = included_trials(trials)
    return {
        factor: _ordered(data[factor].astype(str), default)
        for factor, default in zip(FACTORS, (ROBOTS, SCENARIOS), strict=True)
    }


def included_trials(trials: pd.DataFrame) -> pd.DataFrame:
    """Drop the rows of excluded participants (validated frame in, validated frame out)."""
    if "excluded" not in trials.columns:
        return trials.reset_index(drop=True)
    return trials.loc[~trials["excluded"].astype(bool)].reset_index(drop=True)


def exclusions(trials: pd.DataFrame) -> dict[str, str]:
    """Map each excluded participant to its reason (empty string if none given)."""
    if "excluded" not in trials.columns:
        return {}
    rows = trials.loc[trials["excluded"].astype(bool)]
    reasons: dict[str, str] = {}
    for _, row in rows.iterrows():
        reason = str(row.get("exclusion_reason", "") or "")
        pid = str(row["participant"])
        if pid not in reasons or (reason and not reasons[pid]):
            reasons[pid] = reason
    return reasons


def is_synthetic(trials: pd.DataFrame) -> bool:
    """True if any row carries ``synthetic = true``."""
    return "synthetic" in trials.columns and bool(trials["synthetic"].astype(bool).any())


_CSV = (".csv",)
_PARQUET = (".parquet", ".pq")


def file_format(path: Path) -> str:
    """``csv`` or ``parquet``, from the file name.

    Raises:
        SharedTableError: For another suffix.
    """
    suffix = path.suffix.lower()
    if suffix in _CSV:
        return "csv"
    if suffix in _PARQUET:
        return "parquet"
    raise SharedTableError(
        f"{path}: unsupported file type {suffix or '(none)'!r}; use .csv or .parquet"
    )


def read_trials(path: str | Path) -> pd.DataFrame:
    """Read and validate a trial log from CSV or Parquet (chosen by the file extension).

    Args:
        path: The ``.csv`` or ``.parquet`` file.

    Returns:
        The validated frame (see :func:`validate_trials`).

    Raises:
        SharedTableError: If the file is missing, unreadable, or fails validation.
    """
    import pandas as pd

    file = Path(path)
    fmt = file_format(file)
    if file.is_dir():
        raise SharedTableError(f"{file} is a folder; expected a .{fmt} trial log")
    if not file.is_file():
        raise SharedTableError(f"trial log not found: {file}")
    try:
        if fmt == "csv":
            raw = pd.read_csv(file, dtype=str, keep_default_na=False, skipinitialspace=True)
        else:
            raw = pd.read_parquet(file)
    except pd.errors.EmptyDataError as exc:
        raise SharedTableError(f"{file}: empty file") from exc
    except (pd.errors.ParserError, UnicodeDecodeError, OSError, ValueError) as exc:
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise SharedTableError(f"{file}: cannot read {fmt} ({first})") from exc
    return validate_trials(raw, source=str(file))


def write_trials(trials: pd.DataFrame, path: str | Path, force: bool = False) -> Path:
    """Write a trial log to CSV or Parquet, refusing to overwrite unless ``force``.

    Args:
        trials: The table (validated or not; it is validated before writing).
        path: Target ``.csv`` or ``.parquet`` file; its folder must exist.
        force: Overwrite an existing file.

    Returns:
        The path written.

    Raises:
        SharedTableError: If the path is not writable as a file, exists and ``force`` is
            false, or the data are invalid.
    """
    import io

    from sharedtable.outputs import output_file, write_bytes

    file = Path(path)
    fmt = file_format(file)
    output_file(file, force)
    clean = validate_trials(trials, source="data to write")
    buffer = io.BytesIO()
    if fmt == "csv":
        buffer.write(clean.to_csv(index=False).encode("utf-8"))
    else:
        clean.to_parquet(buffer, index=False)
    write_bytes(file, buffer.getvalue())
    return file
