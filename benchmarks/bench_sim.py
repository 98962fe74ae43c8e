"""Simulator benchmarks, side by side in one run: planners on the simulator's own queries,
episodes against the symbolic game, the exact planner's path cost against a finer grid, and
whole ``reproduce`` commands at 1 and 2 jobs.

Run: ``python benchmarks/bench_sim.py [--rounds 3] [--seeds 3] [--episodes 8] [--against SRC]
[--parts planners,episodes,random,costs,reproduce] [--reproduce-runs N] [--human closest]``
(``--profile N`` prints cProfile's top entries of N hard episodes instead, with ``--human``).

Every measurement runs in fresh child processes (one per source tree and round, alternated), so
``--against SRC`` (the ``src`` of another checkout, e.g. a ``git worktree`` of an older commit)
is measured under the same machine load as this tree; figures are medians over rounds (2 cores
shared: timings are noisy, ratios side by side are what count; the OMPL backends run in the
first round only). Times are CPU times of the measuring process (``time.process_time``: other
processes' load does not inflate them), except where wall time is said. Per child:

1. Planning queries: every query the simulator asked its planner in seeded ``hard`` episodes
   (both robot policies, exact planner), replayed in order through each backend with the
   planning caches cleared first (so repeats inside the set hit, as in an episode): queries per
   second over all of them and over those needing a search (straight line blocked). Then a
   seeded set of blocked queries (robot around the human's arm, ``tests/sim/test_planning.py``).
2. Episodes: CPU (and wall) time of ``simulate_episode`` (exact planner) per condition
   (easy/hard x task-oriented/supportive) and seed, and of the symbolic game
   (:func:`sharedtable.game.play`) of the same policies and seeds (the closest-first human, or
   ``--human``); their ratio. One ``fig2``
   episode first warms the imports, and each layout's conflict model, which both use, is
   built before any timing (caches stay warm across the episodes of a child, as in a worker
   of ``reproduce``). Each child says whether its tree's kernels (:mod:`sharedtable.kernels`)
   run compiled. ``random``: one episode per layout ``random-2-0`` ..
   ``random-2-19`` and robot with the stochastic human (seed 0).
3. Path cost of the exact planner (96 cells per joint) against the same planner on a 384-cell
   grid, on the blocked queries both solve: the benchmark's set and 60 more seeded queries,
   for the default planner and (this tree) with corner cutting (``refine_rounds=2``).

4. ``reproduce``: the command ``sharedtable reproduce --runs N --no-plots --no-animations
   --jobs J --human closest`` run whole (interpreter start, imports, runner, results file and
   summary) in a fresh process per tree, round and ``J`` in (1, 2), into a temporary folder:
   wall time, runs (episodes) per wall second and the CPU time of the command and its worker
   processes (``getrusage`` of the children). A tree whose CLI has no ``--human`` option (before
   the stochastic human became the default) runs its own default, the closest-first human.

The episodes' metrics of the two trees are compared too (they should be identical).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve()
CONDITIONS = [(lay, rob) for lay in ("easy", "hard") for rob in ("task-oriented", "supportive")]
PLANNERS = ("exact", "ompl-rrtstar", "ompl-rrtconnect")
PARTS = ("planners", "episodes", "random", "costs", "reproduce")
CLI = "from sharedtable.cli import main; main()"


# ------------------------------------------------------------------ child: measurements
def _clear_planning_caches() -> None:
    try:
        from sharedtable.sim.planning.cache import clear_caches
    except ImportError:  # a source tree from before the planning caches (--against)
        return
    clear_caches()


def record_queries(seeds: int) -> list:
    """Every (start, goal, checker) the simulator asked its planner in seeded hard episodes
    (recorded at the planner class, whatever drives the world), the planner's answers without
    a search switched off (a tree that has them would otherwise ask only its searches)."""
    from sharedtable.layout import load_layout
    from sharedtable.sim.planning.exact import ExactGridPlanner
    from sharedtable.sim.world import simulate_episode

    lay = load_layout("hard")
    queries = []
    inner = ExactGridPlanner.plan

    def spy(self, start, goal, checker, rng=None):
        queries.append((np.array(start), np.array(goal), checker))
        return inner(self, start, goal, checker, rng)

    quick = getattr(ExactGridPlanner, "quick_answers", None)
    ExactGridPlanner.plan = spy
    if quick is not None:
        ExactGridPlanner.quick_answers = lambda self: None
    try:
        for robot in ("task-oriented", "supportive"):
            for seed in range(seeds):
                simulate_episode(lay, robot, "closest", "exact", seed)
    finally:
        ExactGridPlanner.plan = inner
        if quick is not None:
            ExactGridPlanner.quick_answers = quick
    return queries


def replay(queries: list, planners) -> dict:
    """Per backend: planning time [s] and path cost [rad] of every query, caches cleared."""
    from sharedtable.sim.config import SimConfig
    from sharedtable.sim.planning import make_planner

    out = {}
    for name in planners:
        planner = make_planner(name, SimConfig())
        _clear_planning_caches()
        rows = []
        for k, (start, goal, chk) in enumerate(queries):
            t0 = time.process_time()
            r = planner.plan(start, goal, chk, np.random.default_rng(k))
            rows.append((time.process_time() - t0, r.cost))
        out[name] = rows
    return out


def blocked_queries(n: int, seed: int = 11) -> list:
    from sharedtable.layout import load_layout

    sys.path.insert(0, str(HERE.parents[1] / "tests" / "sim"))
    from test_planning import queries

    return queries(load_layout("hard"), n, seed=seed)


def episodes(seeds: int, human: str = "closest") -> dict:
    """Per condition: [(sim wall [s], game wall [s], sim metrics, sim CPU [s], game CPU [s])]
    per seed (CPU: this process's time, unaffected by other processes on a shared machine)."""
    from sharedtable.conflicts import ConflictModel
    from sharedtable.game import play
    from sharedtable.layout import load_layout
    from sharedtable.policies import make_human_policy, make_robot_policy
    from sharedtable.sim.world import simulate_episode

    simulate_episode(load_layout("fig2"), "supportive", "closest", "exact", 0)  # imports
    for lay_name in dict.fromkeys(lay for lay, _ in CONDITIONS):
        # Once per layout and process, as a sweep builds it; before any timing, or the first
        # episode of a layout would pay for it while its game found it built.
        ConflictModel.for_layout(load_layout(lay_name))
    out = {}
    for lay_name, robot in CONDITIONS:
        lay = load_layout(lay_name)
        rows = []
        for seed in range(seeds):
            c0, t0 = time.process_time(), time.perf_counter()
            _, result = simulate_episode(lay, robot, human, "exact", seed)
            c1, t1 = time.process_time(), time.perf_counter()
            model = ConflictModel.for_layout(lay)
            play(
                lay.state,
                make_robot_policy(robot, model),
                make_human_policy(human, model),
                model,
                np.random.default_rng(seed),
            )
            c2, t2 = time.process_time(), time.perf_counter()
            rows.append((t1 - t0, t2 - t1, _metrics(result), c1 - c0, c2 - c1))
        out[f"{lay_name}/{robot}"] = rows
    return out


def _metrics(result) -> dict:
    """An episode's metrics without wall-clock fields (EpisodeMetrics, or an Episode holding
    them in trees with the turn kernel)."""
    d = getattr(result, "metrics", result).as_dict()
    return {k: v for k, v in d.items() if k not in ("planning_time_s", "turn_log")}


def _same(a: dict, b: dict) -> bool:
    """Whether two trees' metrics of one episode agree on every metric both trees report (a
    newer tree adds metrics, e.g. ``slowdown_time_s``, that an older one has not)."""
    shared = a.keys() & b.keys()
    return bool(shared) and all(a[k] == b[k] for k in shared)


RANDOM_LAYOUTS = [f"random-2-{k}" for k in range(20)]


def random_episodes() -> dict:
    """Per random layout and robot (stochastic human, seed 0): (CPU [s], wall [s], metrics)."""
    from sharedtable.layout import load_layout
    from sharedtable.sim.world import simulate_episode

    simulate_episode(load_layout("fig2"), "supportive", "closest", "exact", 0)  # imports
    out = {}
    for name in RANDOM_LAYOUTS:
        lay = load_layout(name)
        for robot in ("task-oriented", "supportive"):
            c0, t0 = time.process_time(), time.perf_counter()
            _, result = simulate_episode(lay, robot, "stochastic", "exact", 0)
            c1, t1 = time.process_time(), time.perf_counter()
            out[f"{name}/{robot}"] = (c1 - c0, t1 - t0, _metrics(result))
    return out


def path_costs(sets: list[tuple[int, int]], refine_rounds: int) -> dict:
    """Per query set ``(n, seed)``: (cost on 96 cells, cost on 384 cells, planning time on 96
    cells [s]) of each blocked query (cost inf: unsolved)."""
    from sharedtable.sim.planning.exact import ExactGridPlanner

    kw = {"refine_rounds": refine_rounds} if refine_rounds else {}
    coarse, fine = ExactGridPlanner(grid=96, **kw), ExactGridPlanner(grid=384)
    out = {}
    for n, seed in sets:
        rows = []
        for s, g, c in blocked_queries(n, seed):
            _clear_planning_caches()
            t0 = time.process_time()
            cost = coarse.plan(s, g, c).cost
            dt = time.process_time() - t0
            rows.append((cost, fine.plan(s, g, c).cost, dt))
        out[f"{n} seeded at {seed}"] = rows
    return out


def child(spec: dict) -> dict:
    out: dict = {"kernels": _kernels()}
    if spec.get("episodes"):
        out["episodes"] = episodes(spec["episodes"], spec.get("human", "closest"))
    if spec.get("random"):
        out["random"] = random_episodes()
    if spec.get("planners"):
        qs = record_queries(spec["seeds"])
        step = 0.02
        out["search"] = [
            bool(chk.valid(*g) and not chk.segment_valid(s, g, step)) for s, g, chk in qs
        ]
        out["queries"] = replay(qs, spec["planners"])
        if spec.get("blocked"):
            out["blocked"] = replay(blocked_queries(spec["blocked"]), spec["planners"])
    if spec.get("costs"):
        out["costs"] = {
            f"refine_rounds={r}": path_costs(spec["costs"], r) for r in spec["refine_rounds"]
        }
    return out


def _kernels() -> str:
    """Whether this tree's scalar kernels run compiled (numba) or interpreted."""
    try:
        from sharedtable import kernels
    except ImportError:
        return "none (a tree from before sharedtable.kernels)"
    return "compiled (numba)" if kernels.load() else "interpreted"


# ---------------------------------------------------------------- parent: orchestration
def run_child(src: Path, spec: dict) -> dict:
    env = dict(os.environ, PYTHONPATH=str(src))
    res = subprocess.run(
        [sys.executable, str(HERE), "--child", json.dumps(spec)],
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    if res.returncode:
        sys.exit(f"child ({src}) failed:\n{res.stderr}")
    return json.loads(res.stdout.splitlines()[-1])


def reproduce_command(src: Path, runs: int, jobs: int, out: Path) -> list[str]:
    """The whole ``reproduce`` command for a tree (``--human closest`` where it exists)."""
    cmd = [sys.executable, "-c", CLI, "reproduce", "--runs", str(runs), "--no-plots"]
    cmd += ["--no-animations", "--jobs", str(jobs), "--out", str(out)]
    env = dict(os.environ, PYTHONPATH=str(src))
    helps = subprocess.run(cmd[:4] + ["--help"], env=env, capture_output=True, text=True).stdout
    return cmd + (["--human", "closest"] if "--human" in helps else [])


def _children_cpu() -> float:
    """[s] CPU time (user + system) of every finished child process (and theirs) so far."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_reproduce(src: Path, runs: int, jobs: int) -> tuple[float, float]:
    """Wall time and CPU time (the command, its workers) [s] of one whole ``reproduce``
    command of ``src`` into a fresh folder."""
    env = dict(os.environ, PYTHONPATH=str(src))
    with tempfile.TemporaryDirectory() as tmp:
        cmd = reproduce_command(src, runs, jobs, Path(tmp) / "out")
        c0, t0 = _children_cpu(), time.perf_counter()
        res = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
        wall, cpu = time.perf_counter() - t0, _children_cpu() - c0
    if res.returncode:
        sys.exit(f"reproduce ({src}) failed:\n{res.stderr}")
    return wall, cpu


def report_reproduce(walls: dict[str, dict[int, list[tuple[float, float]]]], runs: int) -> None:
    names = list(walls)
    n = 4 * runs  # the paper's 4 conditions (easy/hard x two robots), one human
    print(
        f"\n4. reproduce --runs {runs} --no-plots --no-animations --human closest, whole "
        f"commands ({n} runs): wall time [s], runs per wall second, CPU time of the command and "
        "its workers [s]; medians over rounds, speed-ups the median of the rounds' own ratios"
    )
    head = "".join(f"{m + ': wall':>16s}{'runs/s':>8s}{'cpu':>8s}" for m in names)
    speed = "  speed-up wall   cpu" if len(names) > 1 else ""
    print(f"{'jobs':8s}{head}{speed}")
    for jobs in (1, 2):
        cells = ""
        for m in names:
            w = med([x[0] for x in walls[m][jobs]])
            cells += f"{w:16.2f}{n / w:8.1f}{med([x[1] for x in walls[m][jobs]]):8.2f}"
        if len(names) > 1:
            pairs = list(zip(walls[names[1]][jobs], walls[names[0]][jobs], strict=True))
            cells += f"{med([a[0] / b[0] for a, b in pairs]):15.1f}x"
            cells += f"{med([a[1] / b[1] for a, b in pairs]):5.1f}x"
        print(f"{jobs:<8d}{cells}")
    for m in names:
        one, two = (med([x[0] for x in walls[m][j]]) for j in (1, 2))
        print(f"   {m}: 1 -> 2 jobs {one / two:.2f}x (wall)")


def med(xs) -> float:
    return statistics.median(xs) if len(xs) else float("nan")


def qps(rows, mask=None) -> float:
    t = np.array([r[0] for r in rows])
    if mask is not None:
        t = t[np.asarray(mask)]
    return len(t) / t.sum() if t.sum() > 0 else float("nan")


def report(runs: dict[str, list[dict]]) -> None:
    names = list(runs)
    first = {n: runs[n][0] for n in names}
    qs = first[names[0]]
    if "queries" in qs:
        report_planners(runs)
    if "episodes" in qs:
        report_episodes(runs)
    if "random" in qs:
        report_random(runs)
    if any(first[n].get("costs") for n in names):
        report_costs(runs)


def report_planners(runs: dict[str, list[dict]]) -> None:
    names = list(runs)
    first = {n: runs[n][0] for n in names}
    qs = first[names[0]]
    search = np.array(qs["search"])
    n_q = len(search)
    print(
        f"\n1. Planning queries: {n_q} recorded from seeded hard episodes "
        f"({int(search.sum())} need a search); queries per CPU second, replayed with caches cleared"
    )
    head = "".join(f"{n + ': all':>16s}{'search':>10s}" for n in names)
    print(f"{'planner':16s}{head}")
    for planner in qs["queries"]:
        cells = ""
        for n in names:
            rounds = [r["queries"][planner] for r in runs[n] if planner in r.get("queries", {})]
            cells += f"{med([qps(r) for r in rounds]):16.0f}"
            cells += f"{med([qps(r, search) for r in rounds]):10.1f}"
        print(f"{planner:16s}{cells}")
    if "blocked" in qs:
        nb = len(qs["blocked"]["exact"])
        print(f"\n   {nb} seeded blocked queries (robot around the human's arm): queries/s, solved")
        for planner in qs["blocked"]:
            cells = ""
            for n in names:
                rounds = [r["blocked"][planner] for r in runs[n] if planner in r["blocked"]]
                solved = sum(np.isfinite(r[1]) for r in rounds[0])
                cells += f"{med([qps(r) for r in rounds]):16.1f}{solved:7d}/{nb}"
            print(f"{planner:16s}{cells}")


def report_episodes(runs: dict[str, list[dict]]) -> None:
    names = list(runs)
    first = {n: runs[n][0] for n in names}
    print(
        "\n2. Episode CPU time [ms] (the child process's own), median over seeds then rounds; "
        "ratio = episode / game and speed-up = against / this, each the median of the rounds' "
        "own ratios; wall = the same ratio by wall-clock time"
    )
    for n in names:
        print(f"   {n}: kernels {first[n].get('kernels', '?')}")
    head = "".join(f"{n + ': sim':>14s}{'game':>8s}{'ratio':>7s}{'wall':>6s}" for n in names)
    print(f"{'condition':24s}{head}" + ("   speed-up" if len(names) > 1 else ""))
    spread = {}  # this tree's episode/game ratio in each round, per condition
    for cond in first[names[0]]["episodes"]:
        cells = ""
        per_round = {}
        for n in names:
            sim = [med([e[3] for e in r["episodes"][cond]]) for r in runs[n]]
            game = [med([e[4] for e in r["episodes"][cond]]) for r in runs[n]]
            wsim = [med([e[0] for e in r["episodes"][cond]]) for r in runs[n]]
            wgame = [med([e[1] for e in r["episodes"][cond]]) for r in runs[n]]
            per_round[n] = sim
            rounds = [a / b for a, b in zip(sim, game, strict=True)]
            spread.setdefault(cond, rounds)
            ratio = med(rounds)
            wall = med([a / b for a, b in zip(wsim, wgame, strict=True)])
            cells += f"{1e3 * med(sim):14.1f}{1e3 * med(game):8.2f}{ratio:7.1f}{wall:6.1f}"
        if len(names) > 1:
            pairs = zip(per_round[names[1]], per_round[names[0]], strict=True)
            cells += f"{med([a / b for a, b in pairs]):10.1f}x"
        print(f"{cond:24s}{cells}")
    print(f"   {names[0]}: ratio in each round (the noise of the median above)")
    for cond, rounds in spread.items():
        print(f"   {cond:24s}" + " ".join(f"{r:6.1f}" for r in rounds))
    if len(names) > 1:
        a, b = (first[n]["episodes"] for n in names)
        same = all(_same(e[2], f[2]) for c in a for e, f in zip(a[c], b[c], strict=True))
        print(f"   episode metrics identical in both trees (the metrics both have): {same}")


def report_random(runs: dict[str, list[dict]]) -> None:
    names = list(runs)
    print(
        f"\n2b. Episodes on {RANDOM_LAYOUTS[0]} .. {RANDOM_LAYOUTS[-1]}, both robots, stochastic "
        "human, seed 0: CPU time per episode [ms], medians over rounds"
    )
    print(
        f"{'robot':16s}" + "".join(f"{n + ': median':>18s}{'mean':>8s}{'max':>8s}" for n in names)
    )
    for robot in ("task-oriented", "supportive", "both"):
        cells = ""
        for n in names:
            per_round = [
                [v[0] for k, v in r["random"].items() if robot == "both" or k.endswith(robot)]
                for r in runs[n]
            ]
            cells += f"{1e3 * med([med(x) for x in per_round]):18.1f}"
            cells += f"{1e3 * med([float(np.mean(x)) for x in per_round]):8.1f}"
            cells += f"{1e3 * med([max(x) for x in per_round]):8.1f}"
        print(f"{robot:16s}{cells}")
    if len(names) > 1:
        a, b = (runs[n][0]["random"] for n in names)
        same = all(_same(a[k][2], b[k][2]) for k in a)
        print(f"   episode metrics identical in both trees (the metrics both have): {same}")


def report_costs(runs: dict[str, list[dict]]) -> None:
    names = list(runs)
    first = {n: runs[n][0] for n in names}
    print("\n3. Exact planner path cost / the same planner on 384 cells, blocked queries solved")
    for n in names:
        for variant, sets in first[n].get("costs", {}).items():
            for label, rows in sets.items():
                c = np.array(rows)
                ok = np.isfinite(c[:, :2]).all(axis=1)
                ratio = c[ok, 0] / c[ok, 1]
                ms = [np.median(np.array(r["costs"][variant][label])[ok, 2]) for r in runs[n]]
                print(
                    f"   {n:8s} {variant:16s} {label:16s} {int(ok.sum()):3d} solved: median "
                    f"{np.median(ratio):.4f}, max {ratio.max():.4f}; planning median "
                    f"{1e3 * med(ms):.1f} ms CPU (cold caches)"
                )


def profile(n: int, human: str = "closest") -> None:
    """cProfile's top entries of ``n`` hard episodes per robot policy (kernels compiled where
    numba is installed, as in the episode benchmark; one warm-up episode per policy)."""
    import cProfile
    import pstats

    from sharedtable.conflicts import ConflictModel
    from sharedtable.layout import load_layout
    from sharedtable.sim.world import simulate_episode

    print(f"kernels: {_kernels()}; human: {human}")
    lay = load_layout("hard")
    simulate_episode(load_layout("fig2"), "supportive", "closest", "exact", 0)
    ConflictModel.for_layout(lay)
    for robot in ("task-oriented", "supportive"):
        simulate_episode(lay, robot, human, "exact", n)  # warm-up: a seed not profiled
        prof = cProfile.Profile()
        prof.enable()
        for seed in range(n):
            simulate_episode(lay, robot, human, "exact", seed)
        prof.disable()
        print(f"\n=== hard / {robot}, {n} seeds ===")
        pstats.Stats(prof).sort_stats("tottime").print_stats(15)
        pstats.Stats(prof).sort_stats("cumulative").print_stats(25)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--seeds", type=int, default=3, help="hard episodes per policy recorded")
    ap.add_argument("--episodes", type=int, default=8, help="seeds per episode condition")
    ap.add_argument("--blocked", type=int, default=20)
    ap.add_argument("--against", type=Path, help="src directory of another tree to compare")
    ap.add_argument("--profile", type=int, metavar="N", help="profile N hard episodes")
    ap.add_argument("--parts", default=",".join(PARTS), help="comma-separated parts to run")
    ap.add_argument("--reproduce-runs", type=int, default=25, help="reproduce --runs N")
    ap.add_argument(
        "--human", default="closest", help="the episodes' simulated human (closest, stochastic)"
    )
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        print(json.dumps(child(json.loads(args.child))))
        return
    if args.profile:
        profile(args.profile, args.human)
        return
    trees = {"this": HERE.parents[1] / "src"}
    if args.against:
        trees["against"] = args.against.resolve()
    for name, src in trees.items():
        print(f"{name}: {src}")
    parts = set(args.parts.split(","))
    if parts - set(PARTS):
        sys.exit(f"unknown parts: {sorted(parts - set(PARTS))} (choose from {PARTS})")
    runs: dict[str, list[dict]] = {n: [] for n in trees}
    walls: dict[str, dict[int, list[tuple[float, float]]]] = {n: {1: [], 2: []} for n in trees}
    for k in range(args.rounds):
        for name, src in trees.items():
            spec = {
                "episodes": args.episodes if "episodes" in parts else 0,
                "human": args.human,
                "random": "random" in parts,
                "seeds": args.seeds,
                # OMPL: slow, once
                "planners": (list(PLANNERS) if k == 0 else ["exact"])
                if "planners" in parts
                else [],
                "blocked": args.blocked,
                "costs": [(args.blocked, 11), (60, 47)] if "costs" in parts else [],
                "refine_rounds": [0, 2] if name == "this" else [0],
            }
            if parts - {"reproduce"}:
                runs[name].append(run_child(src, spec))
        if "reproduce" in parts:
            for jobs in (1, 2):
                for name, src in trees.items():
                    walls[name][jobs].append(run_reproduce(src, args.reproduce_runs, jobs))
    if parts - {"reproduce"}:
        report(runs)
    if "reproduce" in parts:
        report_reproduce(walls, args.reproduce_runs)


if __name__ == "__main__":
    main()
