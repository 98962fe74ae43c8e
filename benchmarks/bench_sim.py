"""Simulator benchmarks: planners side by side on the simulator's own queries, and episodes.

Run: ``python benchmarks/bench_sim.py [--seeds 3] [--episodes 10]``.

1. Records every planning query of seeded ``hard`` episodes (both robot policies, exact
   planner), then replays the same fixed set through every backend in one run: median planning
   time and path cost, over all queries and over those that need a search (the straight
   joint-space line is not free), and the ratios exact vs RRT*.
2. The same on a seeded set of solvable blocked queries (robot reaching around the human arm,
   from ``tests/sim/test_planning.py``), where every backend really searches.
3. Median wall time of a whole ``hard``/supportive episode per planner.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from sharedtable.conflicts import ConflictModel
from sharedtable.kernel import run_episode
from sharedtable.layout import load_layout
from sharedtable.policies import make_human_policy, make_robot_policy
from sharedtable.sim.config import SimConfig
from sharedtable.sim.planning import PLANNERS, make_planner
from sharedtable.sim.world import World


def record_queries(lay, cfg, seeds: int) -> list:
    """Every (start, goal, checker) the simulator asked its planner, in seeded episodes."""
    model = ConflictModel.for_layout(lay)
    queries = []
    for robot in ("task-oriented", "supportive"):
        for seed in range(seeds):
            world = World(lay, cfg, planner="exact", seed=seed)
            inner = world.planner.plan

            def spy(start, goal, checker, rng, inner=inner):
                queries.append((np.array(start), np.array(goal), checker))
                return inner(start, goal, checker, rng)

            world.planner.plan = spy
            run_episode(
                world,
                make_robot_policy(robot, model),
                make_human_policy("closest", model),
                np.random.default_rng(seed),
            )
    return queries


def replay(queries: list, cfg) -> dict[str, np.ndarray]:
    """Per backend: (planning time [s], path cost [rad]) of every query, same seeds."""
    out = {}
    for name in PLANNERS:
        planner = make_planner(name, cfg)
        rows = []
        for k, (start, goal, chk) in enumerate(queries):
            t0 = time.perf_counter()
            r = planner.plan(start, goal, chk, np.random.default_rng(k))
            rows.append((time.perf_counter() - t0, r.cost))
        out[name] = np.array(rows)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--blocked", type=int, default=20)
    args = ap.parse_args()
    lay = load_layout("hard")
    cfg = SimConfig()
    qs = record_queries(lay, cfg, args.seeds)
    step = cfg.collision_step_rad
    search = np.array([chk.valid(*g) and not chk.segment_valid(s, g, step) for s, g, chk in qs])
    goal_blocked = np.array([not chk.valid(*g) for s, g, chk in qs])
    print(
        f"{len(qs)} planning queries recorded from {2 * args.seeds} seeded hard episodes: "
        f"{int(search.sum())} need a search (straight line blocked), {int(goal_blocked.sum())} "
        "have their goal blocked (every backend answers at once), the rest are free"
    )
    res = replay(qs, cfg)
    mask = search
    print(
        f"{'planner':16s} {'all: ms':>9s} {'cost':>7s} {'search: ms':>12s} {'cost':>7s} "
        f"{'failed':>7s}"
    )
    for name, a in res.items():
        fin = np.isfinite(a[:, 1])
        bl = a[mask & fin]
        print(
            f"{name:16s} {1e3 * np.median(a[:, 0]):9.3f} {np.median(a[fin, 1]):7.3f} "
            f"{1e3 * np.median(a[mask, 0]) if mask.any() else float('nan'):12.2f} "
            f"{np.median(bl[:, 1]) if len(bl) else float('nan'):7.3f} {int((~fin).sum()):7d}"
        )
    e, r = res["exact"], res["ompl-rrtstar"]
    both = np.isfinite(e[:, 1]) & np.isfinite(r[:, 1]) & (r[:, 1] > 0)
    print(
        f"time ratio rrtstar/exact, median over all queries: "
        f"{np.median(r[:, 0]) / np.median(e[:, 0]):.0f}x; per query median: "
        f"{np.median(r[:, 0] / e[:, 0]):.0f}x"
    )
    if mask.any():
        print(
            f"time ratio on search queries (medians): "
            f"{np.median(r[mask, 0]) / np.median(e[mask, 0]):.1f}x"
        )
    print(
        f"cost ratio exact/rrtstar per query: median {np.median(e[both, 1] / r[both, 1]):.4f}, "
        f"max {np.max(e[both, 1] / r[both, 1]):.4f} ({int(both.sum())} queries solved by both)"
    )
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "sim"))
    from test_planning import queries as blocked_queries

    bq = blocked_queries(lay, args.blocked, seed=11)
    print(f"\n{len(bq)} seeded blocked queries (robot around the human's arm)")
    rows = replay(bq, cfg)
    for name in PLANNERS:
        fin = np.isfinite(rows[name][:, 1])
        print(
            f"{name:16s} median {1e3 * np.median(rows[name][:, 0]):8.2f} ms, median cost "
            f"{np.median(rows[name][fin, 1]):.3f} rad, solved {int(fin.sum())}/{len(bq)}"
        )
    e, r = rows["exact"], rows["ompl-rrtstar"]
    ok = np.isfinite(e[:, 1]) & np.isfinite(r[:, 1])
    print(
        f"time ratio rrtstar/exact (medians): {np.median(r[:, 0]) / np.median(e[:, 0]):.1f}x; "
        f"cost ratio exact/rrtstar: median {np.median(e[ok, 1] / r[ok, 1]):.3f}, "
        f"max {np.max(e[ok, 1] / r[ok, 1]):.3f}"
    )
    model = ConflictModel.for_layout(lay)
    print(f"\nepisode wall time, hard / supportive, {args.episodes} seeds")
    for name in PLANNERS:
        walls = []
        for seed in range(args.episodes):
            w = World(lay, cfg, planner=name, seed=seed)
            t0 = time.perf_counter()
            run_episode(
                w,
                make_robot_policy("supportive", model),
                make_human_policy("closest", model),
                np.random.default_rng(seed),
            )
            walls.append(time.perf_counter() - t0)
        print(f"{name:16s} median {1000 * statistics.median(walls):8.1f} ms")


if __name__ == "__main__":
    main()
