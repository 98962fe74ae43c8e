"""Issue 24, lost or wrong results: a resume keeps every finished run whatever the process id,
damaged rows are never reused, every error path saves the finished rows first."""

import contextlib
import io
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest

import sharedtable.experiments.results as results_mod
from sharedtable.cli import run
from sharedtable.errors import SharedTableError
from sharedtable.experiments.results import (
    PARTS,
    QUARANTINE,
    ResultsStore,
    create_results,
    read_results,
    write_results,
)
from sharedtable.experiments.rows import row_problem
from sharedtable.experiments.runner import run_experiment
from sharedtable.experiments.spec import load_experiment

QUICK = ["--layouts", "fig2", "--human", "closest", "--no-plots", "--no-animations"]


@pytest.fixture(scope="module")
def rows(tmp_path_factory):
    """Eight finished rows (fig2, two robots, four seeds)."""
    exp = load_experiment("paper", layouts=["fig2"], humans=["closest"], runs=4)
    return run_experiment(exp, tmp_path_factory.mktemp("rows"), progress=False).results


def _quiet(argv) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = run(argv)
    return code, err.getvalue()


# ------------------------------------------------------------------ part names, no replacing
def test_part_names_are_random_uuids():
    names = {results_mod.new_part_name() for _ in range(1000)}
    assert len(names) == 1000
    assert all(n.startswith("part-") and len(n) == len("part-.parquet") + 32 for n in names)


def test_a_part_is_created_exclusively_never_replacing_a_file(rows, tmp_path):
    path = tmp_path / "part.parquet"
    path.write_bytes(b"someone else's")
    with pytest.raises(FileExistsError):
        create_results(rows, path)
    assert path.read_bytes() == b"someone else's"
    assert [p.name for p in tmp_path.iterdir()] == ["part.parquet"]  # no temporary left


def test_a_repeating_name_source_keeps_every_part(rows, tmp_path, monkeypatch):
    monkeypatch.setattr(results_mod, "new_part_name", lambda: "part-same.parquet")
    store = ResultsStore(tmp_path)
    for k in range(3):
        store.append(rows.iloc[[k]].to_dict("records"))
    names = sorted(p.name for p in store.part_files())
    assert names == ["part-same-1.parquet", "part-same-2.parquet", "part-same.parquet"]
    assert sorted(store.read()["run_id"]) == sorted(rows["run_id"][:3])
    store.merge()
    assert store.part_files() == [] and len(read_results(store.table)) == 3


# ----------------------------------------------------------- kill -9 and resume, same "PID"
def _parts(out) -> list:
    folder = out / PARTS
    return sorted(folder.glob("*.parquet")) if folder.is_dir() else []


def _kill_once_a_part_exists(cmd, out, timeout_s=120.0) -> set[str]:
    """Start ``cmd``, kill -9 it as soon as a part file exists; the run_ids saved by then."""
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + timeout_s
    try:
        while not _parts(out):
            assert proc.poll() is None, proc.stderr.read()
            assert time.monotonic() < deadline, "no part was written"
            time.sleep(0.05)
        time.sleep(0.3)  # let the part's rename finish
    finally:
        for pid in _descendants(proc.pid) + [proc.pid]:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        proc.wait()
        proc.stderr.close()
    saved = set()
    for p in _parts(out):
        saved |= set(read_results(p)["run_id"])
    assert saved, "the killed process saved nothing"
    return saved


def _descendants(pid: int) -> list[int]:
    out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True, text=True)
    kids = [int(x) for x in out.stdout.split()]
    return [d for k in kids for d in _descendants(k)] + kids


def _cli(same_names: bool = False, paced: bool = False) -> str:
    """``python -c`` code that runs the CLI on ``sys.argv[1:]``; ``same_names``: every process
    draws the same part names; ``paced``: each run takes at least :data:`PACE_S` (the process is
    then still running when its first part appears, whatever the machine's speed)."""
    lines = ["import sys, time"]
    if same_names:
        lines += [
            "import sharedtable.experiments.results as r",
            "r.new_part_name = lambda: 'part-0001.parquet'",
        ]
    if paced:  # a module-level function of __main__: the pool's forked workers unpickle it
        lines += [
            "import sharedtable.experiments.runner as x",
            "run = x.execute_run",
            "def paced(*a, **k):",
            f"    time.sleep({PACE_S})",
            "    return run(*a, **k)",
            "x.execute_run = paced",
        ]
    lines += [
        "from sharedtable.cli import main",
        "sys.argv = ['sharedtable', *sys.argv[1:]]",
        "main()",
    ]
    return "\n".join(lines)


PACE_S = 0.05  # [s] least time per run of a process the tests kill (300 runs: >= 15 s)


def _check_resume_keeps_everything(cmd, out, saved: set[str], n_runs: int) -> None:
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    df = read_results(out / "results.parquet")
    assert len(df) == n_runs and df["run_id"].is_unique
    assert saved <= set(df["run_id"])  # every run the killed process had saved
    assert _parts(out) == []


def test_kill_9_and_resume_with_a_repeating_name_source_keeps_every_run(tmp_path):
    out = tmp_path / "out"
    args = ["reproduce", *QUICK, "--jobs", "1", "--runs", "150", "-o", str(out), "--json"]
    saved = _kill_once_a_part_exists([sys.executable, "-c", _cli(True, paced=True), *args], out)
    assert [p.name for p in _parts(out)][0] == "part-0001.parquet"
    _check_resume_keeps_everything([sys.executable, "-c", _cli(True), *args], out, saved, 300)


def _pid_namespaces() -> bool:
    if shutil.which("unshare") is None:
        return False
    probe = ["unshare", "--pid", "--fork", "--mount-proc", sys.executable, "-c", "import os"]
    return subprocess.run(probe, capture_output=True).returncode == 0


@pytest.mark.skipif(not _pid_namespaces(), reason="no PID namespaces here (needs root)")
def test_kill_9_and_resume_under_the_same_pid_keeps_every_run(tmp_path):
    """The container case of issue 24: both processes are PID 1 of their namespace."""
    out = tmp_path / "out"
    probe = ["unshare", "--pid", "--fork", "--mount-proc", sys.executable, "-c"]
    pid = subprocess.run([*probe, "import os; print(os.getpid())"], capture_output=True, text=True)
    assert pid.stdout.strip() == "1"
    args = ["reproduce", *QUICK, "--jobs", "1", "--runs", "150", "-o", str(out), "--json"]
    paced = [*probe[:4], sys.executable, "-c", _cli(paced=True), *args]
    saved = _kill_once_a_part_exists(paced, out)
    _check_resume_keeps_everything(
        [*probe[:4], sys.executable, "-c", _cli(), *args], out, saved, 300
    )


# ------------------------------------------------------------------ rows checked when read
@pytest.mark.parametrize(
    "column, value, message",
    [
        ("task_time_s", math.nan, "bad task_time_s value nan in row 1 (must be a finite time"),
        ("safety_stops", -5, "bad safety_stops value -5 in row 1 (must be a whole number >= 0)"),
        ("failed", None, "bad failed value None in row 1 (must be true or false)"),
        ("task_time_s", "slow", "bad task_time_s value '"),  # row 0 already: text, not a time
        ("human_idle_ratio", 1.5, "bad human_idle_ratio value 1.5 in row 1"),
        ("seed", 2.5, "bad seed value 2.5 in row 1"),
        ("layout", "", "bad layout value '' in row 1"),
        ("robot_time_s", math.inf, "bad robot_time_s value inf in row 1"),
    ],
)
def test_rows_are_checked_when_read(rows, tmp_path, column, value, message):
    assert row_problem(rows) is None
    kind = str if isinstance(value, str) else object  # a text column stays text in Parquet
    bad = rows.astype({column: kind})
    bad.loc[1, column] = value
    assert message in row_problem(bad)
    write_results(bad, tmp_path / "t.parquet")
    with pytest.raises(SharedTableError, match="is damaged: " + re.escape(message)):
        read_results(tmp_path / "t.parquet")


def test_a_damaged_part_is_quarantined_before_anything_is_merged(rows, tmp_path):
    """NaN times, negative stops and None in ``failed`` (one part), text in a time column
    (another): both moved to quarantine/ with one warning line each, their runs run again,
    the table never holds them."""
    out = tmp_path / "out"
    store = ResultsStore(out)
    out.mkdir()
    nan_part = rows.iloc[:3].astype({"failed": object})
    nan_part["task_time_s"] = math.nan
    nan_part["safety_stops"] = -5
    nan_part.loc[0, "failed"] = None
    write_results(nan_part, _new_part(store, "nan"))
    text_part = rows.iloc[3:5].astype({"task_time_s": str})
    text_part.loc[4, "task_time_s"] = "slow"
    write_results(text_part, _new_part(store, "text"))
    write_results(rows.iloc[5:6], _new_part(store, "good"))
    code, err = _quiet(
        ["reproduce", *QUICK, "--jobs", "1", "--runs", "4", "-o", str(out), "--json"]
    )
    assert code == 0, err
    warnings = [line for line in err.splitlines() if line.startswith("warning:")]
    assert len(warnings) == 2 and all("moved to" in w and "is damaged" in w for w in warnings)
    moved = sorted(p.name for p in (out / PARTS / QUARANTINE).iterdir())
    assert moved == ["part-nan.parquet", "part-text.parquet"]
    df = read_results(out / "results.parquet")
    assert sorted(df["run_id"]) == sorted(rows["run_id"])
    assert (df["safety_stops"] >= 0).all() and df["task_time_s"].notna().all()
    summary = (out / "summary.md").read_text()
    assert "-5.00" not in summary and "nan" not in summary


def _new_part(store, tag: str):
    store.parts.mkdir(exist_ok=True)
    return store.parts / f"part-{tag}.parquet"


def test_a_damaged_table_is_refused_with_one_line(rows, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    bad = rows.astype({"task_time_s": str})
    bad.loc[2, "task_time_s"] = "slow"
    write_results(bad, out / "results.parquet")
    before = (out / "results.parquet").read_bytes()
    code, err = _quiet(
        ["reproduce", *QUICK, "--jobs", "1", "--runs", "4", "-o", str(out), "--json"]
    )
    assert code == 2 and err.count("\n") == 1
    assert err.startswith("error: ") and "results.parquet is damaged: bad task_time_s" in err
    assert (out / "results.parquet").read_bytes() == before


# ---------------------------------------------------- every error path saves the rows first
def test_a_failing_run_keeps_the_runs_finished_before_it(tmp_path, monkeypatch):
    import sharedtable.experiments.runner as runner

    real, calls = runner.execute_run, []

    def third_fails(run, experiment="", **options):
        calls.append(run)
        if len(calls) == 3:
            raise SharedTableError("the learned robot needs the extra 'learn'")
        return real(run, experiment, **options)

    monkeypatch.setattr(runner, "execute_run", third_fails)
    exp = load_experiment("paper", layouts=["fig2"], humans=["closest"], runs=3)
    with pytest.raises(SharedTableError, match=r"needs the extra 'learn' \(2 finished runs saved"):
        run_experiment(exp, tmp_path, progress=False)
    assert len(read_results(tmp_path / "results.parquet")) == 2
    monkeypatch.undo()
    again = run_experiment(exp, tmp_path, progress=False)
    assert (again.executed, again.reused) == (4, 2)


def _default_sigint() -> None:
    """The child starts with SIGINT's default (a parent started in the background, ``cmd &``,
    ignores SIGINT, and an ignored signal stays ignored: the child would not see the Ctrl-C)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_ctrl_c_during_reproduce_exits_130_and_keeps_the_finished_runs(tmp_path, jobs):
    """SIGINT to the whole process group, as Ctrl-C sends it (with a pool, the workers get it
    too: they leave it to the parent, which used to hang in the pool's shutdown)."""
    out = tmp_path / "out"
    cmd = [sys.executable, "-c", _cli(paced=True), "reproduce", *QUICK, "--runs", "400"]
    cmd += ["--jobs", jobs, "-o", str(out), "--json"]  # paced: >= 20 s at 2 jobs
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
        preexec_fn=_default_sigint,
    )
    deadline = time.monotonic() + 120
    while not _parts(out) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    time.sleep(2.0)  # runs in flight in every worker
    os.killpg(proc.pid, signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        pytest.fail("reproduce hung after Ctrl-C")
    assert proc.returncode == 130, err
    last = err.decode().strip().splitlines()[-1]
    assert last.startswith("error: interrupted: ") and "run again to resume" in last
    n = int(last.split("interrupted: ")[1].split()[0])
    assert n > 0 and len(read_results(out / "results.parquet")) == n


# -------------------------------------------- requirements checked before the first run
def _no_learn_extra(monkeypatch):
    import sharedtable.env.learned as learned
    from sharedtable.errors import MissingExtra

    def missing(path):
        raise MissingExtra("the learned robot needs the extra 'learn'")

    monkeypatch.setattr(learned, "load_model", missing)


def test_lookahead_leaves_an_unavailable_learned_robot_out_with_a_note(tmp_path, monkeypatch):
    """The README's install (`.[all]`, no 'learn'): the built-in experiment runs without it."""
    _no_learn_extra(monkeypatch)
    out = tmp_path / "out"
    argv = ["reproduce", "--experiment", "lookahead", *QUICK[:4], "--runs", "1", "-o", str(out)]
    code, err = _quiet([*argv, "--jobs", "1", "--no-plots", "--no-animations", "--json"])
    assert code == 0, err
    assert "note: robot 'learned' left out: the learned robot needs the extra 'learn'" in err
    df = read_results(out / "results.parquet")
    assert "learned" not in set(df["robot"]) and len(df) == 8
    assert "Note: robot 'learned' left out" in (out / "summary.md").read_text()
    assert "learned" in (out / "summary.json").read_text()


def test_an_experiment_file_with_an_unavailable_robot_is_refused_before_any_run(
    tmp_path, monkeypatch
):
    _no_learn_extra(monkeypatch)
    spec = tmp_path / "mine.toml"
    spec.write_text('name = "mine"\nlayouts = ["fig2"]\nrobots = ["supportive", "learned"]\n')
    out = tmp_path / "out"
    code, err = _quiet(["reproduce", "--experiment", str(spec), "-o", str(out), "--json"])
    assert code == 2 and err.count("\n") == 1
    assert "robot 'learned': the learned robot needs the extra 'learn'" in err
    assert not (out / "results.parquet").exists() and not (out / PARTS).exists()


def test_a_bad_policy_option_is_refused_before_any_run(tmp_path):
    spec = tmp_path / "mine.toml"
    spec.write_text(
        'name = "mine"\nlayouts = ["fig2"]\nrobots = ["task-oriented", "odd"]\n'
        '[variants.odd]\npolicy = "supportive"\noptions = { target = "nearest" }\n'
    )
    code, err = _quiet(["reproduce", "--experiment", str(spec), "-o", str(tmp_path), "--json"])
    assert code == 2 and "robot 'odd'" in err and err.count("\n") == 1
    assert not (tmp_path / PARTS).exists()


def test_check_requirements_leaves_out_only_the_unavailable_robot(monkeypatch):
    _no_learn_extra(monkeypatch)
    exp = load_experiment("lookahead", layouts=["fig2"], runs=1)
    exp.check_requirements()
    assert "learned" not in exp.spec.robots and exp.spec.reference == "supportive"
    assert exp.notes == ["robot 'learned' left out: the learned robot needs the extra 'learn'"]
    assert pd.Series(exp.spec.robots).is_unique
