"""CLI command of the experiment runner: ``reproduce``."""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Annotated

import typer

from sharedtable.cli import app
from sharedtable.cli.options import (
    ENGINES,
    SAFETY_MODELS,
    ConfigOpt,
    ExecutorOpt,
    HumanSetOpt,
    JsonOpt,
    SchedulerOpt,
    SetOpt,
    builtin_files,
    out_option,
    registry_option,
)


@app.command(short_help="Reproduce the paper's simulation table (Sec. V, Table I).")
def reproduce(
    runs: Annotated[
        int | None,
        typer.Option(
            min=1, metavar="N", help="runs (seeds) per condition [default: the file's, else 10]"
        ),
    ] = None,
    planner: Annotated[
        str | None,
        typer.Option(metavar="PLANNER", help="motion planner [default: the file's, else exact]"),
    ] = None,
    jobs: Annotated[
        int, typer.Option(min=0, metavar="N", help="worker processes (0: all cores)")
    ] = 0,
    executor: ExecutorOpt = "process",
    scheduler: SchedulerOpt = None,
    out: Annotated[
        Path | None,
        out_option(
            "output folder [default: results for the paper's experiment, results/NAME for "
            "another (NAME: the experiment and what the options change, e.g. "
            "results/heldout, results/random-200-1)]",
            metavar="FOLDER",
        ),
    ] = None,
    experiment: Annotated[
        str,
        typer.Option(
            metavar="NAME",
            help=f"built-in experiment ({builtin_files('experiment')}) or a TOML file",
        ),
    ] = "paper",
    layouts: Annotated[
        list[str] | None,
        typer.Option(
            "--layouts",
            metavar="LAYOUT",
            help="layouts instead of the file's (repeatable; e.g. random:200:1)",
        ),
    ] = None,
    human: Annotated[
        list[str] | None,
        typer.Option("--human", metavar="MODEL", help="simulated humans instead of the file's"),
    ] = None,
    engine: Annotated[
        str | None,
        registry_option("--engine", "ENGINE", "engine [default: the file's, else sim]", ENGINES),
    ] = None,
    safety: Annotated[
        str | None,
        registry_option(
            "--safety", "MODEL", "safety model [default: the file's, else stop]", SAFETY_MODELS
        ),
    ] = None,
    config: ConfigOpt = None,
    set_: SetOpt = [],  # noqa: B006 (typer reads the default; it is never mutated)
    human_set: HumanSetOpt = [],  # noqa: B006
    plots: Annotated[bool, typer.Option(help="write box plots and board pictures")] = True,
    animations: Annotated[bool, typer.Option(help="write one animation per condition")] = True,
    as_json: JsonOpt = False,
) -> None:
    """Reproduce the paper's simulation table (Sec. V, Table I) and compare with it.

    Runs every condition x seed in parallel (reusing the rows of OUT whose run is unchanged),
    then writes OUT/summary.md, OUT/summary.json, box plots, board pictures and animations.
    One folder holds one experiment: a folder with another experiment's results is refused.
    Progress goes to stderr; stdout carries only the result.
    """
    from sharedtable.experiments.pictures import pictured_runs
    from sharedtable.experiments.runner import run_experiment
    from sharedtable.experiments.spec import load_experiment
    from sharedtable.experiments.summary import markdown, summarize, to_json
    from sharedtable.outputs import output_dir, write_text
    from sharedtable.sim.profile import human_set as parse_human_set
    from sharedtable.sim.profile import load_profile, parse_assignments

    exp = load_experiment(
        experiment,
        runs=runs,
        planner=planner,
        sim=parse_assignments(set_, "--set") or None,
        layouts=layouts,
        humans=human,
        profile=load_profile(config),
        human_set=parse_human_set(human_set),
        engine=engine,
        safety=safety,
    )
    exp.check_layouts()  # every bad input is refused before anything is written
    exp.check_requirements()
    for note in exp.notes:
        typer.echo(f"note: {note}", err=True)
    if out is None:
        out = default_folder(exp)
        if out.parent == RESULTS:
            output_dir(RESULTS)
    out = output_dir(out)
    # The animated runs keep their step logs, so that the animations need not simulate them.
    log_runs = pictured_runs(exp) if animations else frozenset()
    report = run_experiment(
        exp,
        out,
        jobs=jobs,
        progress=not as_json,
        executor=executor,
        scheduler=scheduler,
        log_runs=log_runs,
    )
    df = report.results
    meta = {
        "experiment": exp.label,
        "notes": exp.notes,
        "planner": exp.planner,
        "engine": exp.engine,
        "safety": exp.safety,
        "runs_per_condition": exp.n_runs,
        "sources": exp.sources,
        "runs_executed_now": report.executed,
        "runs_reused": report.reused,
        "workers": report.jobs,
        "executor": report.executor,
    }
    anims = None
    if animations:  # drawn from now on, while the summary and the plots are made
        from sharedtable.experiments.pictures import Animations

        anims = Animations(exp, out, report.jobs, step_logs=report.step_logs)
    with anims or contextlib.nullcontext():
        metrics = tuple(exp.spec.metrics)
        summary = summarize(
            df, exp.paper_values(), meta, reference=exp.spec.reference, metrics=metrics
        )
        write_text(out / "summary.json", to_json(summary, indent=2) + "\n")
        md = markdown(summary)
        write_text(out / "summary.md", f"{summary_heading(exp, df, report.folder_rows)}\n\n{md}")
        if plots or animations:
            from sharedtable.experiments.pictures import write_pictures

            write_pictures(exp, df, out, plots, animations, report.jobs, not as_json, started=anims)
    if as_json:
        typer.echo(to_json(summary, indent=2))
        return
    typer.echo(md)
    typer.echo(
        f"results: {out / 'results.parquet'} ({len(df)} runs: {report.executed} run now, "
        f"{report.reused} reused); summary: {out / 'summary.md'}",
        err=True,
    )


RESULTS = Path("results")  # the default folder of the paper's experiment (README)
MAX_SLUG_CHARS = 80


def default_folder(exp) -> Path:
    """``results`` for the paper's experiment as the file defines it, else
    ``results/<slug>``: the experiment's name and what the command line changed
    (``results/heldout``, ``results/random-200-1``, ``results/human-closest``)."""
    import hashlib
    import re

    label = exp.label
    if label == "paper":
        return RESULTS
    words = label.split(" ")
    if words[0] == "paper":  # the paper's experiment changed: name it by the changes
        words = words[1:]
    slug = "-".join(Path(w).stem if w.endswith(".toml") else w for w in words if w != "--layouts")
    slug = re.sub(r"[^A-Za-z0-9._]+", "-", slug.replace("--", "")).strip("-.") or "experiment"
    if len(slug) > MAX_SLUG_CHARS:
        slug = f"{slug[: MAX_SLUG_CHARS - 9]}-{hashlib.sha256(label.encode()).hexdigest()[:8]}"
    return RESULTS / slug


def summary_heading(exp, df, folder_rows: int) -> str:
    """The first lines of summary.md: the experiment named by its rows, and which rows."""
    from sharedtable.experiments.summary import scenario_of
    from sharedtable.viz.plots import scenario_label

    labels = ", ".join(dict.fromkeys(df["experiment"].astype(str))) or exp.label
    paper = exp.name == "paper" and exp.layout_specs == exp.file_values["layouts"]
    what = "reproduction of Table I" if paper else _headline(exp.spec.description)
    scenarios = df.groupby(df["layout"].map(scenario_of), sort=False)["layout"].nunique()
    where = "; ".join(scenario_label(s, n) for s, n in scenarios.items())
    lines = [f"# {labels}: {what}" if what else f"# {labels}", ""]
    lines.append(f"This summary covers {len(df)} runs ({where}).")
    if folder_rows > len(df):
        lines.append(
            f"The folder's results.parquet holds {folder_rows} runs of this experiment: the "
            f"other {folder_rows - len(df)} are of other seeds (another --runs)."
        )
    return "\n".join(lines)


def _headline(description: str, limit: int = 120) -> str:
    """A description's first clause (up to its first colon), at most ``limit`` characters."""
    text = description.split(": ")[0].strip().rstrip(".")
    return text if len(text) <= limit else text[:limit].rsplit(" ", 1)[0] + " ..."
