"""Every command, every option, malformed values and paths: one ``error:`` line, never a
traceback, never a changed file (issue 11).

A property-based test: hypothesis draws a command, one of its options and a malformed value
(from curated lists of what users get wrong, and from random text), runs the CLI in-process and
asserts: exit status 2 (bad input; 70 would be an internal error, 0 a missed check), stderr a
single line starting with ``error:`` of at most 1,100 characters (an echoed value is cut), no
``Traceback``, and no existing file or folder changed.

Issue 24 added the edges: special files as inputs (a FIFO, a link to ``/dev/zero``: refused,
never read) and as outputs with ``--force`` (a FIFO, a link to ``/dev/null`` or to
``/proc/self/fd/1``, a device node: refused, never replaced), TOML nested 5,000 levels deep,
a file over the input size limit, a 500,000-character field, a negative ``link_radius_m``;
and an image (``calibrate``, ``perceive``) that is a FIFO, a link to ``/dev/zero`` or over the
image size limit, refused by name for what it is.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import stat
import warnings
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sharedtable.cli import run
from sharedtable.policies import HUMAN_POLICIES, ROBOT_POLICIES
from sharedtable.sim.planning import PLANNERS

# Placeholders, replaced by paths in the sandbox folder.
EXISTING, FOLDER, MISSING, IN_FILE_PARENT, MISSING_PARENT = (
    "@existing.txt",
    "@folder",
    "@missing.toml",
    "@existing.txt/x.json",
    "@nope/x.json",
)
CORRUPT_TOML, BAD_LAYOUTS_DIR = "@corrupt.toml", "@layouts/"
BAD_LAYOUT_FILES = [f"{BAD_LAYOUTS_DIR}{n}.toml" for n in range(8)]  # BAD_LAYOUT_EDITS
# Edits of the fig2 layout file (old text -> new text) that make it invalid.
BAD_LAYOUT_EDITS = [
    ("cell_size_m = 0.06", "cell_size_m = 0.5"),  # cells the arms cannot reach
    ("cell_size_m = 0.06", "cell_size_m = inf"),
    ("link1_m = 0.37", "link1_m = 1e300"),
    ("link_radius_m = 0.035", "link_radius_m = 0.035\nslot_columns = [1, 1]"),
    ("rows = 7", "rows = 0"),
    ('at = "E6"', 'at = "C6"'),  # two blocks on one cell
    ('at = "E6"', 'at = "Z99"'),  # off the grid
    ('name = "fig2"', "name = 5"),
    ("link_radius_m = 0.035", "link_radius_m = -0.035"),
    ('at = "E6"', 'at = "' + "Z" * 500_000 + '"'),  # echoed: cut to 200 characters
]
# Special files (issue 24): inputs that must not be read, outputs that must not be replaced.
FIFO_IN, ZERO_IN, DEEP_TOML, HUGE_TOML = (
    "@special/fifo.toml",
    "@special/zero.toml",
    "@deep.toml",
    "@huge.toml",
)
SPECIAL_IN = [FIFO_IN, ZERO_IN, DEEP_TOML, HUGE_TOML]
# Images that are not regular files, or too large: refused by the input rules, never read.
FIFO_IMAGE, ZERO_IMAGE, HUGE_IMAGE = "@special/fifo.png", "@special/zero.png", "@huge/big.png"
SPECIAL_IMAGES = {
    FIFO_IMAGE: "is a FIFO (named pipe); give a regular file",
    ZERO_IMAGE: "is a character device; give a regular file",
    HUGE_IMAGE: "is too large (67,108,865 bytes; at most 67,108,864 are read)",
}
SPECIAL_KINDS = ("fifo", "null", "stdout", "node")  # node: a device node (made as root only)


def special_outs(suffix: str) -> list[str]:
    """Output paths that are special files, each with ``suffix``."""
    return [f"@special/{kind}{suffix}" for kind in SPECIAL_KINDS]


NEG_OR_TEXT_INT = ["-1", "-100", "x", "1.5", "", "nan"]
BAD_FLOATS = ["nan", "inf", "-inf", "-1", "0", "x", "1e300", ""]
BAD_NAMES = ["nope", "", "closest!", "TASK-ORIENTED", " supportive"]
BAD_LAYOUTS = ["nope", "random:0:1", "random:x", "random:1", "random:1:-2", "random:3:1",
               MISSING, FOLDER, CORRUPT_TOML, EXISTING, *BAD_LAYOUT_FILES, *SPECIAL_IN,
               "x" * 100_000]  # fmt: skip
BAD_SETS = ["x", "foo=1", "=", "control_step_s=0", "control_step_s=nan", "control_step_s=1e-300",
            "max_episode_s=inf", "stop_distance_m=-1", "stop_distance_m=0.5",
            "robot_joint_speed_rad_s=abc", "exact_grid=1.5", "human_motion=teleport"]  # fmt: skip
BAD_SAFETY_SETS = ["x", "=", "bogus=1", "reaction_time_s=0", "reaction_time_s=0.001",
                   "reaction_time_s=nan", "human_speed_m_s=-1",
                   "human_uncertainty_m=x"]  # fmt: skip
BAD_HUMAN_SETS = ["x", "foo=1", "=", "temperature_m=-1", "temperature_m=nan", "speed_cv=2",
                  "reaction_mean_s=inf", "elbow_in_front=maybe", "speed_cv=abc"]  # fmt: skip
IN_FILES = [MISSING, FOLDER, CORRUPT_TOML, EXISTING, "@nul\x00name", *SPECIAL_IN]
OUT_FILES = [EXISTING, FOLDER, IN_FILE_PARENT, MISSING_PARENT]
OUT_DIRS = [EXISTING, IN_FILE_PARENT, "@nope/deeper/folder"]

# command -> (valid argv, {option or "#k" for the k-th positional: malformed values})
COMMANDS: dict[str, tuple[list[str], dict[str, list[str]]]] = {
    "show": (["show", "fig2"], {"#1": BAD_LAYOUTS}),
    "plan": (["plan", "fig2"], {"#1": BAD_LAYOUTS}),
    "play": (
        ["play", "fig2"],
        {
            "#1": BAD_LAYOUTS,
            "--seed": NEG_OR_TEXT_INT,
            "--robot": BAD_NAMES,
            "--human": BAD_NAMES,
            "--max-turns": ["0", "-3", "x", "1000000000"],
        },
    ),  # fmt: skip
    "simulate": (
        ["simulate", "fig2", "--safety", "ssm"],
        {
            "#1": BAD_LAYOUTS,
            "--seed": NEG_OR_TEXT_INT,
            "--robot": BAD_NAMES,
            "--human": BAD_NAMES,
            "--planner": BAD_NAMES,
            "--engine": [*BAD_NAMES, "live"],
            "--safety": BAD_NAMES,
            "--safety-set": BAD_SAFETY_SETS,
            "--set": BAD_SETS,
            "--human-set": BAD_HUMAN_SETS,
            "--config": [*IN_FILES, "nope"],
            "--log": OUT_FILES,
            "--steps": OUT_FILES,
        },
    ),  # fmt: skip
    "render": (
        ["render", "fig2", "-o", "@new.gif"],
        {
            "#1": BAD_LAYOUTS,
            "-o": [*OUT_FILES, "@new.avi", "@noext"],
            "--fps": BAD_FLOATS,
            "--speed": BAD_FLOATS,
            "--stride": NEG_OR_TEXT_INT,
            "--seed": NEG_OR_TEXT_INT,
            "--set": BAD_SETS,
            "--human-set": BAD_HUMAN_SETS,
            "--config": [*IN_FILES, "nope"],
            "--robot": BAD_NAMES,
            "--engine": [*BAD_NAMES, "symbolic", "live"],
            "--safety": BAD_NAMES,
        },
    ),  # fmt: skip
    "reproduce": (
        ["reproduce", "--no-plots", "--no-animations", "-o", "@rep"],
        {
            "--runs": ["0", "-1", "x", "100000000"],
            "--jobs": ["-1", "x"],
            "--planner": BAD_NAMES,
            "--engine": [*BAD_NAMES, "live"],
            "--safety": BAD_NAMES,
            "--experiment": [*IN_FILES, "nope"],
            "--layouts": [v for v in BAD_LAYOUTS if v != "random:3:1"],
            "--human": BAD_NAMES,
            "--set": BAD_SETS,
            "--human-set": BAD_HUMAN_SETS,
            "--config": [*IN_FILES, "nope"],
            "-o": OUT_DIRS,
        },
    ),  # fmt: skip
    "fit": (
        ["fit", "-o", "@new.toml"],
        {
            "--rows": ["nope", "", "hard"],
            "--trials": ["0", "-1", "x"],
            "--runs": ["1", "x"],
            "--jobs": ["0", "x"],
            "-o": [*OUT_FILES, "@new.json"],
            "--config": [*IN_FILES, "nope"],
        },
    ),  # fmt: skip
    "calibrate": (
        ["calibrate", "@img.png"],
        {
            "#1": [*IN_FILES, *SPECIAL_IMAGES],
            "-o": OUT_FILES,
            "--max-error": BAD_FLOATS,
            "--square": BAD_FLOATS,
            "--pattern": ["1x1", "x"],
            "--layout": BAD_LAYOUTS,
        },
    ),  # fmt: skip
    "perceive": (
        ["perceive", "@img.png", "--calib", "@good_calib.json"],
        {
            "#1": [*IN_FILES, *SPECIAL_IMAGES],
            "--calib": IN_FILES,
            "-o": [*OUT_FILES, "@noext"],
            "--max-frames": ["0", "-1", "x"],
            "--fps": BAD_FLOATS,
        },
    ),  # fmt: skip
    "perception-demo": (
        ["perception-demo", "-o", "@demo"],
        {"--seed": NEG_OR_TEXT_INT, "--layout": BAD_LAYOUTS, "-o": OUT_DIRS},
    ),
    "analyze": (
        ["analyze", "@trials.csv"],
        {
            "#1": [*IN_FILES, "@empty.csv"],
            "--seed": NEG_OR_TEXT_INT,
            "--bootstrap": ["0", "-1", "x"],
            "--alpha": BAD_FLOATS,
            "-o": OUT_DIRS,
        },
    ),  # fmt: skip
    "study example": (
        ["study", "example", "-o", "@new.csv"],
        {
            "--participants": ["0", "-1", "x", "1000000000"],
            "--seed": NEG_OR_TEXT_INT,
            "--excluded": ["-1", "x", "1000"],
            "-o": [*OUT_FILES, "@new.txt"],
        },
    ),  # fmt: skip
    "study form": (["study", "form", "-o", "@form.md"], {"-o": OUT_FILES}),
    "study export": (
        ["study", "export", "-o", "@new.csv"],
        {"--db": [EXISTING, MISSING, FOLDER, FIFO_IN, ZERO_IN, CORRUPT_TOML]},  # a text file...
    ),
    "robot reach": (["robot", "reach"], {"--layout": BAD_LAYOUTS, "--placement": IN_FILES}),
    "robot trial": (
        ["robot", "trial", "--layout", "fig2"],
        {
            "--seed": NEG_OR_TEXT_INT,
            "--joint-speed": BAD_FLOATS,
            "--hover": BAD_FLOATS,
            "--robot": BAD_NAMES,
            "--human": BAD_NAMES,
            "--layout": BAD_LAYOUTS,
            "--placement": IN_FILES,
        },
    ),  # fmt: skip
    "robot calibrate": (
        ["robot", "calibrate", "@points.json"],
        {"#1": IN_FILES, "-o": OUT_FILES, "--max-residual": BAD_FLOATS},
    ),  # fmt: skip
    # --force never replaces (or writes into) a special file (issue 24)
    "simulate --force": (
        ["simulate", "fig2", "--force"],
        {"--log": special_outs(".jsonl"), "--steps": special_outs(".jsonl")},
    ),
    "render --force": (
        ["render", "fig2", "-o", "@new.png", "--force"],
        {"-o": special_outs(".png")},
    ),
    "study example --force": (
        ["study", "example", "-o", "@new.csv", "--force"],
        {"-o": special_outs(".csv")},
    ),
    "study form --force": (
        ["study", "form", "-o", "@f.md", "--force"],
        {"-o": special_outs(".md")},
    ),
    "robot calibrate --force": (
        ["robot", "calibrate", "@points.json", "--force"],
        {"-o": special_outs(".json")},
    ),
}

CASES = [
    (name, option, value)
    for name, (_, options) in COMMANDS.items()
    for option, values in options.items()
    for value in values
]
REGISTERED = set(ROBOT_POLICIES) | set(HUMAN_POLICIES) | set(PLANNERS)


@pytest.fixture(scope="module")
def sandbox(tmp_path_factory, layouts) -> Path:
    """A folder with the files the cases refer to (existing, corrupt, bad layouts...)."""
    from sharedtable.layout import layout_to_toml

    root = tmp_path_factory.mktemp("fuzz")
    (root / "existing.txt").write_text("keep me")
    (root / "folder").mkdir()
    (root / "corrupt.toml").write_bytes(b"\x00\xff [[[ not toml")
    (root / "empty.csv").write_text("")
    (root / "img.png").write_bytes(b"\x89PNG\r\n\x1a\n not really")
    (root / "calib.json").write_text("{}")
    (root / "points.json").write_text('{"points": []}')
    (root / "trials.csv").write_text("participant,robot\n1,task-oriented\n")
    (root / "layouts").mkdir()
    fig2 = layout_to_toml(layouts["fig2"])
    for k, (old, new) in enumerate(BAD_LAYOUT_EDITS):
        assert old in fig2
        (root / "layouts" / f"{k}.toml").write_text(fig2.replace(old, new, 1))
    (root / "deep.toml").write_text("x = " + "[" * 5000 + "]" * 5000 + "\n")
    (root / "huge.toml").write_text(fig2 + "# " + "x" * (1 << 20) + "\n")  # over the limit
    _good_calibration(root / "good_calib.json")
    (root / "huge").mkdir()
    with open(root / "huge" / "big.png", "wb") as f:  # sparse: one byte over the image limit
        f.truncate((64 << 20) + 1)
    special = root / "special"
    special.mkdir()
    os.mkfifo(special / "fifo.toml")
    (special / "zero.toml").symlink_to("/dev/zero")
    (special / "zero.png").symlink_to("/dev/zero")
    for suffix in (".jsonl", ".png", ".csv", ".md", ".json"):
        os.mkfifo(special / f"fifo{suffix}")
        (special / f"null{suffix}").symlink_to("/dev/null")
        (special / f"stdout{suffix}").symlink_to("/proc/self/fd/1")
        try:  # a character device node like /dev/null, inside the sandbox
            os.mknod(special / f"node{suffix}", 0o666 | stat.S_IFCHR, os.makedev(1, 3))
        except PermissionError:  # not root: a link to /dev/null stands in
            (special / f"node{suffix}").symlink_to("/dev/null")
    return root


def _good_calibration(path: Path) -> None:
    """A valid calibration of the hard layout's grid (so ``perceive`` reaches its image)."""
    import numpy as np

    from sharedtable.layout import load_layout
    from sharedtable.perception.calibration import calibrate
    from sharedtable.perception.synthetic import CameraPose, render_empty

    g = load_layout("hard").geometry
    calibrate(render_empty(CameraPose(), g, np.random.default_rng(0))[0], g).save(path)


def _resolve(arg: str, root: Path) -> str:
    return str(root / arg[1:]) if arg.startswith("@") else arg


def _argv(name: str, option: str, value: str, root: Path) -> list[str]:
    base, _ = COMMANDS[name]
    argv = [_resolve(a, root) for a in base]
    value = _resolve(value, root)
    if option.startswith("#"):
        k = int(option[1:]) + len(name.split()) - 1
        return [*argv[:k], value, *argv[k + 1 :]]
    if option in argv:
        i = argv.index(option)
        return [*argv[: i + 1], value, *argv[i + 2 :]]
    return [*argv, option, value]


_DIGESTS: dict[tuple, bytes] = {}
"""The SHA-256 of a large file by its path and stat (inode, size, mtime, ctime): an unchanged
large file is not read again (hashing the sandbox's 64 MiB image twice took 0.3 s a case).
Files under 1 MiB (every file a command could write) are hashed at every snapshot."""


def _file_digest(p: Path, st: os.stat_result) -> bytes:
    if st.st_size < 1 << 20:
        return hashlib.sha256(p.read_bytes()).digest()
    key = (str(p), st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns)
    if key not in _DIGESTS:
        _DIGESTS[key] = hashlib.sha256(p.read_bytes()).digest()
    return _DIGESTS[key]


def _snapshot(root: Path) -> str:
    """A digest of every path under ``root``: its kind, a link's target, a file's bytes."""
    h = hashlib.sha256()
    for p in sorted(root.rglob("*")):
        st = p.lstat()
        h.update(f"{p.relative_to(root)} {stat.S_IFMT(st.st_mode)}".encode())
        if stat.S_ISLNK(st.st_mode):
            h.update(os.readlink(p).encode())
        elif stat.S_ISREG(st.st_mode):
            h.update(_file_digest(p, st))
    return h.hexdigest()


def _check(argv: list[str], root: Path) -> None:
    before = _snapshot(root)
    err = io.StringIO()
    with (
        contextlib.redirect_stderr(err),
        contextlib.redirect_stdout(io.StringIO()),
        warnings.catch_warnings(record=True) as warned,
    ):
        warnings.simplefilter("always")
        code = run(argv)
    text = err.getvalue()
    assert code == 2, (argv, code, text[:300])
    # a warning would reach the user's terminal beside the error (pytest captures it here)
    assert not warned, (argv, [str(w.message) for w in warned])
    assert text.startswith("error:") and len(text.strip().splitlines()) == 1, (argv, text[:300])
    assert len(text) <= 1100, text[:300]  # an echoed value is cut
    assert "Traceback" not in text
    assert _snapshot(root) == before, f"{argv} changed the sandbox"


def test_the_cases_cover_every_command_and_option():
    assert len(CASES) > 400
    commands = {c.split()[0] for c in COMMANDS}
    assert commands >= {"show", "plan", "play", "simulate", "render", "reproduce", "calibrate",
                        "perceive", "perception-demo", "analyze", "study", "robot"}  # fmt: skip


@pytest.mark.parametrize("name, option, value", CASES, ids=lambda v: repr(v)[:30])
def test_every_curated_bad_input_is_one_error_line(sandbox, name, option, value):
    _check(_argv(name, option, value, sandbox), sandbox)


IMAGE_COMMANDS = {
    "calibrate": ["calibrate", "{}"],
    "perceive": ["perceive", "{}", "--calib", "@good_calib.json"],
    "perceive image:": ["perceive", "image:{}", "--calib", "@good_calib.json"],
    "perceive video:": ["perceive", "video:{}", "--calib", "@good_calib.json"],
}


@pytest.mark.parametrize("image, says", SPECIAL_IMAGES.items(), ids=list(SPECIAL_IMAGES))
@pytest.mark.parametrize("command", IMAGE_COMMANDS, ids=list(IMAGE_COMMANDS))
def test_an_image_that_is_not_a_regular_file_is_refused_unread(sandbox, command, image, says):
    """A FIFO or a link to /dev/zero as IMAGE is named for what it is, not "not found", and
    is never opened for reading (a FIFO would block, /dev/zero never ends); an image over the
    size limit is refused before it is read. A video is opened by OpenCV by name: the kind is
    checked (its size is not limited: a stream is read frame by frame)."""
    if command == "perceive video:" and image == HUGE_IMAGE:
        return
    argv = [_resolve(a, sandbox).format(_resolve(image, sandbox)) for a in IMAGE_COMMANDS[command]]
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = run(argv)
    assert code == 2
    assert err.getvalue().strip().endswith(says), err.getvalue()
    assert "not found" not in err.getvalue()
    _check(argv, sandbox)


names = st.text(st.characters(blacklist_categories=("Cs",)), min_size=1, max_size=12).filter(
    lambda s: s not in REGISTERED and not s.startswith("-") and s.strip() == s and s
)


@settings(max_examples=150, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    case=st.sampled_from(
        [(n, o) for n, (_, opts) in COMMANDS.items() for o in opts if o in ("--robot", "--human")]
        + [(n, "#1") for n in ("show", "plan", "simulate")]
    ),
    text=names,
)
def test_random_names_are_one_error_line(sandbox, case, text):
    name, option = case
    if option == "#1" and (sandbox / text).exists():
        return
    from sharedtable.layout import builtin_names

    if text in builtin_names():
        return
    _check(_argv(name, option, text, sandbox), sandbox)
