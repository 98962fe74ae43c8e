"""Compiled against interpreted kernels (:mod:`sharedtable.kernels`), side by side in one
process, on the paper's experiment: what compiling saves per episode, and so from how many
runs per process it pays for its set-up (about 0.5 s: importing numba and setting up its
compiler; the one-time compilation is not counted, it is cached on disk).

Run: ``python benchmarks/bench_kernels.py [--blocks 10] [--seeds 10] [--human closest]``
(needs numba, the ``fast`` extra).

Episodes: easy/hard x task-oriented/supportive, the stochastic human (the default of every
command; ``--human closest``: the closest-first one), seeds in blocks. Each
block runs once with the kernels compiled and once interpreted (the order alternating between
blocks), with the planning caches cleared before each, so both modes simulate the same
episodes from the same cache state. Times are this process's CPU time. The episodes' metrics
are compared between the modes too (they must be identical).
"""

from __future__ import annotations

import argparse
import time

from sharedtable import kernels
from sharedtable.layout import load_layout
from sharedtable.sim.planning.cache import clear_caches
from sharedtable.sim.world import simulate_episode

CONDITIONS = [(lay, rob) for lay in ("easy", "hard") for rob in ("task-oriented", "supportive")]


def _compiled_kernels() -> list[tuple[dict, dict]]:
    """Every registered module's namespace with its kernels as bound now (compiled, after
    :func:`sharedtable.kernels.load` and the modules' import): the kernels live in their
    own modules (``kernels.register``), not only in :mod:`sharedtable.kernels`."""
    return [(ns, {name: ns[name] for name in names}) for ns, names in kernels._MODULES]


def _use(compiled: list[tuple[dict, dict]] | None) -> None:
    """Run the kernels compiled (``compiled``: :func:`_compiled_kernels`) or interpreted, and
    the code paths that ask :func:`sharedtable.kernels.compiled` with them."""
    if compiled is None:
        for ns, names in kernels._MODULES:
            ns.update({name: kernels.interpreted[name] for name in names})
    else:
        for ns, functions in compiled:
            ns.update(functions)
    kernels._LOADED["compiled"] = compiled is not None


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--blocks", type=int, default=10)
    ap.add_argument("--seeds", type=int, default=10, help="seeds per condition and block")
    ap.add_argument("--human", default="stochastic", help="the simulated human's policy")
    args = ap.parse_args()
    t0 = time.perf_counter()
    if not kernels.load():
        raise SystemExit("numba is not installed (the fast extra), or SHAREDTABLE_JIT=0")
    kernels.segment_distance(0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0)  # the compiler
    setup_s = time.perf_counter() - t0
    layouts = {name: load_layout(name) for name in ("easy", "hard")}
    simulate_episode(layouts["easy"], "supportive", args.human, seed=10**6)  # first calls
    compiled = _compiled_kernels()  # after the episode: every kernel module imported
    cpu = {True: 0.0, False: 0.0}
    metrics: dict[bool, list] = {True: [], False: []}
    for block in range(args.blocks):
        seeds = range(block * args.seeds, (block + 1) * args.seeds)
        for on in (True, False) if block % 2 else (False, True):
            _use(compiled if on else None)
            clear_caches()
            t = time.process_time()
            for lay, robot in CONDITIONS:
                for seed in seeds:
                    _, ep = simulate_episode(layouts[lay], robot, args.human, seed=seed)
                    m = ep.metrics.as_dict()
                    metrics[on].append({k: v for k, v in m.items() if k != "planning_time_s"})
            cpu[on] += time.process_time() - t
    n = args.blocks * args.seeds * len(CONDITIONS)
    saving = (cpu[False] - cpu[True]) / n
    print(
        f"{n} episodes per mode ({args.blocks} blocks of {args.seeds} seeds x 4 conditions, "
        f"the {args.human} human)"
    )
    print(f"compiled     {1e3 * cpu[True] / n:7.1f} ms CPU per episode")
    print(f"interpreted  {1e3 * cpu[False] / n:7.1f} ms CPU per episode")
    print(f"saving       {1e3 * saving:7.1f} ms per episode ({cpu[False] / cpu[True]:.2f}x)")
    print(f"set-up       {setup_s:7.2f} s wall (numba import and compiler, the code cached)")
    if saving > 0:
        print(f"pays from    {setup_s / saving:7.0f} runs per process")
    print(f"metrics identical in both modes: {metrics[True] == metrics[False]}")


if __name__ == "__main__":
    main()
