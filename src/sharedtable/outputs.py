"""Output paths, checked before any work is done, and files written so that nothing is lost.

Every command that writes a file or a folder calls :func:`output_file` or :func:`output_dir`
first: a bad path (a folder where a file is expected, a file in the way of a folder, an
existing file without ``--force``, a suffix the command cannot write) is a one-line
:class:`~sharedtable.errors.SharedTableError` before the command runs, not a traceback after.
Missing parent folders are created. :func:`write_text` replaces a file atomically.
"""

from __future__ import annotations

import os
from pathlib import Path

from sharedtable.errors import SharedTableError


def _make_parent(path: Path) -> None:
    parent = path.parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise SharedTableError(f"cannot write {path}: {parent} is a file, not a folder") from None
    except OSError as exc:
        raise SharedTableError(f"cannot create folder {parent}: {exc.strerror}") from None
    if not parent.is_dir():
        raise SharedTableError(f"cannot write {path}: {parent} is not a folder")
    if not os.access(parent, os.W_OK):
        raise SharedTableError(f"cannot write {path}: folder {parent} is not writable")


def output_file(
    path: str | Path,
    force: bool = False,
    suffixes: tuple[str, ...] | None = None,
    option: str = "--out",
) -> Path:
    """A file path the command may write (checked, parent folder created).

    Args:
        path: the requested output file.
        force: an existing file may be overwritten.
        suffixes: the suffixes the command can write (lower case, with the dot), or None.
        option: the option that named it (for messages).

    Raises:
        SharedTableError: the path is a folder, has a wrong suffix, or exists without ``force``.
    """
    path = Path(path)
    if path.is_dir():
        raise SharedTableError(f"{option} {path} is a folder; give a file name")
    if suffixes is not None and path.suffix.lower() not in suffixes:
        raise SharedTableError(
            f"{option} {path}: the file name must end in one of {', '.join(suffixes)}"
        )
    if path.exists() and not force:
        raise SharedTableError(f"{path} exists; pass --force to overwrite it")
    _make_parent(path)
    return path


def output_dir(
    path: str | Path, force: bool = False, names: tuple[str, ...] = (), option: str = "--out"
) -> Path:
    """A folder the command may write into (created if missing).

    Args:
        path: the requested folder.
        force: the files ``names`` in it may be overwritten.
        names: the files the command writes there (refused if present, without ``force``).
        option: the option that named it (for messages).

    Raises:
        SharedTableError: a file is in the way, one of ``names`` exists without ``force``, or
            the folder cannot be created or written.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise SharedTableError(f"{option} {path} is a file; give a folder")
    existing = [path / n for n in names if (path / n).exists()]
    if existing and not force:
        raise SharedTableError(f"{existing[0]} exists; pass --force to overwrite it")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise SharedTableError(f"cannot create folder {path}: a file is in the way") from None
    except OSError as exc:
        raise SharedTableError(f"cannot create folder {path}: {exc.strerror}") from None
    if not os.access(path, os.W_OK):
        raise SharedTableError(f"folder {path} is not writable")
    return path


def write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (a temporary file, then a rename).

    Raises:
        SharedTableError: the write failed (disk full, permissions); ``path`` is unchanged.
    """
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise SharedTableError(f"cannot write {path}: {exc.strerror}") from None
