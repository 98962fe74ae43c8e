"""How well the core's conflict model predicts the simulator's safety stops, per turn.

Run: ``python benchmarks/conflict_vs_stops.py [--seeds 10]``. Over seeded episodes on easy and
hard with both robot policies, a turn is *predicted* when the two concurrent reaches conflict
under the conflict model, and *positive* when at least one safety stop happened in it.
"""

from __future__ import annotations

import argparse

from sharedtable.layout import load_layout
from sharedtable.sim.world import simulate_episode


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=10)
    args = ap.parse_args()
    tp = fp = fn = tn = 0
    for name in ("easy", "hard"):
        lay = load_layout(name)
        for robot in ("task-oriented", "supportive"):
            for seed in range(args.seeds):
                _, episode = simulate_episode(lay, robot, "closest", "exact", seed)
                for t in episode.turns:
                    pred, pos = t.conflict, t.safety_stops > 0
                    tp += pred and pos
                    fp += pred and not pos
                    fn += pos and not pred
                    tn += not pred and not pos
    prec = tp / (tp + fp) if tp + fp else float("nan")
    rec = tp / (tp + fn) if tp + fn else float("nan")
    print(f"turns: {tp + fp + fn + tn}  TP {tp}  FP {fp}  FN {fn}  TN {tn}")
    print(f"precision {prec:.2f}  recall {rec:.2f}")


if __name__ == "__main__":
    main()
