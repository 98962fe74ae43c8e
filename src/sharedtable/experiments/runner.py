"""Run an experiment's runs in parallel processes, resumably, with a progress bar."""

from __future__ import annotations

import functools
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from sharedtable import __version__
from sharedtable.errors import SharedTableError
from sharedtable.experiments.results import read_results, row_key, write_results
from sharedtable.experiments.spec import Experiment, Run


@functools.lru_cache(maxsize=16)
def _layout(name: str):
    from sharedtable.layout import load_layout

    return load_layout(name)


def execute_run(run: Run, experiment: str = "") -> dict:
    """Simulate one run; returns its results row (metrics, seed, parameters, version)."""
    from sharedtable.sim.metrics import METRIC_KEYS
    from sharedtable.sim.world import simulate_episode

    c = run.condition
    t0 = time.perf_counter()
    _, met = simulate_episode(_layout(c.layout), c.robot, c.human, c.planner, run.seed, c.config)
    d = met.as_dict()
    row = {
        "experiment": experiment,
        "layout": c.layout,
        "robot": c.robot,
        "human": c.human,
        "planner": c.planner,
        "config_hash": c.config_hash,
        "seed": run.seed,
    }
    row |= {k: d[k] for k in METRIC_KEYS}
    row |= {"turns": d["turns"], "failed": d["failed"], "all_placed": d["all_placed"]}
    row["wall_time_s"] = time.perf_counter() - t0
    row["version"] = __version__
    row |= {f"sim_{k}": v for k, v in c.config.model_dump().items()}
    return row


def run_experiment(exp: Experiment, out_dir: Path, jobs: int = 1, progress: bool = True) -> tuple:
    """Run every run of ``exp`` not yet in ``out_dir/results.parquet``.

    Returns ``(results DataFrame of this experiment's runs, number of runs executed now)``.
    Rows are written as runs finish (at most every 0.5 s, atomically), so an interrupted
    experiment loses nothing finished; running it again resumes.
    """
    import pandas as pd

    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / "results.parquet"
    existing = read_results(path) if path.exists() else pd.DataFrame()
    done = {row_key(r) for _, r in existing.iterrows()} if len(existing) else set()
    runs = exp.runs()
    todo = [r for r in runs if r.key not in done]
    rows: list[dict] = []
    last_write = time.monotonic()

    def flush() -> None:
        if rows:
            write_results(pd.concat([existing, pd.DataFrame(rows)], ignore_index=True), path)

    bar = _progress(progress, len(todo), exp.name)
    try:
        with bar as prog:
            task = prog.add_task(f"{exp.name}: {len(todo)} runs", total=len(todo))
            for row in _execute(todo, jobs, exp.name):
                rows.append(row)
                prog.advance(task)
                if time.monotonic() - last_write > 0.5:
                    flush()
                    last_write = time.monotonic()
    except KeyboardInterrupt:
        flush()
        raise SharedTableError(
            f"interrupted: {len(rows)} finished runs saved to {path}; run again to resume"
        ) from None
    flush()
    full = read_results(path) if path.exists() else pd.DataFrame()
    keys = {r.key for r in runs}
    mine = full[[row_key(r) in keys for _, r in full.iterrows()]] if len(full) else full
    return mine.reset_index(drop=True), len(rows)


def _execute(todo: list[Run], jobs: int, name: str):
    if jobs <= 1 or len(todo) <= 1:
        for run in todo:
            yield execute_run(run, name)
        return
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        futures = [pool.submit(execute_run, run, name) for run in todo]
        try:
            for fut in as_completed(futures):
                yield fut.result()
        except KeyboardInterrupt:
            for f in futures:
                f.cancel()
            raise


def _progress(enabled: bool, total: int, name: str):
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
        disable=not enabled or total == 0,
        transient=False,
    )
