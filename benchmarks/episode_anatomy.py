"""Where a simulated episode's time goes, counted: its planning queries by answer (the quick
answers without a search, then the planner's), a solved query's steps, the leaps and the
retries they ran over, and the planning caches.

Run: ``python benchmarks/episode_anatomy.py [--layout hard] [--robot task-oriented]
[--human stochastic] [--seeds 32]``.

One process, kernels compiled (:func:`sharedtable.kernels.load`); a warm-up of 12 episodes
(seeds 100-105 of both robots on the layout), then the seeds 0 .. N-1 with the planner's and
the world's methods wrapped by ``time.perf_counter`` counters (the wrappers' own overhead,
about 0.1-0.3 us a call, is included in the times; figures per episode, means over the
seeds). The wrappers change no result; the digest of the episodes' metrics is printed, to
compare two trees (``PYTHONPATH=<other>/src``). ``docs/simulation.md`` (issue 28) quotes it.
"""

from __future__ import annotations

import argparse
import collections
import hashlib
import time

from sharedtable import kernels
from sharedtable.layout import load_layout
from sharedtable.sim import world
from sharedtable.sim.planning import exact, quick
from sharedtable.sim.planning.cache import cache_stats
from sharedtable.sim.world import simulate_episode

STEPS = ("_grid_path", "_shortcut", "_relax", "_cut_corners", "_visible", "_segments_valid")


def _counted(owner, name: str, label, times: collections.Counter, calls: collections.Counter):
    """Wrap ``owner.name`` by a counter of its calls and their perf_counter time [s], under
    ``label``, or under ``label(result)`` when it is a function (calls counted by answer)."""
    original = getattr(owner, name)

    def wrapped(*args, **kwargs):
        t = time.perf_counter()
        out = original(*args, **kwargs)
        key = label(out) if callable(label) else label
        times[key] += time.perf_counter() - t
        calls[key] += 1
        return out

    setattr(owner, name, wrapped)


def _print_by_answer(title: str, calls: collections.Counter, times: collections.Counter, n: int):
    """One line per answer: calls, time per call [us] and time per episode [ms]."""
    print(title)
    for answer, k in calls.most_common():
        print(
            f"  {answer:14s} {k / n:6.1f} per episode  {times[answer] / k * 1e6:8.1f} us each  "
            f"{times[answer] / n * 1e3:6.2f} ms per episode"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--layout", default="hard")
    ap.add_argument("--robot", default="task-oriented")
    ap.add_argument("--human", default="stochastic")
    ap.add_argument("--seeds", type=int, default=32)
    a = ap.parse_args()
    kernels.load()
    lay = load_layout(a.layout)
    for robot in ("task-oriented", "supportive"):
        for seed in range(100, 106):
            simulate_episode(lay, robot, a.human, "exact", seed)

    times, calls = collections.Counter(), collections.Counter()
    by_status, status_time = collections.Counter(), collections.Counter()
    _counted(exact.ExactGridPlanner, "_plan", lambda res: res.status, status_time, by_status)
    quick_kinds, quick_time = collections.Counter(), collections.Counter()
    kind_names = {quick.NO_GOAL: "no goal", quick.STRAIGHT: "straight", quick.SEARCH: "search"}
    _counted(quick.QuickAnswers, "first", lambda out: kind_names[out[0]], quick_time, quick_kinds)
    _counted(exact.ExactGridPlanner, "plan", "plan (cache included)", times, calls)
    for name in STEPS:
        _counted(exact.ExactGridPlanner, name, name, times, calls)
    _counted(exact, "grid_map", "grid_map", times, calls)
    _counted(exact._GridSearch, "path", "grid search (A*)", times, calls)
    leaps = collections.Counter()
    ordinary = world.ordinary_steps

    def ordinary_counted(*args, **kwargs):
        out = ordinary(*args, **kwargs)
        leaps["ran ahead" if out is not None else "next step an event"] += 1
        leaps["steps leapt"] += 0 if out is None else out.steps
        leaps["robot retries leapt"] += 0 if out is None else out.robot_retries
        leaps["human retries leapt"] += 0 if out is None else out.human_retries
        return out

    world.ordinary_steps = ordinary_counted
    _counted(world.World, "control_step", "executed control steps", times, calls)
    _counted(world.World, "_leap", "leaps", times, calls)

    digest = hashlib.sha256()
    stats0 = cache_stats()
    t0 = time.process_time()
    for seed in range(a.seeds):
        _, ep = simulate_episode(lay, a.robot, a.human, "exact", seed)
        digest.update(repr(ep.metrics).encode())
    cpu = time.process_time() - t0
    n = a.seeds
    print(f"{a.layout}/{a.robot}, {a.human} human, seeds 0-{n - 1}, compiled {kernels.compiled()}")
    print(
        f"episode: {cpu / n * 1e3:.2f} ms of process time (wrappers included); "
        f"metrics digest {digest.hexdigest()[:12]}"
    )
    _print_by_answer(
        "quick answers by kind (QuickAnswers.first, one call per phase query):",
        quick_kinds, quick_time, n,
    )  # fmt: skip
    _print_by_answer(
        "planning queries by answer (ExactGridPlanner._plan, cache misses):",
        by_status, status_time, n,
    )  # fmt: skip
    print("calls and time per episode:")
    for label, k in calls.most_common():
        print(
            f"  {label:26s} {k / n:7.1f}  {times[label] / k * 1e6:8.1f} us each  "
            f"{times[label] / n * 1e3:6.2f} ms"
        )
    print("leaps per episode: " + ", ".join(f"{k} {v / n:.1f}" for k, v in leaps.items()))
    stats = cache_stats()
    print("planning caches (hits, misses) per episode: " + ", ".join(
        f"{name} ({(h - stats0[name][0]) / n:.1f}, {(m - stats0[name][1]) / n:.1f})"
        for name, (h, m) in stats.items()
    ))  # fmt: skip


if __name__ == "__main__":
    main()
