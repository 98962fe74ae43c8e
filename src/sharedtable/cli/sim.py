"""CLI command of the simulator: ``simulate``."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from sharedtable.cli import app


@app.command()
def simulate(
    layout: str = typer.Argument(..., help="built-in layout name or path to a .toml file"),
    robot: str = typer.Option("supportive", help="robot policy: task-oriented | supportive"),
    human: str = typer.Option("closest", help="human policy: closest"),
    planner: str = typer.Option("exact", help="exact | ompl-rrtstar | ompl-rrtconnect"),
    seed: int = typer.Option(0, help="random seed (policies and planners)"),
    config: Path | None = typer.Option(None, "--config", help="TOML file of sim parameters"),
    set_: list[str] = typer.Option([], "--set", help="override a sim parameter: key=value"),
    as_json: bool = typer.Option(False, "--json", help="print metrics and parameters as JSON"),
    log: Path | None = typer.Option(None, "--log", help="write the per-turn log (JSON lines)"),
    steps: Path | None = typer.Option(
        None,
        "--steps",
        help="write the per-step log: joint angles, held blocks, stops (JSON lines)",
    ),
    force: bool = typer.Option(False, "--force", help="overwrite existing --log/--steps files"),
) -> None:
    """Simulate one episode of two planar arms and print its metrics."""
    from sharedtable.errors import SharedTableError
    from sharedtable.layout import load_layout
    from sharedtable.sim.config import load_config
    from sharedtable.sim.metrics import METRIC_KEYS, episode_metrics
    from sharedtable.sim.world import simulate_episode

    lay = load_layout(layout)
    cfg = load_config(config, set_)
    for out in (log, steps):
        if out is not None and out.exists() and not force:
            raise SharedTableError(f"{out} exists; pass --force to overwrite it")
    world, episode = simulate_episode(
        lay, robot, human, planner, seed, cfg, log_steps=steps is not None
    )
    d = episode_metrics(episode)
    if log is not None:
        log.write_text("".join(json.dumps(t) + "\n" for t in episode.turn_log()))
    if steps is not None:
        with steps.open("w") as fh:
            for st in world.steps:
                fh.write(json.dumps(st | {"state": st["state"].to_dict()}) + "\n")
    if as_json:
        out = {k: d[k] for k in METRIC_KEYS}
        out |= {"turns": d["turns"], "failed": d["failed"], "all_placed": d["all_placed"]}
        out["parameters"] = {
            "layout": lay.name,
            "robot": robot,
            "human": human,
            "planner": planner,
            "seed": seed,
        } | cfg.model_dump()
        typer.echo(json.dumps(out))
        return
    for k in (*METRIC_KEYS, "turns", "failed"):
        v = d[k]
        typer.echo(f"{k:20s} {v:.3f}" if isinstance(v, float) else f"{k:20s} {v}")
