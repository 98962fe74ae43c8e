"""UR5 robot task time of a whole trial vs the user study (paper Table III).

Usage: ``python benchmarks/bench_robots.py [--seeds N] [--sensitivity]``

For each layout (``easy``, ``hard``) and robot policy (``task-oriented``, ``supportive``), the
robot actions of the symbolic game against the ``closest`` human model
(:func:`sharedtable.robots.trial.robot_actions`) are executed by the ``ur5-kinematic``
backend at the documented placement with the default primitive (0.314 rad/s, 1.4 rad/s^2,
TCP 0.15 m above the table for the waypoints, 0.5 s gripper), one seed after another. The
robot task time is the end of the last release (no waits for the human, no planning or
perception time). Reported: mean and SD per layout and pooled over both layouts (the study's
table pools its 16 participants x 2 scenarios per robot), against the study's 162.9 s and
208.9 s, and the per-action time.

``--sensitivity`` re-runs one seed with single parameters changed (slower acceleration,
higher waypoints, slower gripper), to show what each would add. It is not the result: the
paper gives none of these values.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from sharedtable.layout import load_layout
from sharedtable.robots.base import ManualClock
from sharedtable.robots.primitive import PrimitiveConfig
from sharedtable.robots.trial import execute_actions, robot_actions
from sharedtable.robots.ur5_kinematic import UR5KinematicBackend

STUDY_S = {"task-oriented": 162.9, "supportive": 208.9}  # paper Table III, mean robot time
STUDY_SUPPORTIVE_ACTIONS = {"easy": 1.9, "hard": 2.6}  # paper Sec. VIII-A


def trial_time(layout, robot: str, seed: int, config: PrimitiveConfig) -> tuple[float, int, int]:
    """(robot time [s], robot actions, supportive actions) of one seeded trial."""
    clock = ManualClock()
    backend = UR5KinematicBackend(layout.geometry, clock=clock, config=config)
    actions = robot_actions(layout, robot, "closest", np.random.default_rng(seed))
    timing = execute_actions(backend, clock, actions)
    return timing.robot_time_s, len(timing.actions), timing.supportive_actions


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--sensitivity", action="store_true")
    args = ap.parse_args(argv)
    layouts = {name: load_layout(name) for name in ("easy", "hard")}
    config = PrimitiveConfig()
    t0 = time.perf_counter()
    print(f"ur5-kinematic, {args.seeds} seeds per condition, {config}")
    print()
    print("| robot | layout | robot time [s] | actions (supportive) | per action [s] |")
    print("|---|---|---|---|---|")
    pooled: dict[str, list[float]] = {}
    counts: dict[str, list[int]] = {}
    for robot in ("task-oriented", "supportive"):
        for name, lay in layouts.items():
            runs = [trial_time(lay, robot, s, config) for s in range(args.seeds)]
            t = np.array([r[0] for r in runs])
            n = np.array([r[1] for r in runs])
            sup = np.array([r[2] for r in runs])
            pooled.setdefault(robot, []).extend(t)
            counts.setdefault(robot, []).extend(n)
            print(
                f"| {robot} | {name} | {t.mean():.1f} +/- {t.std(ddof=1):.1f} | "
                f"{n.mean():.1f} ({sup.mean():.1f}) | {(t / n).mean():.2f} |"
            )
    print()
    print("| robot | model [s] | study [s] | difference | model actions | residual per action |")
    print("|---|---|---|---|---|---|")
    for robot, study in STUDY_S.items():
        m = float(np.mean(pooled[robot]))
        n = float(np.mean(counts[robot]))
        n_study = 6 + (
            np.mean(list(STUDY_SUPPORTIVE_ACTIONS.values())) if robot == "supportive" else 0
        )
        print(
            f"| {robot} | {m:.1f} +/- {np.std(pooled[robot], ddof=1):.1f} | {study} | "
            f"{m - study:+.1f} s ({(m - study) / study:+.0%}) | {n:.2f} | "
            f"{(study - m) / n_study:.1f} s (study's {n_study:.2f} actions) |"
        )
    ratio_m = np.mean(pooled["supportive"]) / np.mean(pooled["task-oriented"])
    print(f"\nsupportive / task-oriented: model {ratio_m:.3f}, study {208.9 / 162.9:.3f}")
    print(f"wall time {time.perf_counter() - t0:.1f} s")
    if args.sensitivity:
        print("\nsensitivity (seed 0, pooled over easy and hard; NOT the result):")
        print("| change | task-oriented [s] | supportive [s] |")
        print("|---|---|---|")
        cases = {
            "default": PrimitiveConfig(),
            "accel 0.314 rad/s^2": PrimitiveConfig(max_joint_accel_rad_s2=0.314),
            "waypoints 0.25 m": PrimitiveConfig(hover_height_m=0.25),
            "gripper 1.0 s": PrimitiveConfig(gripper_time_s=1.0),
            "all three": PrimitiveConfig(
                max_joint_accel_rad_s2=0.314, hover_height_m=0.25, gripper_time_s=1.0
            ),
        }
        for label, cfg in cases.items():
            row = [
                np.mean([trial_time(lay, robot, 0, cfg)[0] for lay in layouts.values()])
                for robot in STUDY_S
            ]
            print(f"| {label} | {row[0]:.1f} | {row[1]:.1f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
