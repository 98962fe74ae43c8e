"""Output files of the study commands: checked before any work, written atomically.

Every output path is checked up front (its folder exists, it is not a folder, it exists only
with ``--force``) so that a bad path costs one ``error:`` line and no computation, and every file
is written through a temporary file and a rename, so an interrupted write never leaves half a
file or destroys the previous one.
"""

from __future__ import annotations

from pathlib import Path

from sharedtable.errors import SharedTableError


def check_output_file(path: str | Path, force: bool = False) -> Path:
    """Check that ``path`` can be written as a file: parent exists, not a folder, ``--force``.

    Raises:
        SharedTableError: With one line naming the problem.
    """
    file = Path(path)
    if file.is_dir():
        raise SharedTableError(f"{file} is a folder; expected a file name")
    if not file.parent.is_dir():
        raise SharedTableError(f"{file}: folder {file.parent} does not exist; create it first")
    if file.exists() and not force:
        raise SharedTableError(f"{file} already exists; use --force to overwrite it")
    return file


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename (never half a file).

    Raises:
        SharedTableError: If the folder is not writable or the disk is full.
    """
    import os
    import tempfile

    try:
        handle, temporary = tempfile.mkstemp(
            dir=path.parent, prefix=f".{path.name}.", suffix=".tmp"
        )
        try:
            with os.fdopen(handle, "wb") as out:
                out.write(data)
            os.replace(temporary, path)
        except BaseException:
            Path(temporary).unlink(missing_ok=True)
            raise
    except OSError as exc:
        raise SharedTableError(f"cannot write {path}: {exc.strerror or exc}") from exc


def check_output_dir(path: str | Path, names: list[str], force: bool = False) -> Path:
    """Check that ``path`` can hold the files ``names``: a folder (or creatable in an existing
    parent) where none of them exists, unless ``force``.

    Raises:
        SharedTableError: With one line naming the problem.
    """
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise SharedTableError(f"{folder} is a file; expected a folder for the report")
    if not folder.exists() and not folder.parent.is_dir():
        raise SharedTableError(f"{folder}: folder {folder.parent} does not exist; create it first")
    for name in names:
        target = folder / name
        if target.is_dir():
            raise SharedTableError(f"{target} is a folder; expected a file name")
        if target.exists() and not force:
            raise SharedTableError(f"{target} already exists; use --force to overwrite the report")
    return folder
