"""CLI command of the experiment runner: ``reproduce``."""

from __future__ import annotations

import json
import os
from pathlib import Path

import typer

from sharedtable.cli import app


@app.command()
def reproduce(
    runs: int = typer.Option(10, min=1, help="runs (seeds) per condition; the paper used 10"),
    planner: str = typer.Option("exact", help="exact | ompl-rrtstar | ompl-rrtconnect"),
    jobs: int = typer.Option(0, min=0, help="worker processes (0: all cores)"),
    out: Path = typer.Option(Path("results"), help="output folder"),
    experiment: str = typer.Option("paper", help="built-in experiment name or TOML path"),
    set_: list[str] = typer.Option([], "--set", help="override a sim parameter: key=value"),
    plots: bool = typer.Option(True, help="write box plots and board pictures"),
    animations: bool = typer.Option(True, help="write one animation per condition"),
    as_json: bool = typer.Option(False, "--json", help="print summary.json instead of tables"),
) -> None:
    """Reproduce the paper's simulation table (Sec. V, Table I) and compare with it.

    Runs every condition x seed in parallel (resuming what is already in OUT/results.parquet),
    then writes OUT/summary.md, OUT/summary.json, box plots, board pictures and animations.
    """
    from sharedtable.experiments.runner import run_experiment
    from sharedtable.experiments.spec import load_experiment
    from sharedtable.experiments.summary import markdown, summarize
    from sharedtable.sim.config import load_config
    from sharedtable.sim.planning import PLANNERS

    if planner not in PLANNERS:
        from sharedtable.errors import SharedTableError

        raise SharedTableError(f"unknown planner {planner!r}; choose from {', '.join(PLANNERS)}")
    exp = load_experiment(experiment)
    overrides = load_config(None, set_).model_dump(exclude_unset=True) if set_ else None
    exp = exp.with_overrides(runs=runs, planner=planner, sim=overrides)
    jobs = jobs or os.cpu_count() or 1
    df, n_new = run_experiment(exp, out, jobs=jobs, progress=not as_json)
    meta = {
        "experiment": exp.name,
        "planner": planner,
        "runs_per_condition": runs,
        "runs_executed_now": n_new,
        "wall_time_s_sum": float(df["wall_time_s"].sum()),
    }
    summary = summarize(df, exp.paper_values(), meta)
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    md = markdown(summary)
    (out / "summary.md").write_text(f"# {exp.name}: reproduction of Table I\n\n{md}")
    if plots or animations:
        from sharedtable.viz.pictures import write_pictures

        write_pictures(exp, df, out, plots, animations, jobs, progress=not as_json)
    if as_json:
        typer.echo(json.dumps(summary, indent=2))
        return
    typer.echo(md)
    typer.echo(
        f"results: {out / 'results.parquet'} ({len(df)} runs, {n_new} new); "
        f"summary: {out / 'summary.md'}"
    )
