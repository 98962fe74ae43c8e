"""Box-and-whisker plots of experiment results, one box per condition (paper Fig. 5 style).

A *condition* is a scenario (``layout``: easy / hard) crossed with a robot mode (``robot``:
task-oriented / supportive). Boxes are grouped by scenario along x and coloured by robot mode;
the individual runs are overlaid as a jittered strip of points (a zero-spread box is a thick
line in its colour) and, when given, the paper's Table I means as
black diamonds. pandas and matplotlib are imported inside the functions.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sharedtable.errors import SharedTableError
from sharedtable.viz import palette

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

#: Means of the paper's Table I (simulation, 10 runs per condition): task time [s] and
#: safety stops [count], keyed by ``(layout, robot)``.
PAPER_TABLE_I: dict[tuple[str, str], dict[str, float]] = {
    ("easy", "task-oriented"): {"task_time_s": 15.46, "safety_stops": 4.6},
    ("easy", "supportive"): {"task_time_s": 17.75, "safety_stops": 3.0},
    ("hard", "task-oriented"): {"task_time_s": 15.9, "safety_stops": 7.3},
    ("hard", "supportive"): {"task_time_s": 18.56, "safety_stops": 2.4},
}

LAYOUT_ORDER = ("easy", "hard")
ROBOT_ORDER = ("task-oriented", "supportive")
METRIC_LABELS = {
    "task_time_s": "Task time [s]",
    "safety_stops": "Safety stops [count]",
    "human_idle_ratio": "Human idle ratio",
    "human_time_s": "Human time [s]",
    "robot_time_s": "Robot time [s]",
}
RESULT_FILES = {"task_time_s": "task_time.png", "safety_stops": "safety_stops.png"}


def _ordered(values: Sequence[str], preferred: Sequence[str]) -> list[str]:
    """The distinct ``values``: those in ``preferred`` first (in its order), then sorted."""
    present = list(dict.fromkeys(str(v) for v in values))
    return [v for v in preferred if v in present] + sorted(v for v in present if v not in preferred)


def check_results(df: pd.DataFrame, metrics: Sequence[str]) -> None:
    """Raise :class:`SharedTableError` unless ``df`` has rows, ``layout``, ``robot`` and
    numeric ``metrics`` columns."""
    import pandas as pd

    if not isinstance(df, pd.DataFrame):
        raise SharedTableError(f"results must be a pandas DataFrame, got {type(df).__name__}")
    missing = [c for c in ("layout", "robot", *metrics) if c not in df.columns]
    if missing:
        raise SharedTableError(
            f"results lack column(s) {', '.join(missing)}; have {', '.join(map(str, df.columns))}"
        )
    if df.empty:
        raise SharedTableError("results are empty: nothing to plot")
    for m in metrics:
        if not pd.api.types.is_numeric_dtype(df[m]):
            raise SharedTableError(f"results column {m!r} is not numeric")


def _box_with_points(
    ax: Any, vals: np.ndarray, x: float, width: float, color: str, rng: np.random.Generator
) -> None:
    """One box at ``x`` (``width`` in axis units) with its points as a jittered strip."""
    bp = ax.boxplot(
        [vals],
        positions=[x],
        widths=width,
        patch_artist=True,
        showfliers=False,
        medianprops={"color": palette.MEDIAN, "linewidth": 1.4, "zorder": 4},
    )
    for box in bp["boxes"]:
        box.set(facecolor=color, alpha=0.75, edgecolor=palette.MEDIAN)
    q1, q3 = np.percentile(vals, [25, 75])
    if q3 - q1 <= 1e-12 * max(1.0, abs(q1)):  # zero spread: the box is a line, make it thick
        ax.hlines(q1, x - width / 2, x + width / 2, colors=color, linewidth=6, zorder=3)
    jitter = rng.uniform(-0.35, 0.35, vals.size) * width
    ax.scatter(
        x + jitter,
        vals,
        s=14,
        color=color,
        edgecolors=palette.MEDIAN,
        linewidths=0.5,
        alpha=0.9,
        zorder=5,
    )


def boxplot_metric(
    df: pd.DataFrame,
    metric: str,
    path: str | Path,
    paper: Mapping[tuple[str, str], Mapping[str, float]] | None = None,
    title: str | None = None,
    figsize: tuple[float, float] = (5.0, 3.8),
    dpi: float = 120,
    rng: np.random.Generator | None = None,
) -> Path:
    """Write a box-and-whisker plot of ``metric`` per condition to a PNG file.

    Every box shows its runs as a jittered strip of points in the condition's colour; a
    condition whose runs all have one value (zero spread) is drawn as a thick line in its
    colour, so it never disappears.

    Args:
        df: one row per episode with columns ``layout``, ``robot`` and ``metric``.
        metric: the column to plot (e.g. ``task_time_s`` [s], ``safety_stops`` [count]).
        path: the PNG to write.
        paper: optional reference means keyed by ``(layout, robot)`` then metric (e.g.
            :data:`PAPER_TABLE_I`); drawn as black diamonds where the metric is present.
        title: the plot title (default: none).
        figsize: figure size [in].
        dpi: resolution [dots per inch].
        rng: draws the points' horizontal jitter (default: seeded with 0, so a plot is
            reproducible).

    Returns:
        The path written.

    Raises:
        SharedTableError: missing or non-numeric column, or no rows.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    check_results(df, [metric])
    path = Path(path)
    layouts = _ordered(df["layout"].tolist(), LAYOUT_ORDER)
    robots = _ordered(df["robot"].tolist(), ROBOT_ORDER)
    width = 0.8 / len(robots)
    fig = Figure(figsize=figsize, dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    colors = {r: palette.mode_color(r, k) for k, r in enumerate(robots)}
    rng = np.random.default_rng(0) if rng is None else rng
    paper_drawn = False
    for i, lay in enumerate(layouts):
        for j, rob in enumerate(robots):
            x = i + (j - (len(robots) - 1) / 2) * width
            sel = df[(df["layout"].astype(str) == lay) & (df["robot"].astype(str) == rob)]
            vals = sel[metric].dropna().to_numpy(dtype=float)
            if vals.size:
                _box_with_points(ax, vals, x, 0.8 * width, colors[rob], rng)
            ref = (paper or {}).get((lay, rob), {}).get(metric)
            if ref is not None:
                ax.scatter(
                    [x], [ref], marker="D", s=30, color=palette.PAPER_MARKER, zorder=4, linewidths=0
                )
                paper_drawn = True
    ax.set_xticks(range(len(layouts)))
    ax.set_xticklabels([lay.capitalize() for lay in layouts])
    ax.set_xlim(-0.6, len(layouts) - 0.4)
    ax.set_xlabel("Scenario")
    ax.set_ylabel(METRIC_LABELS.get(metric, metric))
    ax.grid(axis="y", alpha=0.3)
    if title:
        ax.set_title(title, fontsize=10)
    handles: list[Any] = [
        Patch(
            facecolor=colors[r], alpha=0.75, edgecolor="black", label=palette.MODE_LABELS.get(r, r)
        )
        for r in robots
    ]
    if paper_drawn:
        handles.append(
            Line2D(
                [],
                [],
                marker="D",
                linestyle="none",
                color=palette.PAPER_MARKER,
                label="paper (Table I mean)",
            )
        )
    ax.legend(
        handles=handles,
        fontsize=7,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.2),
        ncol=len(handles),
        frameon=False,
    )
    fig.tight_layout()
    fig.savefig(path, format="png", dpi=dpi)
    return path


def plot_results(
    df: pd.DataFrame,
    out_dir: str | Path,
    paper: Mapping[tuple[str, str], Mapping[str, float]] | None = None,
) -> list[Path]:
    """Write ``task_time.png`` and ``safety_stops.png`` (box plots per condition) to ``out_dir``.

    Args:
        df: results with columns ``layout``, ``robot``, ``task_time_s`` [s], ``safety_stops``.
        out_dir: the output folder (created if missing).
        paper: optional reference means, see :func:`boxplot_metric`.

    Returns:
        The paths written, in the order above.
    """
    check_results(df, list(RESULT_FILES))
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    titles = {"task_time_s": "Task time", "safety_stops": "Safety stops"}
    return [
        boxplot_metric(df, metric, out / name, paper=paper, title=titles[metric])
        for metric, name in RESULT_FILES.items()
    ]


__all__ = ["PAPER_TABLE_I", "RESULT_FILES", "boxplot_metric", "check_results", "plot_results"]
