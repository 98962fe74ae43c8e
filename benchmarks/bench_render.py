"""Benchmark of the pictures: whole ``sharedtable`` commands, timed side by side in one run.

Run: ``python benchmarks/bench_render.py [--repeat 1] [--jobs 2] [--layouts fig2 hard]
[--no-render | --no-reproduce]``.
To time another checkout (e.g. the commit before a change), point ``PYTHONPATH`` at its
``src``: ``PYTHONPATH=/tmp/base/src python benchmarks/bench_render.py``; the first line printed
says which package was timed.

Each command is a fresh process (``python -c "from sharedtable.cli import main; main()" ...``),
so imports count as a user sees them. The pairs that the targets compare run alternately, each
``--repeat`` times, and the median wall time is reported:

* ``simulate LAYOUT`` vs ``render LAYOUT --out LAYOUT.gif`` (and ``.mp4``); target: render
  at most 3x simulate;
* ``reproduce --no-animations`` vs ``reproduce`` (default: with animations) on ``--jobs``
  workers into fresh folders, then both again on their now complete folders ("cached");
  target: at most 1.3x (issue 28; 1.5x before).

It prints a markdown table of times and ratios and the size of every animation written. Wall
time is what the targets are about; the CPU time (user + system, the command's processes and
their workers) is printed beside it because it depends less on what else the machine runs.

``--per-animation`` times instead each animation of the default ``reproduce`` alone: in one
fresh process per round (``--repeat`` rounds), with matplotlib imported first (as an
animation worker inherits it), each condition's episode is simulated with its step log as
the runs keep it, the garbage collector frozen (as a worker freezes what it inherits), and
each animation drawn from its log as a worker draws it (``pictures.animate_condition``); it
prints each animation's CPU time [s] (the median over the rounds; the first animation of a
layout sets up its board) and size.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ENTRY = "from sharedtable.cli import main; main()"

PER_ANIMATION = """
import gc, json, tempfile, time
from pathlib import Path

import matplotlib.backends.backend_agg, matplotlib.figure  # a worker inherits them

from sharedtable.experiments.pictures import Animations, animate_condition
from sharedtable.experiments.spec import load_experiment
from sharedtable.runs import make_episode
from sharedtable.sim.steplog import PackedSteps

exp = load_experiment("paper")
out = Path(tempfile.mkdtemp(prefix="bench_anim_"))
with Animations(exp, out, jobs=1) as anims:  # one job: nothing drawn in the background
    jobs = list(anims.todo)
logs = []  # the step logs the runs keep, made first
for c, seed, *_ in jobs:
    engine, _ = make_episode(c.load_layout(), seed=seed, log_steps=True, **c.episode_options())
    logs.append(PackedSteps.pack(engine.steps))
del engine
gc.collect()
gc.freeze()  # as an animation worker freezes what it inherits
rows = []
for (c, seed, path, opts, *_), steps in zip(jobs, logs):
    t0 = time.process_time()
    animate_condition(c, seed, path, opts, steps=steps)
    rows.append([path.name, time.process_time() - t0, path.stat().st_size])
print(json.dumps(rows))
"""


def _children_cpu_s() -> float:
    u = resource.getrusage(resource.RUSAGE_CHILDREN)
    return u.ru_utime + u.ru_stime


def sharedtable(args: list[str]) -> tuple[float, float, int, str]:
    """Run ``sharedtable ARGS`` in a fresh process; returns (wall [s], CPU [s], exit code,
    stderr)."""
    c0, t0 = _children_cpu_s(), time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", ENTRY, *args], capture_output=True, text=True, check=False
    )
    return time.perf_counter() - t0, _children_cpu_s() - c0, proc.returncode, proc.stderr


def timed(label: str, args: list[str], results: dict, cpu: dict) -> None:
    wall, cpu_s, code, err = sharedtable(args)
    results.setdefault(label, [])
    cpu.setdefault(label, [])
    if code != 0:
        last = err.strip().splitlines()[-1] if err.strip() else ""
        print(f"  {label}: exit {code} ({last})", file=sys.stderr)
        return
    results[label].append(wall)
    cpu[label].append(cpu_s)
    print(f"  {label}: {wall:.2f} s wall, {cpu_s:.2f} s CPU", file=sys.stderr)


def median(xs: list[float]) -> float:
    return statistics.median(xs) if xs else float("nan")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=1, help="times each command runs")
    ap.add_argument("--jobs", type=int, default=2, help="reproduce worker processes")
    ap.add_argument("--layouts", nargs="+", default=["fig2", "hard"], help="render layouts")
    ap.add_argument("--no-reproduce", action="store_true", help="time render/simulate only")
    ap.add_argument("--no-render", action="store_true", help="time the reproduce pair only")
    ap.add_argument(
        "--per-animation", action="store_true", help="time reproduce's animations one by one"
    )
    args = ap.parse_args()

    import sharedtable

    print(f"package: {Path(sharedtable.__file__).parent} ({sharedtable.__version__})")
    print(f"machine: {os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}; jobs {args.jobs}")
    if args.per_animation:
        per_animation(args.repeat)
        return
    tmp = Path(tempfile.mkdtemp(prefix="bench_render_"))
    results: dict[str, list[float]] = {}
    cpu: dict[str, list[float]] = {}
    sizes: dict[str, int] = {}
    pairs: list[tuple[str, str, float]] = []
    try:
        for rep in range(args.repeat):
            print(f"repeat {rep + 1}/{args.repeat}", file=sys.stderr)
            for lay in [] if args.no_render else args.layouts:
                timed(f"simulate {lay}", ["simulate", lay], results, cpu)
                for suffix in ("gif", "mp4"):
                    out = tmp / f"{lay}.{suffix}"
                    timed(
                        f"render {lay} --out {lay}.{suffix}",
                        ["render", lay, "--out", str(out), "--force"],
                        results,
                        cpu,
                    )
                    if out.exists():
                        sizes[out.name] = out.stat().st_size
            if args.no_reproduce:
                continue
            folders = {k: tmp / f"rep{rep}_{k}" for k in ("plain", "anim")}
            common = ["reproduce", "--jobs", str(args.jobs)]
            for phase in ("fresh", "cached"):
                timed(
                    f"reproduce --no-animations ({phase})",
                    [*common, "--no-animations", "--out", str(folders["plain"])],
                    results,
                    cpu,
                )
                timed(
                    f"reproduce ({phase})", [*common, "--out", str(folders["anim"])], results, cpu
                )
            for gif in sorted(folders["anim"].glob("episode_*.gif")):
                sizes[gif.name] = gif.stat().st_size
        for lay in [] if args.no_render else args.layouts:
            for suffix in ("gif", "mp4"):
                pairs.append((f"render {lay} --out {lay}.{suffix}", f"simulate {lay}", 3.0))
        if not args.no_reproduce:
            for phase in ("fresh", "cached"):
                pairs.append((f"reproduce ({phase})", f"reproduce --no-animations ({phase})", 1.3))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    print("\n| command | median wall [s] | median CPU [s] | runs |")
    print("| --- | ---: | ---: | ---: |")
    for label, xs in results.items():
        print(
            f"| `sharedtable {label}` | {median(xs):.2f} | {median(cpu[label]):.2f} | {len(xs)} |"
        )
    print("\n| ratio | wall | CPU | target (wall) |")
    print("| --- | ---: | ---: | ---: |")
    for num, den, target in pairs:
        r = median(results.get(num, [])) / median(results.get(den, []))
        rc = median(cpu.get(num, [])) / median(cpu.get(den, []))
        verdict = "ok" if r <= target else ("n/a" if r != r else "over")
        print(f"| {num} / {den} | {r:.2f} | {rc:.2f} | <= {target:g} ({verdict}) |")
    if sizes:
        print("\n| file | size [KB] |")
        print("| --- | ---: |")
        for name, size in sorted(sizes.items()):
            print(f"| {name} | {size / 1024:.0f} |")


def per_animation(repeat: int) -> None:
    """Print each default ``reproduce`` animation's CPU time and size (``--per-animation``)."""
    import json

    cpu: dict[str, list[float]] = {}
    sizes: dict[str, int] = {}
    for rep in range(repeat):
        proc = subprocess.run(
            [sys.executable, "-c", PER_ANIMATION], capture_output=True, text=True, check=True
        )
        for name, cpu_s, size in json.loads(proc.stdout.strip().splitlines()[-1]):
            cpu.setdefault(name, []).append(cpu_s)
            sizes[name] = size
        print(f"  round {rep + 1}/{repeat} done", file=sys.stderr)
    print("\n| animation | CPU [s] (median) | all rounds [s] | size [KB] |")
    print("| --- | ---: | --- | ---: |")
    for name, xs in cpu.items():
        runs = ", ".join(f"{x:.3f}" for x in xs)
        print(f"| {name} | {median(xs):.3f} | {runs} | {sizes[name] / 1024:.0f} |")
    total = sum(median(xs) for xs in cpu.values())
    print(f"| all {len(cpu)} | {total:.3f} | | |")


if __name__ == "__main__":
    main()
