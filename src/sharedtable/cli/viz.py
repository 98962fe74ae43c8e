"""CLI command of sharedtable.viz: ``render``."""

from __future__ import annotations

from pathlib import Path

import typer

from sharedtable.cli import app


@app.command()
def render(
    layout: str = typer.Argument(..., help="built-in layout name or path to a .toml file"),
    robot: str = typer.Option("supportive", help="robot policy: task-oriented | supportive"),
    human: str = typer.Option("closest", help="human policy: closest"),
    planner: str = typer.Option("exact", help="exact | ompl-rrtstar | ompl-rrtconnect"),
    seed: int = typer.Option(0, help="random seed (policies and planners)"),
    out: Path = typer.Option(..., "--out", "-o", help="output file: .gif, .mp4, .webm or .png"),
    force: bool = typer.Option(False, "--force", help="overwrite an existing --out file"),
    config: Path | None = typer.Option(None, "--config", help="TOML file of sim parameters"),
    set_: list[str] = typer.Option([], "--set", help="override a sim parameter: key=value"),
    fps: float = typer.Option(15.0, "--fps", help="animation frames per second (1 to 50)"),
    speed: float = typer.Option(
        2.0, "--speed", help="playback speed: simulated seconds per second (when --stride 0)"
    ),
    stride: int = typer.Option(
        0, "--stride", help="show every N-th control step (0: by --speed, at most 300 frames)"
    ),
    progress: bool = typer.Option(True, help="show progress on stderr"),
) -> None:
    """Animate one simulated episode (.gif, .mp4, .webm) or draw the layout's board (.png)."""
    import math

    from sharedtable.errors import SharedTableError
    from sharedtable.layout import load_layout
    from sharedtable.viz.encode import check_animation_path, check_fps, check_output_file

    suffix = out.suffix.lower()
    if suffix != ".png":
        check_animation_path(out)  # unknown suffix, or video without imageio-ffmpeg
    check_output_file(out, force)
    if seed < 0:
        raise SharedTableError(f"--seed must be >= 0, got {seed}")
    if stride < 0:
        raise SharedTableError(f"--stride must be >= 0, got {stride}")
    fps = check_fps(fps)
    if not (math.isfinite(speed) and 0 < speed <= 1000):
        raise SharedTableError(f"--speed must be in (0, 1000], got {speed}")
    lay = load_layout(layout)
    if suffix == ".png":
        from sharedtable.viz.board import save_board_png

        save_board_png(lay, out)
        typer.echo(f"wrote {out}")
        return

    from sharedtable.sim.config import load_config
    from sharedtable.sim.world import simulate_episode
    from sharedtable.viz.animation import animate_episode
    from sharedtable.viz.progress import stderr_progress

    cfg = load_config(config, set_)
    with stderr_progress(progress, transient=True) as bar:
        sim_task = bar.add_task(f"simulating {lay.name}", total=None)
        world, met = simulate_episode(lay, robot, human, planner, seed, cfg, log_steps=True)
        bar.update(sim_task, total=1, completed=1)
        frames_task = bar.add_task(f"drawing {out.name}", total=None)

        def advance(done: int, total: int) -> None:
            bar.update(frames_task, completed=done, total=total)

        animate_episode(
            lay,
            world.steps,
            out,
            fps=fps,
            speed=speed,
            stride=stride or None,
            config=cfg,
            title=f"{lay.name}: {robot} robot",
            progress=advance,
        )
    size_kb = out.stat().st_size / 1024
    typer.echo(
        f"wrote {out} ({size_kb:.0f} KB): {len(world.steps)} steps, "
        f"task time {met.task_time_s:.2f} s, safety stops: {met.safety_stops}"
    )
