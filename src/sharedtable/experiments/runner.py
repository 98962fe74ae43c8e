"""Run an experiment's runs in parallel, resumably, with a progress bar (on stderr).

Each run is identified by a hash of everything that determines it (``Run.run_id``); rows already
in the output folder with the same id are reused, all others are run by an executor
(:mod:`sharedtable.experiments.executors`: a local process pool by default, at most one worker
per core and per run to do, workers that exit when their parent dies; or a Dask cluster).
Finished rows are saved as they come (:class:`~sharedtable.experiments.results.ResultsStore`),
and the returned table is in the experiment's run order, whatever order the workers finished in.
Every column but the wall-clock ones (:data:`WALL_CLOCK_COLUMNS`) is the same whichever
executor and however many workers ran it.
"""

from __future__ import annotations

import functools
import json
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from sharedtable import kernels
from sharedtable.errors import Interrupted, SharedTableError
from sharedtable.experiments.executors import make_executor
from sharedtable.experiments.results import ResultsStore
from sharedtable.experiments.spec import Experiment, Run

SAVE_EVERY_S = 2.0  # [s] append finished rows at most this often (and at the end)
WALL_CLOCK_COLUMNS = ("wall_time_s", "planning_time_s")  # [s] measured, not simulated
STEP_LOG_KEY = "_step_log"  # a logged run's step log in its row (not a column: not stored)


@dataclass
class RunReport:
    """What :func:`run_experiment` did."""

    results: object  # pandas DataFrame of the experiment's runs, in run order
    executed: int  # runs simulated now
    reused: int  # rows taken from the folder (same run_id)
    jobs: int  # workers used
    executor: str = "process"
    folder_rows: int = 0  # rows in the folder's table after the run (this experiment's, all seeds)
    step_logs: dict = field(default_factory=dict)  # run_id -> PackedSteps of the logged runs


def execute_run(
    run: Run, experiment: str = "", compile_kernels: bool = False, log_runs: frozenset = frozenset()
) -> dict:
    """Play one run; returns its results row: identity, the engine-neutral metrics (the
    kernel's), the engine's diagnostics, and its parameters (``engine_params`` as JSON, and one
    ``<engine>_<key>`` column each, e.g. ``sim_max_episode_s``).
    ``compile_kernels``: compile the simulator's kernels in this process first
    (:func:`sharedtable.kernels.load`; the same results, faster over many runs).
    ``log_runs``: the ids of the runs to play with a step log (the animated ones), which the
    row then carries under :data:`STEP_LOG_KEY` (:class:`~sharedtable.sim.steplog.PackedSteps`;
    the same metrics: logging executes every control step, with the same outcome)."""
    if compile_kernels:
        kernels.load()
    from sharedtable.kernel.metrics import TIMED_METRICS
    from sharedtable.runs import make_episode

    c = run.condition
    log = run.run_id in log_runs
    t0 = time.perf_counter()
    engine, episode = make_episode(
        c.load_layout(), seed=run.seed, log_steps=log, **c.episode_options()
    )
    d = episode.all_metrics()
    row = run.identity_row() | {"experiment": experiment}
    row |= {k: d[k] for k in TIMED_METRICS} | episode.diagnostics
    row |= {k: d[k] for k in ("turns", "failed", "all_placed", "human_supportive_actions")}
    row["wall_time_s"] = time.perf_counter() - t0
    params = c.config.model_dump()
    row["engine_params"] = json.dumps(params, sort_keys=True)
    row |= {f"{c.engine}_{k}": v for k, v in params.items()}
    if log:
        from sharedtable.sim.steplog import PackedSteps

        row[STEP_LOG_KEY] = PackedSteps.pack(engine.steps)
    return row


def worker_count(jobs: int, n_runs: int) -> int:
    """Workers for ``n_runs`` runs: ``jobs`` (0: all cores), at most the cores and the runs."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    cores = cores or 1
    want = cores if jobs <= 0 else jobs
    return max(1, min(want, cores, n_runs))


def run_experiment(
    exp: Experiment,
    out_dir: Path,
    jobs: int = 1,
    progress: bool = True,
    executor: str = "process",
    scheduler: str | None = None,
    on_row: Callable[[dict], None] | None = None,
    log_runs: frozenset = frozenset(),
) -> RunReport:
    """Run every run of ``exp`` whose row is not yet in ``out_dir`` (see the module docstring).

    Args:
        exp: the experiment.
        out_dir: the results folder.
        jobs: workers (0: all cores); with ``scheduler``, the cluster's workers are used.
        progress: show a progress bar on stderr.
        executor: a registered executor (``process``, ``dask``).
        scheduler: an existing cluster's scheduler address (``dask``).
        on_row: called with each finished row as it arrives (before it is saved).
        log_runs: ids of runs to play with a step log, if they are run now (the animated
            runs: :func:`sharedtable.experiments.pictures.pictured_runs`); their logs are in
            the report's ``step_logs``.

    Raises:
        SharedTableError: a results file in ``out_dir`` is corrupt, foreign or damaged; an
            agent cannot be made; a run failed (the finished rows are saved first).
        Interrupted: Ctrl-C (the finished rows are saved).
        OutputError: rows could not be saved.
    """
    store = ResultsStore(out_dir)
    exp.check_layouts()
    exp.check_requirements()  # every condition's policies, before the first run
    runs = exp.runs()
    order = {r.run_id: k for k, r in enumerate(runs)}
    with store.locked():
        existing = store.read()
        _check_one_experiment(existing, exp, out_dir)
        done = set(existing["run_id"]) & set(order)
        todo = [r for r in runs if r.run_id not in done]
        workers = worker_count(jobs, len(todo))
        runner = make_executor(executor, workers, scheduler)
        # Compiled kernels only where they pay for a process's set-up (same results either way).
        run_fn = functools.partial(
            execute_run,
            compile_kernels=len(todo) >= kernels.MIN_RUNS_PER_PROCESS * workers,
            log_runs=frozenset(log_runs),
        )
        step_logs: dict = {}
        pending: list[dict] = []
        executed = 0
        last_save = time.monotonic()

        def save() -> None:
            nonlocal pending, last_save
            store.append(pending)
            pending = []
            last_save = time.monotonic()

        try:
            with _progress(progress, len(todo)) as bar:
                task = bar.add_task(f"{exp.name}: {len(todo)} runs", total=len(todo))
                for row in runner.execute(run_fn, todo, exp.label) if todo else ():
                    if STEP_LOG_KEY in row:
                        step_logs[row["run_id"]] = row.pop(STEP_LOG_KEY)
                    pending.append(row)  # first: a failing on_row must not lose it
                    executed += 1
                    if on_row is not None:
                        on_row(row)
                    bar.advance(task)
                    if time.monotonic() - last_save > SAVE_EVERY_S:
                        save()
            save()
        except BaseException as exc:  # every way out saves the finished rows first
            try:
                save()
                store.merge()
            except SharedTableError as save_exc:
                raise type(save_exc)(
                    f"{save_exc}; {len(pending)} finished runs could not be saved, the "
                    f"{executed - len(pending)} before them are in {out_dir}"
                ) from None
            if isinstance(exc, KeyboardInterrupt):
                raise Interrupted(
                    f"interrupted: {executed} finished runs saved in {out_dir}; run again to resume"
                ) from None
            if isinstance(exc, SharedTableError):
                raise type(exc)(f"{exc} ({executed} finished runs saved in {out_dir})") from None
            raise
        store.merge()
        full = store.read()
    mine = full[full["run_id"].isin(order.keys())].copy()
    mine["_order"] = mine["run_id"].map(order)
    mine = mine.sort_values("_order").drop(columns="_order").reset_index(drop=True)
    return RunReport(mine, executed, len(done), runner.workers, executor, len(full), step_logs)


def _check_one_experiment(existing, exp: Experiment, out_dir: Path) -> None:
    """Refuse a folder that holds another experiment's rows (one folder, one experiment: its
    summary, plots and animations then always describe the rows beside them)."""
    from sharedtable.errors import shorten

    others = sorted(set(existing["experiment"].astype(str)) - {exp.label})
    if others:
        raise SharedTableError(
            f"{out_dir} holds the results of another experiment ({shorten(others[0])}, "
            f"{int((existing['experiment'] != exp.label).sum())} runs), not of "
            f"{shorten(exp.label)}: give another --out, or move that folder away"
        )


def _progress(enabled: bool, total: int):
    """A rich progress bar on stderr (stdout carries only results)."""
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    return Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        console=Console(stderr=True),
        disable=not enabled or total == 0,
        transient=False,
    )
