"""Benchmark of the main job: ``reproduce --runs N`` with the exact planner, 1 vs 2 jobs.

Run: ``python benchmarks/bench_reproduce.py [--runs 100]``. Each measurement runs the paper's
experiment from scratch into a temporary folder (simulation, results file and summary; no
pictures), side by side in one process after an untimed warm-up (4 runs), and prints the wall
time, runs per second and the speed-up from 1 to 2 jobs. With at least
``kernels.MIN_RUNS_PER_PROCESS`` runs per worker, each measurement pays for compiling the
kernels in its own processes (2 jobs are measured first, so their forked workers do not
inherit the kernels that 1 job compiles in this process).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from sharedtable.experiments.runner import run_experiment
from sharedtable.experiments.spec import load_experiment
from sharedtable.experiments.summary import summarize


def measure(runs: int, jobs: int) -> tuple[float, int]:
    exp = load_experiment("paper").with_overrides(runs=runs, planner="exact")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        report = run_experiment(exp, Path(tmp), jobs=jobs, progress=False)
        summarize(report.results, exp.paper_values())
        return time.perf_counter() - t0, report.executed


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=100, help="runs per condition")
    args = ap.parse_args()
    measure(1, 1)  # warm-up, not timed: imports and first calls, which 2 workers inherit
    walls, counts = {}, {}
    for jobs in (2, 1):  # 2 first: its workers, forked, would inherit numba loaded by 1 job
        walls[jobs], counts[jobs] = measure(args.runs, jobs)
    for jobs in (1, 2):
        n, wall = counts[jobs], walls[jobs]
        print(f"jobs={jobs}: {n} runs in {wall:6.1f} s  ({n / wall:5.1f} runs/s)")
    print(f"speed-up 1 -> 2 jobs: {walls[1] / walls[2]:.2f}x")


if __name__ == "__main__":
    main()
