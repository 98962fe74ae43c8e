"""Instruction counts of the simulator's hot work, for changes too small for a noisy clock.

Run: ``python benchmarks/bench_instructions.py [--against SRC] [--part episodes|queries]``
(needs ``valgrind``; about a minute per tree and part).

``valgrind --tool=callgrind`` counts the instructions a process executes, which does not depend
on the machine's load (the same total twice, on a shared machine). Each measurement runs the
same child twice, once without and once with the measured work, and reports the difference per
item, so interpreter start-up, imports and the warm-up cancel out:

* ``episodes``: after the episode benchmark's warm-up (fig2, then easy x both robots x 8
  seeds; planning caches stay warm, as in ``bench_sim.py``), hard/task-oriented seeds 0-6 with
  the closest-first human; per episode.
* ``queries``: the solved grid queries (straight line blocked, path found) of hard
  task-oriented seeds 0-7, recorded in the same process, then replayed twice through a fresh
  exact planner with the planning caches cleared before each; per query.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ITEM = {"episodes": "episode", "queries": "solved query"}

CHILD = r"""
import sys
from sharedtable.layout import load_layout
from sharedtable.sim.world import simulate_episode
import sharedtable.sim.planning.exact as ex
from sharedtable.sim.planning.cache import clear_caches

part, measured = sys.argv[1], sys.argv[2] == "1"
simulate_episode(load_layout("fig2"), "supportive", "closest", "exact", 0)
for lay, robot in [("easy", "task-oriented"), ("easy", "supportive")]:
    for seed in range(8):
        simulate_episode(load_layout(lay), robot, "closest", "exact", seed)
hard = load_layout("hard")
if part == "episodes":
    seeds = range(7)
    for seed in seeds if measured else ():
        simulate_episode(hard, "task-oriented", "closest", "exact", seed)
    print(len(seeds))
else:
    solved, plan = [], ex.ExactGridPlanner._plan

    def recording(self, start, goal, checker):
        res = plan(self, start, goal, checker)
        if res.status == "solved":
            params = (self.grid, self.step, self.relax_passes, self.refine_rounds)
            solved.append((params, start.copy(), goal.copy(), checker))
        return res

    ex.ExactGridPlanner._plan = recording
    for seed in range(8):
        simulate_episode(hard, "task-oriented", "closest", "exact", seed)
    ex.ExactGridPlanner._plan = plan
    for _ in range(2 if measured else 0):
        for params, start, goal, checker in solved:
            clear_caches()
            ex.ExactGridPlanner(*params)._plan(start, goal, checker)
    print(2 * len(solved))
"""


def instructions(src: Path, part: str, measured: bool) -> tuple[int, int]:
    """(instructions, items) of one child run under callgrind."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "callgrind.out"
        env = dict(os.environ, PYTHONPATH=str(src), PYTHONHASHSEED="0")
        cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", sys.executable]
        proc = subprocess.run(
            [*cmd, "-c", CHILD, part, "1" if measured else "0"],
            env=env,
            capture_output=True,
            text=True,
            check=True,
        )
        items = int(proc.stdout.split()[-1])
        for line in out.read_text().splitlines():
            if line.startswith(("summary:", "totals:")):
                return int(line.split()[1]), items
    raise RuntimeError("callgrind wrote no totals")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--against", type=Path, help="src directory of another tree to compare")
    ap.add_argument("--part", choices=("episodes", "queries"), default="episodes")
    args = ap.parse_args()
    if shutil.which("valgrind") is None:
        sys.exit("bench_instructions: valgrind is not installed (apt-get install valgrind)")
    trees = {"this": Path(__file__).resolve().parents[1] / "src"}
    if args.against:
        trees["against"] = args.against.resolve()
    per_item = {}
    for name, src in trees.items():
        base, _ = instructions(src, args.part, False)
        total, items = instructions(src, args.part, True)
        per_item[name] = (total - base) / max(items, 1)
        what = f"million instructions per {ITEM[args.part]} ({items} measured)"
        print(f"{name:8s} {src}: {per_item[name] / 1e6:8.1f} {what}")
    if "against" in per_item:
        print(f"this / against: {per_item['this'] / per_item['against']:.3f}")


if __name__ == "__main__":
    main()
