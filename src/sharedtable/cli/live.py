"""CLI command of the live loop: ``live`` (camera -> perception -> policy -> robot, one trial).

Everything is checked before the robot moves: the backend and camera, the output files, and
with ``--db`` the participant's trial (its condition must be the one about to run). The real
robot (``--backend ur-rtde`` without ``--dry-run``) runs only here, with a live camera, because
only here a safety path watches the person (``docs/live.md``).
"""

from __future__ import annotations

import contextlib
import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import typer

from sharedtable.cli import app
from sharedtable.cli.options import (
    ConfigOpt,
    EngineOpt,
    ForceOpt,
    HumanOpt,
    JsonOpt,
    PlannerOpt,
    RobotOpt,
    SafetyOpt,
    SafetySetOpt,
    SeedOpt,
    SetOpt,
    lazy_help,
    registry,
)
from sharedtable.errors import SharedTableError
from sharedtable.outputs import output_file, to_json


def _backend_help() -> str:
    """``--backend``'s help: sim and every registered robot backend (made when typer reads it)."""
    names = " | ".join(registry("sharedtable.robots:ROBOT_BACKENDS").names())
    return (
        f"robot: sim (the simulated table's planar robot) | {names} (mujoco: the ur-rtde "
        "adapter driving the MuJoCo twin; with --camera mujoco)"
    )


def _checked_camera(camera: str, backend: str, dry_run: bool, calib: str | None) -> str:
    """The camera's kind, if this camera may drive this backend."""
    from sharedtable.live.cameras import parse_camera_spec

    kind, _ = parse_camera_spec(camera)
    if (kind == "mujoco") != (backend == "mujoco"):
        raise SharedTableError(
            "the MuJoCo twin goes whole: --camera mujoco films it and --backend mujoco drives "
            "its robot; use both"
        )
    if kind == "mujoco":
        if calib is not None:
            raise SharedTableError("--calib is for a device camera (the twin calibrates)")
        return kind
    if kind not in ("synthetic", "device"):
        raise SharedTableError(
            f"the live loop films a live table: --camera synthetic or a device (0, device:1), "
            f"not a {kind}"
        )
    if kind == "synthetic":
        if calib is not None:
            raise SharedTableError("--calib is for a device camera (the synthetic one calibrates)")
        if backend == "ur-rtde" and not dry_run:
            raise SharedTableError(
                "the real robot needs a live camera: its safety path must watch the person "
                "(use --dry-run with the synthetic camera)"
            )
    else:
        if calib is None:
            raise SharedTableError("a device camera needs --calib FILE (sharedtable calibrate)")
        if backend == "sim":
            raise SharedTableError("the sim backend is the simulated table's: --camera synthetic")
    return kind


@app.command()
def live(
    layout: str = typer.Option(..., "--layout", metavar="LAYOUT", help="layout name or file"),
    robot: RobotOpt = ...,  # type: ignore[assignment]
    camera: str = typer.Option(
        ..., "--camera", metavar="SOURCE", help="synthetic, mujoco, or a device: 0, device:1"
    ),
    backend: str = lazy_help(typer.Option(..., "--backend", metavar="BACKEND"), _backend_help),
    human: HumanOpt = "stochastic",
    seed: SeedOpt = 0,
    db: str = typer.Option(
        None, "--db", metavar="URL", help="study database (SQLite file or URL) to record into"
    ),
    participant: str = typer.Option(None, metavar="CODE", help="--db: the participant's code"),
    db_frames: bool = typer.Option(
        True,
        help="--db: publish the overhead camera's newest frame (a 320 px JPEG, about once a "
        "second) for the experimenter's page; deleted when the run ends",
    ),
    trial: int = typer.Option(
        None, min=1, metavar="N", help="--db: trial number (default: the next unrecorded one)"
    ),
    fps: float = typer.Option(30.0, help="[1/s] camera frame rate (safety path, board)"),
    resolution: str = typer.Option(None, metavar="WxH", help="[px] camera resolution"),
    calib: str = typer.Option(None, metavar="FILE", help="device camera: calibration JSON"),
    realtime: bool = typer.Option(False, help="synthetic camera: run in real time"),
    scan_delay: float = typer.Option(
        None, metavar="S", help="[s] the scanning station's delay (simulated table)"
    ),
    drop_frames: float = typer.Option(
        0.0, metavar="P", help="lose each frame with probability P (fault injection)"
    ),
    stable_frames: int = typer.Option(3, min=1, max=60, help="frames a board change must last"),
    max_time: float = typer.Option(None, metavar="S", help="[s] trial time limit"),
    planner: PlannerOpt = "exact",
    engine: EngineOpt = "sim",
    safety: SafetyOpt = "stop",
    safety_set: SafetySetOpt = [],  # noqa: B006 (typer reads the default; it is never mutated)
    config: ConfigOpt = None,
    set_: SetOpt = [],  # noqa: B006 (typer reads the default; it is never mutated)
    placement: str = typer.Option(None, help="UR5: placement JSON (default nominal)"),
    joint_speed: float = typer.Option(0.314, help="UR5: [rad/s] joint speed limit"),
    host: str = typer.Option(None, help="ur-rtde: the controller's address"),
    dry_run: bool = typer.Option(False, "--dry-run", help="ur-rtde: connect to nothing"),
    commands: Path = typer.Option(
        None, "--commands", metavar="FILE", help="ur-rtde --dry-run: write the commands (JSONL)"
    ),
    log: Path = typer.Option(None, "--log", metavar="FILE", help="write the per-frame log"),
    video: Path = typer.Option(
        None,
        "--video",
        metavar="FILE",
        help="write the camera's frames with the perceived board and the safety state drawn "
        "on them (.mp4, .webm, .gif)",
    ),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress on stderr"),
    as_json: JsonOpt = False,
    force: ForceOpt = False,
) -> None:
    """Run one trial of the live loop and print its measures (the keys of simulate).

    Camera frames go through perception to a filtered board; the robot policy chooses on it
    and the robot backend executes; a safety path sets the robot's speed from the perceived
    hand-to-robot clearance at the camera's rate (--safety: stop stops and resumes it, ssm
    also slows it; with the simulated table, --camera synthetic, whose --engine is sim).
    Progress goes to stderr (a line per turn), the result to stdout: every number labelled
    with its meaning, perceived (camera) and ground truth (simulated table) apart; --json
    prints it as one object.
    """
    from sharedtable.cli.robot import _config
    from sharedtable.layout import load_layout
    from sharedtable.live.cameras import check_fps, parse_resolution
    from sharedtable.live.rig import BACKENDS

    if backend not in BACKENDS:
        raise SharedTableError(f"unknown backend {backend!r}; choose from {', '.join(BACKENDS)}")
    kind = _checked_camera(camera, backend, dry_run, calib)
    if backend == "ur-rtde":
        if dry_run and commands is None:
            raise SharedTableError("ur-rtde --dry-run needs --commands FILE")
        if not dry_run and not host:
            raise SharedTableError("the real robot needs --host (or --dry-run)")
    elif dry_run or commands is not None or host is not None:
        raise SharedTableError("--dry-run, --commands and --host are for the ur-rtde backend")
    if not (math.isfinite(drop_frames) and 0.0 <= drop_frames < 1.0):
        raise SharedTableError(f"--drop-frames must be in [0, 1), got {drop_frames!r}")
    if scan_delay is not None:
        if kind not in ("synthetic", "mujoco"):
            raise SharedTableError("--scan-delay simulates the station: --camera synthetic")
        if not (math.isfinite(scan_delay) and 0.0 <= scan_delay <= 60.0):
            raise SharedTableError(f"--scan-delay must be in 0..60 s, got {scan_delay!r}")
    if max_time is not None and not (math.isfinite(max_time) and 0 < max_time <= 3600):
        raise SharedTableError(f"--max-time must be in (0, 3600] s, got {max_time!r}")
    if kind != "synthetic" and (engine != "sim" or safety != "stop" or safety_set):
        raise SharedTableError(
            "--engine, --safety and --safety-set are the simulated table's: --camera synthetic"
        )
    from sharedtable.safety import check_safety
    from sharedtable.sim.profile import parse_assignments

    safety_options = parse_assignments(safety_set, "--safety-set")
    check_safety(safety, safety_options, "--safety-set")
    if (participant is not None or trial is not None or not db_frames) and db is None:
        raise SharedTableError("--participant, --trial and --no-db-frames go with --db")
    if db is not None and participant is None:
        raise SharedTableError("--db needs --participant CODE (whose trial this is)")
    if db is not None and dry_run:
        raise SharedTableError(
            "a dry run's robot time is not a measurement (its motions complete at once): "
            "nothing to record with --db"
        )
    rate = check_fps(fps)
    size = parse_resolution(resolution) if resolution is not None else None
    cmd_path = output_file(commands, force, (".jsonl", ".json"), "--commands") if commands else None
    log_path = output_file(log, force, (".jsonl", ".json"), "--log") if log else None
    video_path = _video_path(video, force) if video else None
    lay = load_layout(layout)
    slot = None
    if db is not None:
        from sharedtable.live.record import find_trial

        slot = find_trial(db, participant, trial, robot, lay.name)
    backend_options: dict = {}
    if backend != "sim":
        from sharedtable.cli.robot import _placement

        backend_options = {
            "placement": _placement(lay, placement),
            "config": _config(joint_speed, 1.4, 0.15, 0.5),
        }
        if backend == "ur-rtde":
            backend_options |= {"dry_run": True} if dry_run else {"host": host}
    params = {
        "layout": lay.name,
        "robot": robot,
        "camera": camera,
        "backend": backend,
        "seed": seed,
        "fps": rate,
        "stable_frames": stable_frames,
        "drop_frames": drop_frames,
        "scan_delay_s": scan_delay,
        "safety": safety,
    }
    if kind in ("synthetic", "mujoco"):
        params |= {"human": human, "planner": planner}
    if kind == "synthetic":
        params |= {"engine": engine, "safety_options": safety_options}
    from sharedtable.live.console import ProgressDisplay, progress_mode
    from sharedtable.shutdown import OrderlyExit

    state = _Trial()
    with OrderlyExit():  # a signal during the report ends the command with its status too
        with OrderlyExit() as cleanup:  # last registered first: the robot, the feed, the logs
            cleanup.callback(state.close_logs)
            cleanup.push(state.close_feed)  # after the stop: a slow database never delays it
            state.frame_log = _open_log(log_path, lay, params)
            state.rig = rig = _rig(
                kind, camera, lay, backend, backend_options, human, seed, rate, size, calib,
                realtime, scan_delay, drop_frames, stable_frames, max_time, planner, config,
                set_, state.frame_log, {"engine": engine, "safety": safety,
                                        "safety_options": safety_options},
            )  # fmt: skip
            cleanup.callback(rig.close)  # first of all: halts the robot
            state.commands = cmd_path
            if video_path is not None:
                state.video = _video(video_path, rig, rate)
            state.feed = _feed(slot, rig, db_frames)
            display = ProgressDisplay(progress_mode(quiet), rig.engine.progress)
            rig.engine.on_frame = state.on_frame(display)
            with display:
                episode = _run(rig, robot, seed, state.on_turn(display))
            state.ok = True
        _report(episode, rig, params, slot, as_json)


@dataclass
class _Trial:
    """What a trial leaves behind, finalised however it ends (see :meth:`close_logs`)."""

    rig: Any = None
    frame_log: Any = None
    video: Any = None
    feed: Any = None  # --db: the trial's progress for the experimenter's page
    commands: Path | None = None
    ok: bool = False  # the trial ran to its end

    def on_frame(self, display):
        """The engine's frame callback: the display, and the video and the database's feed
        if there are."""
        frames = self.feed if self.feed is not None and self.feed.frames is not None else None
        takers = [t.on_frame for t in (self.video, frames) if t is not None]
        if not takers:
            return display.on_frame

        def each(frame) -> None:
            for take in takers:
                take(frame)
            display.on_frame(frame)

        return each

    def on_turn(self, display):
        """The trial's turn callback: the display, and the database's feed if there is one."""
        if self.feed is None:
            return display.on_turn

        def both(progress) -> None:
            display.on_turn(progress)
            self.feed(progress.last_turn)

        return both

    def close_feed(self, exc_type, error, traceback) -> None:
        """Mark how the run ended in the published progress (finished, failed, interrupted)."""
        if self.feed is not None:
            self.feed.close(self.ok, error)

    def close_logs(self) -> None:
        """The dry run's commands as sent (the halt included), the video, the frame log
        (``.partial`` and ``NAME.partial.SUFFIX`` for a trial that did not finish): each one
        even if another fails."""
        with contextlib.ExitStack() as stack:
            if self.frame_log is not None:
                stack.callback(self.frame_log.close, self.ok)
            if self.video is not None:
                stack.callback(self.video.close, self.ok)
            if self.commands is not None and self.rig is not None:
                stack.callback(self.rig.backend.dry_run.write, self.commands)


def _video_path(video: Path, force: bool) -> Path:
    """The --video file, checked before the trial (its suffix, ffmpeg for a video, the
    drawing libraries)."""
    from sharedtable.viz.encode import SUFFIXES, check_animation_path

    path = check_animation_path(output_file(video, force, SUFFIXES, "--video"))
    try:
        import matplotlib  # noqa: F401 (the captions' font)
        import PIL  # noqa: F401
    except ImportError:
        raise SharedTableError(
            "--video needs Pillow and matplotlib: pip install 'sharedtable[experiments]'"
        ) from None
    return path


def _video(path: Path, rig, fps: float):
    from sharedtable.live.trial_video import TrialVideo

    e = rig.engine
    return TrialVideo(path, fps, e.observer.calibration, rig.layout.geometry, e.stop_distance_m)


def _open_log(path, lay, params):
    if path is None:
        return None
    from sharedtable.live.frame_log import FrameLog

    return FrameLog(path, {"layout": lay.name, "board": lay.state.to_dict(), **params})


def _rig(
    kind, camera, lay, backend, backend_options, human, seed, fps, size, calib, realtime,
    scan_delay, drop_frames, stable_frames, max_time, planner, config, set_, frame_log, factors,
):  # fmt: skip
    if kind in ("synthetic", "mujoco"):
        from sharedtable.live.rig import synthetic_rig
        from sharedtable.sim.profile import profile_parameters

        rig = functools.partial(synthetic_rig, **factors)
        if kind == "mujoco":  # the twin's table: the sim engine, the stop model (checked)
            from sharedtable.twin.rig import twin_rig as rig

        return rig(
            lay,
            backend=backend,
            human=human,
            seed=seed,
            fps=fps,
            resolution=size,
            config=profile_parameters(config, set_, factors["engine"]),
            planner=planner,
            scan_delay_s=scan_delay,
            frame_loss=drop_frames,
            stable_frames=stable_frames,
            realtime=realtime,
            backend_options=backend_options,
            max_trial_s=max_time,
            frame_log=frame_log,
        )
    import numpy as np

    from sharedtable.live.cameras import open_camera
    from sharedtable.live.pacing import FrameLoss
    from sharedtable.live.rig import EXTERNAL_TRIAL_S, hardware_rig
    from sharedtable.perception.calibration import load_calibration

    cal = load_calibration(calib, lay.geometry)
    cam = open_camera(camera, fps=fps, resolution=size or cal.image_size)
    rig = hardware_rig(
        lay,
        camera=cam,
        calibration=cal,
        backend=backend,
        backend_options=backend_options,
        stable_frames=stable_frames,
        max_trial_s=max_time or EXTERNAL_TRIAL_S,
        frame_log=frame_log,
    )
    if drop_frames > 0:
        rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(6)[5])
        rig.engine.frame_loss = FrameLoss(rng, drop_frames)
    return rig


def _feed(slot, rig, frames: bool):
    """With ``--db``: the trial's progress for the experimenter's page, published per turn
    (and its camera's newest frame about once a second, with ``frames``)."""
    if slot is None:
        return None
    from sharedtable.live.publish import ProgressFeed

    return ProgressFeed.open(slot, rig, frames)


def _run(rig, robot: str, seed: int, on_turn):
    from sharedtable.live.rig import run_trial

    return run_trial(rig, robot, seed, on_turn=on_turn)


def _report(episode, rig, params: dict, slot, as_json: bool) -> None:
    from sharedtable.live.record import record_trial, trial_measures
    from sharedtable.live.summary import trial_report

    out = trial_report(episode, rig.diagnostics(), params, rig.info["robot_time_measured"])
    if slot is not None:
        m = episode.metrics
        if m.failed or not m.all_placed:
            _print(out, as_json)
            raise SharedTableError("the trial did not finish: nothing recorded in the database")
        record_trial(slot, trial_measures(m))
        from sharedtable.trials.db import redact

        recorded = {"db": redact(slot.url), "participant": slot.code, "trial": slot.index + 1}
        out["recorded"] = recorded
    _print(out, as_json)


def _print(out: dict, as_json: bool) -> None:
    if as_json:
        typer.echo(to_json(out))  # floats rounded as every command's JSON (docs/metrics.md)
        return
    from sharedtable.live.summary import summary_lines

    typer.echo("\n".join(summary_lines(out)))
