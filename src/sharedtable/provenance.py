"""What determines a result: a fingerprint of the code and of the data that a run depends on.

A run of an experiment is identified by a hash of everything that determines its outcome (the
layout's content, the policies and their options, the human model, the planner, every simulator
parameter, the seed, the package version and :func:`code_fingerprint`), so a results file is
never resumed with rows that a changed layout, parameter or piece of code would not reproduce.
"""

from __future__ import annotations

import functools
import hashlib
import json
from importlib import resources
from typing import Any

from sharedtable import __version__

# The parts of the package whose code (and shipped models) decide a simulated run's outcome:
# folders (every module in them) and single modules (the mujoco engine's UR5 and the robot body
# its simulated person avoids).
RESULT_CODE = (
    "",
    "kernel",
    "policies",
    "safety",
    "sim",
    "sim/planning",
    "env",
    "robots",
    "twin",
    "live/robot_body.py",
)
RESULT_DATA = ("data/models",)


def hash_sources(h, parts: tuple[str, ...]) -> None:
    """Feed ``h`` (a hashlib hash) the package's ``.py`` sources named by ``parts``: files
    (``.py``) and folders (their ``.py`` files, not recursive; ``""``: the package's top),
    each preceded by its name."""
    root = resources.files("sharedtable")
    for sub in parts:
        if sub.endswith(".py"):
            h.update(f"{sub}\0".encode())
            h.update(root.joinpath(sub).read_bytes())
            continue
        folder = root.joinpath(sub) if sub else root
        for f in sorted((p for p in folder.iterdir() if p.name.endswith(".py")), key=str):
            h.update(f"{sub}/{f.name}\0".encode())
            h.update(f.read_bytes())


@functools.cache
def code_fingerprint() -> str:
    """SHA-256 (16 hex digits) of the source of the modules that decide a run's outcome."""
    root = resources.files("sharedtable")
    h = hashlib.sha256()
    hash_sources(h, RESULT_CODE)
    for sub in RESULT_DATA:
        folder = root.joinpath(sub)
        for f in (
            sorted((p for p in folder.iterdir() if p.is_file()), key=str) if folder.is_dir() else []
        ):
            h.update(f"{sub}/{f.name}\0".encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


def file_digests(options: dict) -> dict[str, str]:
    """SHA-256 (16 hex digits) of every existing file named by an option ending in ``_path``
    (the convention for the files a policy reads, e.g. a learned model): part of a run's
    identity, so a retrained model at the same path is not mistaken for the old one."""
    from pathlib import Path

    out = {}
    for key, value in sorted(options.items()):
        if key.endswith("_path") and isinstance(value, str) and Path(value).is_file():
            out[key] = hashlib.sha256(Path(value).read_bytes()).hexdigest()[:16]
    return out


def digest(obj: Any, n: int = 16) -> str:
    """A stable hash (``n`` hex digits) of a JSON-serialisable object."""
    blob = json.dumps(obj, sort_keys=True, separators=(",", ":"), default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:n]


def version_stamp() -> dict[str, str]:
    """The package version and code fingerprint, as stored with every result."""
    return {"version": __version__, "code": code_fingerprint()}
