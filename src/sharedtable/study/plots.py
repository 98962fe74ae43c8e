"""Box-and-whisker figures like the paper's Fig. 5 (objective) and Fig. 6 (subjective).

matplotlib is imported lazily and only through its object-oriented API with the Agg canvas
(no pyplot, no global state). Every function returns PNG bytes.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from sharedtable.study.analysis import ROBOT_LABELS, factor_levels
from sharedtable.viz import palette

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

# The robot modes' colours are the project's one palette (the simulation plots use it too).
TASK_ORIENTED_COLOR = palette.TASK_ORIENTED
SUPPORTIVE_COLOR = palette.SUPPORTIVE

COLORS = {"task-oriented": TASK_ORIENTED_COLOR, "supportive": SUPPORTIVE_COLOR}
SCENARIO_COLORS = {"easy": "#f2c57c", "hard": "#c44e52"}
EXTRA_COLORS = palette.EXTRA_MODES
"""Colours of levels the paper does not have (a third robot, a ``crossing`` scenario)."""


def _colors(levels: Sequence[str], known: dict[str, str]) -> dict[str, str]:
    extra = iter(EXTRA_COLORS * (1 + len(levels) // len(EXTRA_COLORS)))
    return {level: known.get(level) or next(extra) for level in levels}


def _label(level: str) -> str:
    return ROBOT_LABELS.get(level, level)


def _figure(n_panels: int) -> tuple[Any, list[Any]]:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(4.2 * n_panels, 3.6), dpi=100, layout="constrained")
    FigureCanvasAgg(figure)
    axes = [figure.add_subplot(1, n_panels, k + 1) for k in range(n_panels)]
    return figure, axes


def _png(figure: Any) -> bytes:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", metadata={"Software": None})
    return buffer.getvalue()


def _robot_by_scenario(axis: Any, prepared: pd.DataFrame, column: str, title: str) -> None:
    """Boxes grouped by scenario, one per robot, as in Fig. 5 and Fig. 6(a)."""
    from matplotlib.patches import Patch

    robots, scenarios = factor_levels(prepared)
    palette = _colors(robots, COLORS)
    step = len(robots) + 1
    data, positions, colors = [], [], []
    for s_index, scenario in enumerate(scenarios):
        for r_index, robot in enumerate(robots):
            mask = (prepared["robot"] == robot) & (prepared["scenario"] == scenario)
            data.append(prepared.loc[mask, column].to_numpy(dtype=float))
            positions.append(step * s_index + r_index + 1)
            colors.append(palette[robot])
    boxes = axis.boxplot(data, positions=positions, widths=0.7, patch_artist=True)
    for patch, color in zip(boxes["boxes"], colors, strict=True):
        patch.set_facecolor(color)
    for median in boxes["medians"]:
        median.set_color("black")
    centre = (len(robots) + 1) / 2
    axis.set_xticks(
        [centre + step * k for k in range(len(scenarios))], [s.capitalize() for s in scenarios]
    )
    axis.set_title(title)
    axis.legend(
        handles=[Patch(facecolor=palette[r], label=_label(r)) for r in robots],
        loc="best",
        fontsize="small",
    )


def _by_level(
    axis: Any,
    prepared: pd.DataFrame,
    columns: Sequence[tuple[str, str]],
    factor: str,
    title: str,
) -> None:
    """Boxes grouped by item, one per level of ``factor`` (averaged over the other factor)."""
    from matplotlib.patches import Patch

    robots, scenarios = factor_levels(prepared)
    levels = robots if factor == "robot" else scenarios
    colors = _colors(levels, COLORS if factor == "robot" else SCENARIO_COLORS)
    labels = {lv: _label(lv) if factor == "robot" else lv.capitalize() for lv in levels}
    data, positions, face = [], [], []
    step = len(levels) + 1
    for c_index, (column, _) in enumerate(columns):
        per_participant = prepared.groupby(["participant", factor], observed=True)[column].mean()
        for l_index, level in enumerate(levels):
            data.append(per_participant.xs(level, level=factor).to_numpy(dtype=float))
            positions.append(step * c_index + l_index + 1)
            face.append(colors[level])
    boxes = axis.boxplot(data, positions=positions, widths=0.7, patch_artist=True)
    for patch, color in zip(boxes["boxes"], face, strict=True):
        patch.set_facecolor(color)
    for median in boxes["medians"]:
        median.set_color("black")
    centre = (len(levels) + 1) / 2
    axis.set_xticks([centre + step * k for k in range(len(columns))], [c[1] for c in columns])
    axis.set_ylim(0.5, 5.5)
    axis.set_title(title)
    axis.legend(
        handles=[Patch(facecolor=colors[lv], label=labels[lv]) for lv in levels],
        loc="best",
        fontsize="small",
    )


def objective_figure(prepared: pd.DataFrame) -> bytes:
    """Fig. 5: safety stops, human task time and human idle ratio per robot x scenario.

    Args:
        prepared: Output of :func:`~sharedtable.study.analysis.prepare`.

    Returns:
        PNG bytes.
    """
    figure, axes = _figure(3)
    _robot_by_scenario(axes[0], prepared, "safety_stops", "(a) Safety stops")
    _robot_by_scenario(axes[1], prepared, "human_time_s", "(b) Human task time (s)")
    _robot_by_scenario(axes[2], prepared, "human_idle_ratio", "(c) Human idle-time ratio")
    return _png(figure)


def robot_time_figure(prepared: pd.DataFrame) -> bytes:
    """Robot task time per robot x scenario (the paper gives it as Table IV)."""
    figure, axes = _figure(1)
    _robot_by_scenario(axes[0], prepared, "robot_time_s", "Robot task time (s)")
    return _png(figure)


def subjective_figure(prepared: pd.DataFrame, scale_id: str = "proficiency") -> bytes:
    """Fig. 6: (a) proficiency scale, (b) I2 and I3 by scenario, (c) I4 by robot.

    Items are shown recoded (higher is better: I2 = 5 means "not hard at all", I4 = 5 means
    "felt safe").

    Args:
        prepared: Output of :func:`~sharedtable.study.analysis.prepare`.
        scale_id: Column of the scale score.

    Returns:
        PNG bytes.
    """
    figure, axes = _figure(3)
    _robot_by_scenario(axes[0], prepared, scale_id, "(a) Proficiency scale (1-5)")
    axes[0].set_ylim(0.5, 5.5)
    _by_level(
        axes[1],
        prepared,
        [("i2", "I2 effort (R)"), ("i3", "I3 attention")],
        "scenario",
        "(b) Individual measures",
    )
    _by_level(
        axes[2],
        prepared,
        [("i4", "I4 safety (R)")],
        "robot",
        "(c) Safety perception",
    )
    return _png(figure)


def all_figures(prepared: pd.DataFrame, scale_id: str = "proficiency") -> dict[str, bytes]:
    """Every figure of the report, keyed by file name."""
    return {
        "fig5_objective.png": objective_figure(prepared),
        "fig6_subjective.png": subjective_figure(prepared, scale_id),
        "robot_time.png": robot_time_figure(prepared),
    }
