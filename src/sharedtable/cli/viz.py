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
    out: Path = typer.Option(..., "--out", help="output file: .gif, .mp4 (ffmpeg) or .png"),
    force: bool = typer.Option(False, "--force", help="overwrite an existing --out file"),
    config: Path | None = typer.Option(None, "--config", help="TOML file of sim parameters"),
    set_: list[str] = typer.Option([], "--set", help="override a sim parameter: key=value"),
    fps: float = typer.Option(25.0, "--fps", help="animation frames per second"),
    stride: int = typer.Option(0, "--stride", help="show every N-th step (0: at most 300)"),
) -> None:
    """Animate one simulated episode (.gif / .mp4), or draw the layout's board (.png)."""
    from sharedtable.errors import SharedTableError
    from sharedtable.layout import load_layout

    suffix = out.suffix.lower()
    if suffix not in (".gif", ".mp4", ".png"):
        raise SharedTableError(
            f"cannot write {out}: unknown suffix {out.suffix!r} (use .gif, .mp4 or .png)"
        )
    if out.exists() and not force:
        raise SharedTableError(f"{out} exists; pass --force to overwrite it")
    if stride < 0:
        raise SharedTableError(f"--stride must be >= 0, got {stride}")
    if fps <= 0:
        raise SharedTableError(f"--fps must be > 0, got {fps}")
    lay = load_layout(layout)
    if suffix == ".png":
        from sharedtable.viz.board import save_board_png

        save_board_png(lay, out)
        typer.echo(f"wrote {out}")
        return

    from sharedtable.sim.config import load_config
    from sharedtable.sim.world import simulate_episode
    from sharedtable.viz.animation import animate_episode, check_animation_path

    check_animation_path(out)  # MP4 without ffmpeg fails here, before the episode runs
    cfg = load_config(config, set_)
    world, episode = simulate_episode(lay, robot, human, planner, seed, cfg, log_steps=True)
    met = episode.metrics
    title = f"{lay.name}: {robot} robot"
    animate_episode(lay, world.steps, out, fps=fps, stride=stride or None, config=cfg, title=title)
    typer.echo(
        f"wrote {out}: {len(world.steps)} steps, task time {met.task_time_s:.2f} s, "
        f"{met.safety_stops} safety stops"
    )
