"""Runs per second of the experiment runner's executors with 1 and 2 workers.

Run: ``python benchmarks/bench_executors.py [--layouts random:100:1] [--runs 1]
[--robots task-oriented]``. Runs the same sweep (simulated episodes, stochastic human) with
``--executor process`` and ``--executor dask`` (a LocalCluster), each with 1 and 2 workers,
into fresh folders, and reports runs/s (wall time including the cluster's start) and whether
the tables are equal (every column but the wall-clock ones).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from sharedtable.experiments.runner import WALL_CLOCK_COLUMNS, run_experiment
from sharedtable.experiments.spec import load_experiment


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--layouts", default="random:100:1")
    ap.add_argument("--runs", type=int, default=1)
    ap.add_argument("--robots", default="task-oriented")
    args = ap.parse_args()
    spec = Path(tempfile.mkdtemp()) / "bench.toml"
    robots = ", ".join(f'"{r}"' for r in args.robots.split(","))
    spec.write_text(
        f'name = "bench"\nruns = {args.runs}\nlayouts = ["{args.layouts}"]\n'
        f'robots = [{robots}]\nhumans = ["stochastic"]\n'
    )
    exp = load_experiment(spec)
    n = len(exp.runs())
    out, tables = {}, {}
    for executor in ("process", "dask"):
        for jobs in (1, 2):
            folder = Path(tempfile.mkdtemp())
            t0 = time.perf_counter()
            rep = run_experiment(exp, folder, jobs=jobs, progress=False, executor=executor)
            wall = time.perf_counter() - t0
            out[f"{executor}-{jobs}"] = {
                "runs": n,
                "wall_s": round(wall, 1),
                "runs_per_s": round(n / wall, 2),
            }
            df = rep.results
            tables[(executor, jobs)] = df[[c for c in df.columns if c not in WALL_CLOCK_COLUMNS]]
    ref = tables[("process", 1)]
    out["same_table"] = all(t.equals(ref) for t in tables.values())
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
