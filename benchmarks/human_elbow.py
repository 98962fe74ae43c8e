"""Where the simulated human's elbow goes behind the human's body (its arm base).

Run: ``python benchmarks/human_elbow.py [--seeds 10] [--layouts fig2 easy hard]``.

The renderer draws the logged joint angles through the arm's own forward kinematics
(``ArmGeometry.fk``, the simulator's), so what an animation shows is what the simulator did.
A person's elbow stays in front of the shoulder line: here "behind the body" means the elbow's
depth ``link1 * cos(q1)`` (``ArmGeometry.elbow_depth``: how far the elbow is forward of the
base, towards the table) is negative.

Part 1 (static) lists, per layout, the targets (cells and slots) for which the arm model's
preferred IK branch (``ArmGeometry.choose_ik`` from the rest pose) puts the human's elbow
behind the base, and the depth the other branch would give. Part 2 (episodes) replays seeded
episodes of every robot policy against a human model (``--human``: ``stochastic``, whose elbow
stays in front, or ``closest``, the paper's arm model; ``simulate_episode``, as ``simulate``
and ``reproduce`` do) and counts the logged steps with the elbow behind the
base, per episode and phase; the robot arm is counted too, for comparison.
"""

from __future__ import annotations

import argparse
from collections import Counter

import numpy as np

from sharedtable.board import Cell, Owner, Slot
from sharedtable.layout import load_layout
from sharedtable.sim.world import simulate_episode

BEHIND_M = -1e-9  # [m] elbow depth below which the elbow is behind the base


def targets(layout) -> list:
    """Every cell and every human slot of the layout."""
    st, g = layout.state, layout.geometry
    cells = [Cell(r, c) for r in range(st.rows) for c in range(st.cols)]
    return cells + [Slot(n) for n in range(1, len(g.slot_columns) + 1)]


def static_report(layout) -> list[str]:
    g = layout.geometry
    arm = g.arm(Owner.HUMAN)
    rest = g.rest_configuration(Owner.HUMAN)
    rows = []
    for loc in targets(layout):
        xy = g.location_xy(loc)
        q = arm.choose_ik(xy, reference=rest)
        if q is None:
            continue
        depth = arm.elbow_depth(q)
        if depth < BEHIND_M:
            others = [arm.elbow_depth(s) for s in arm.ik(xy) if not np.allclose(s, q)]
            alt = f"{others[0]:+.3f}" if others else "none"
            rows.append(
                f"  {loc!s:>4}: q=({q[0]:+.2f}, {q[1]:.2f}) rad, elbow {depth:+.3f} m; "
                f"other branch {alt} m"
            )
    return rows


def episode_counts(layout, robot: str, seed: int, human: str) -> dict:
    world, _ = simulate_episode(layout, robot, human, "exact", seed, log_steps=True)
    out = {}
    for owner in Owner:
        arm = layout.geometry.arm(owner)
        q = np.array([s[f"q_{owner.value}"] for s in world.steps], dtype=float)
        depth = arm.link1 * np.cos(q[:, 0])
        behind = depth < BEHIND_M
        phases = Counter(
            s[f"{owner.value}_phase"] for s, b in zip(world.steps, behind, strict=True) if b
        )
        worst = int(np.argmin(depth))
        out[owner] = {
            "steps": len(depth),
            "behind": int(behind.sum()),
            "min_depth_m": float(depth[worst]),
            "q_worst": tuple(float(v) for v in q[worst]),
            "t_worst_s": float(world.steps[worst]["t"]),
            "phases": dict(phases),
        }
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=10, help="seeds per layout and robot")
    ap.add_argument("--layouts", nargs="+", default=["fig2", "easy", "hard"])
    ap.add_argument("--robots", nargs="+", default=["task-oriented", "supportive"])
    ap.add_argument("--human", default="stochastic", help="closest: the paper's arm model")
    args = ap.parse_args()
    print("Part 1: targets whose preferred IK puts the human's elbow behind the base")
    for name in args.layouts:
        lay = load_layout(name)
        rows = static_report(lay)
        print(f"{name}: {len(rows)} of {len(targets(lay))} targets")
        print("\n".join(rows))
    print(f"\nPart 2: logged steps with the elbow behind its base (human {args.human})")
    print(
        "| layout | robot | seed | human behind / steps | human min depth [m] (q at worst, t) "
        "| human phases behind | robot behind / steps |"
    )
    print("| --- | --- | ---: | ---: | --- | --- | ---: |")
    total = Counter()
    for name in args.layouts:
        lay = load_layout(name)
        for robot in args.robots:
            for seed in range(args.seeds):
                c = episode_counts(lay, robot, seed, args.human)
                h, r = c[Owner.HUMAN], c[Owner.ROBOT]
                total["episodes"] += 1
                total["episodes_with_human_behind"] += h["behind"] > 0
                total["human_behind"] += h["behind"]
                total["human_steps"] += h["steps"]
                phases = ", ".join(f"{k} {v}" for k, v in sorted(h["phases"].items()))
                q = h["q_worst"]
                print(
                    f"| {name} | {robot} | {seed} | {h['behind']} / {h['steps']} "
                    f"({100 * h['behind'] / h['steps']:.0f} %) | {h['min_depth_m']:+.3f} "
                    f"(q=({q[0]:+.2f}, {q[1]:.2f}), t={h['t_worst_s']:.2f} s) | {phases} "
                    f"| {r['behind']} / {r['steps']} |"
                )
    print(
        f"\nhuman elbow behind the base in {total['episodes_with_human_behind']} of "
        f"{total['episodes']} episodes, {total['human_behind']} of {total['human_steps']} steps "
        f"({100 * total['human_behind'] / max(1, total['human_steps']):.0f} %)"
    )


if __name__ == "__main__":
    main()
