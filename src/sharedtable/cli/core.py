"""CLI commands of the core: ``layouts``, ``show``, ``plan``, ``play``."""

from __future__ import annotations

from typing import Annotated

import typer

from sharedtable.cli import app
from sharedtable.cli.options import HumanOpt, JsonOpt, LayoutArg, RobotOpt, SeedOpt
from sharedtable.outputs import to_json


def _load(layout: str):
    from sharedtable.layout import load_layout

    return load_layout(layout)


@app.command()
def layouts() -> None:
    """List the built-in layouts."""
    from sharedtable.layout import builtin_names, load_layout

    for name in builtin_names():
        lay = load_layout(name)
        typer.echo(
            f"{name:8s} {lay.spec.rows}x{lay.spec.cols}, {len(lay.state.blocks)} blocks. "
            f"{lay.spec.description}"
        )


@app.command()
def show(layout: LayoutArg) -> None:
    """Print a layout's board as an ASCII grid with a legend."""
    from sharedtable.render_text import board_ascii

    lay = _load(layout)
    typer.echo(board_ascii(lay.state, lay.n_slots, lay.geometry.slot_columns))


@app.command()
def plan(layout: LayoutArg, as_json: JsonOpt = False) -> None:
    """Print the supportive robot's policy list pi for a layout."""
    from sharedtable.conflicts import ConflictModel
    from sharedtable.policies import build_plan

    lay = _load(layout)
    pi = build_plan(lay.state, ConflictModel.for_layout(lay))
    if as_json:
        typer.echo(to_json([a.to_dict() for a in pi]))
        return
    for i, a in enumerate(pi):
        typer.echo(f"{i + 1:2d}. {a.kind:10s} block {a.block}: {a.source} -> {a.target}")
    n_s = sum(a.kind == "supportive" for a in pi)
    typer.echo(f"{len(pi)} actions, {n_s} supportive")


@app.command(short_help="Play the symbolic game (no arms, no clock).")
def play(
    layout: LayoutArg,
    robot: RobotOpt = "supportive",
    human: HumanOpt = "stochastic",
    seed: SeedOpt = 0,
    max_turns: Annotated[
        int, typer.Option(min=1, max=100_000, metavar="N", help="turn limit")
    ] = 200,
    as_json: JsonOpt = False,
) -> None:
    """Play the symbolic game (no arms, no clock) and print its metrics."""
    import numpy as np

    from sharedtable.conflicts import ConflictModel
    from sharedtable.game import play as play_game
    from sharedtable.kernel.metrics import SYMBOLIC_METRICS
    from sharedtable.policies import make_human_policy, make_robot_policy

    lay = _load(layout)
    model = ConflictModel.for_layout(lay)
    r = make_robot_policy(robot, model)
    h = make_human_policy(human, model)
    res = play_game(lay.state, r, h, model, np.random.default_rng(seed), max_turns=max_turns)
    metrics = res.metrics.as_dict(SYMBOLIC_METRICS)
    if as_json:
        out = metrics | {
            "layout": lay.name,
            "robot": robot,
            "human": human,
            "seed": seed,
            "history": res.turn_log(timed=False),
        }
        typer.echo(to_json(out))
        return
    for k, v in metrics.items():
        typer.echo(f"{k:20s} {v}")
