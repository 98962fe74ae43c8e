"""Skip a picture whose inputs did not change: a SHA-256 of its inputs, stored beside the file.

A picture ``P`` written with :func:`record` gets a sidecar ``P.inputs.json`` holding the
digest of its inputs (:func:`inputs_digest`: canonical JSON of a mapping), the digest of the
file's bytes and the inputs themselves (to see why a picture was redrawn). :func:`is_fresh`
is true only when the sidecar's input digest equals the new one *and* the file still has the
recorded bytes, so a deleted, truncated or replaced picture is redrawn.

The inputs of an animation include :func:`drawing_digest`, a digest of the code that turns a
step log into frames (``viz/`` and ``experiments/pictures.py``), beside the run's own version
and code fingerprint (:func:`sharedtable.provenance.version_stamp`, which covers the
simulator but not the drawing): an edit of how frames are drawn redraws the pictures (the
version alone does not change while the code is edited).
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any

SIDECAR_SUFFIX = ".inputs.json"


def inputs_digest(inputs: Mapping[str, Any]) -> str:
    """SHA-256 (hex) of ``inputs`` as canonical JSON (sorted keys, no spaces)."""
    blob = json.dumps(inputs, sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(blob.encode()).hexdigest()


DRAWING_CODE = ("viz", "experiments/pictures.py")
"""The package's folders and files whose code draws an animation from a step log."""


@lru_cache(maxsize=1)
def drawing_digest() -> str:
    """SHA-256 (hex) of the ``.py`` files of :data:`DRAWING_CODE` in the installed package
    (:func:`sharedtable.provenance.hash_sources`, as the runs' code fingerprint)."""
    from sharedtable.provenance import hash_sources

    h = hashlib.sha256()
    hash_sources(h, DRAWING_CODE)
    return h.hexdigest()


def file_digest(path: Path) -> str:
    """SHA-256 (hex) of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def sidecar_path(path: str | Path) -> Path:
    """Where the inputs of picture ``path`` are recorded."""
    path = Path(path)
    return path.with_name(path.name + SIDECAR_SUFFIX)


def is_fresh(path: str | Path, digest: str) -> bool:
    """True when ``path`` exists, was recorded with input digest ``digest`` and is unchanged."""
    path = Path(path)
    side = sidecar_path(path)
    if not (path.is_file() and side.is_file()):
        return False
    try:
        meta = json.loads(side.read_text())
    except (OSError, ValueError):
        return False
    if not isinstance(meta, dict) or meta.get("inputs_sha256") != digest:
        return False
    return meta.get("file_sha256") == file_digest(path)


def is_recorded(path: str | Path) -> bool:
    """True when ``path`` is a picture this module recorded and it is unchanged since."""
    path = Path(path)
    try:
        meta = json.loads(sidecar_path(path).read_text())
        return isinstance(meta, dict) and meta.get("file_sha256") == file_digest(path)
    except (OSError, ValueError):
        return False


def record(path: str | Path, digest: str, inputs: Mapping[str, Any]) -> Path:
    """Write the sidecar of picture ``path`` (atomically); returns the sidecar's path."""
    path = Path(path)
    side = sidecar_path(path)
    meta = {"inputs_sha256": digest, "file_sha256": file_digest(path), "inputs": dict(inputs)}
    tmp = side.with_name(f".{side.name}.tmp")
    tmp.write_text(json.dumps(meta, indent=1, sort_keys=True) + "\n")
    os.replace(tmp, side)
    return side


__all__ = [
    "SIDECAR_SUFFIX",
    "drawing_digest",
    "file_digest",
    "inputs_digest",
    "is_fresh",
    "is_recorded",
    "record",
    "sidecar_path",
]
