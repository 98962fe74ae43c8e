"""The pictures of an experiment: box plots, board pictures and one animation per condition.

:func:`write_pictures` is what ``sharedtable reproduce`` calls after the runs. Animations are
the expensive part, so each one is keyed by a SHA-256 of everything that determines it
(:func:`animation_inputs`: the layout's content, the condition, the seed, the simulator's
parameters, the package's version and code, and the rendering options) and skipped when
its file already holds exactly that (:mod:`sharedtable.viz.cache`). The others are drawn in
``jobs - 1`` worker processes (:class:`Animations`), which ``reproduce`` starts as soon as its
runs are done, so that they draw while it computes the summary and draws the plots; then it
draws those no worker has started. Progress goes to stderr.
"""

from __future__ import annotations

import dataclasses
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sharedtable.viz.animation import DEFAULT_FPS, MAX_FRAMES, PLAYBACK_SPEED

if TYPE_CHECKING:  # pragma: no cover
    from collections.abc import Mapping

    import pandas as pd

    from sharedtable.experiments.spec import Condition, Experiment
    from sharedtable.layout import Layout
    from sharedtable.sim.steplog import PackedSteps


@dataclass(frozen=True)
class AnimationOptions:
    """How an experiment's animations are drawn (part of their cache key).

    Attributes:
        fps: frames per second [1/s].
        speed: playback speed (simulated seconds per second of animation).
        max_frames: frame budget of one animation.
        width_px: picture width [px].
        suffix: ``.gif``, ``.mp4`` or ``.webm``.
    """

    fps: float = DEFAULT_FPS
    speed: float = PLAYBACK_SPEED
    max_frames: int = MAX_FRAMES
    width_px: int = 400
    suffix: str = ".gif"


@dataclass
class PicturesReport:
    """What :func:`write_pictures` did: files written, and animations kept as they were."""

    written: list[Path] = field(default_factory=list)
    cached: list[Path] = field(default_factory=list)
    removed: list[Path] = field(default_factory=list)  # animations of conditions no longer run


MAX_PICTURES = 8  # board pictures and animations per experiment (the first conditions)


def animation_path(out_dir: Path, layout: Layout, condition: Condition, suffix: str) -> Path:
    """``OUT/episode_[<setting>_]<layout name>_<robot>[_<human>]<suffix>`` (the human only if
    not the default ``stochastic``)."""
    human = "" if condition.human == "stochastic" else f"_{condition.human}"
    setting = f"{condition.setting}_" if condition.setting else ""
    return Path(out_dir) / f"episode_{setting}{layout.name}_{condition.robot}{human}{suffix}"


def animation_inputs(
    layout: Layout, condition: Condition, seed: int, options: AnimationOptions
) -> dict[str, Any]:
    """Everything that determines an animation (its cache key's content): the condition's
    identity (layout content, policies, parameters, version, the simulator's code), the seed,
    the options and the drawing code (:func:`~sharedtable.viz.cache.drawing_digest`)."""
    from sharedtable.viz.cache import drawing_digest

    return condition.identity() | {
        "layout": layout.to_dict(),
        "seed": int(seed),
        "render": dataclasses.asdict(options) | {"title": condition.label},
        "drawing_code": drawing_digest(),
    }


def animate_condition(
    condition: Condition,
    seed: int,
    path: Path,
    options: AnimationOptions | None = None,
    digest: str | None = None,
    inputs: dict[str, Any] | None = None,
    steps: PackedSteps | None = None,
) -> Path:
    """Write the animation of ``condition``'s episode of ``seed``: of its step log ``steps``
    if the run kept it (:func:`pictured_runs`), else of the episode simulated again with a
    step log.

    When ``digest`` is given, the inputs are recorded beside the file
    (:func:`sharedtable.viz.cache.record`) once it is complete.
    """
    from sharedtable.viz.animation import animate_episode, animate_run
    from sharedtable.viz.cache import record

    opts = options or AnimationOptions()
    c = condition
    lay = c.load_layout()
    drawing = {
        "fps": opts.fps,
        "speed": opts.speed,
        "max_frames": opts.max_frames,
        "width_px": opts.width_px,
        "config": c.config,
        "title": c.label,
    }
    if steps is not None:
        animate_episode(lay, steps.entries(), path, **drawing)
    else:
        from sharedtable.runs import make_episode

        world, _ = make_episode(lay, seed=seed, log_steps=True, **c.episode_options())
        animate_run(world, lay, path, **drawing)
    if digest is not None:
        record(path, digest, inputs or {})
    return path


def pictured_runs(experiment: Experiment) -> frozenset[str]:
    """The ids of the runs whose episodes the animations show (each pictured condition's
    first seed) and whose step log a run can keep for them: the runner plays these with a
    step log (``run_experiment(log_runs=...)``), so that :class:`Animations` need not
    simulate them again. An engine that films itself (``mujoco``) or keeps no step log is
    left out."""
    from sharedtable.experiments.spec import Run
    from sharedtable.kernel.engine import ENGINES
    from sharedtable.viz.animation import FilmedEngine

    ids = set()
    for c in _shown_conditions(experiment):
        engine = ENGINES.get(c.engine)
        if engine.step_log and not issubclass(engine, FilmedEngine):
            ids.add(Run(c, experiment.first_seed).run_id)
    return frozenset(ids)


class Animations:
    """An experiment's animations, drawn in ``jobs - 1`` worker processes from the moment this
    is made, so that they draw while the caller does other work (``reproduce``: the summary's
    statistics and the plots), and by the caller when it calls :meth:`finish` (those no
    worker has started; all of them with one job). A context manager: however it is left,
    its workers stop (:meth:`close`).

    Args:
        experiment: the experiment (its conditions and first seed).
        out_dir: the output folder (exists).
        jobs: processes that draw, the caller's included.
        options: how animations are drawn (default :class:`AnimationOptions`).
        step_logs: the step logs the runs kept, by run id (``RunReport.step_logs``); an
            animation whose run is not among them simulates its episode again.
    """

    def __init__(
        self,
        experiment: Experiment,
        out_dir: str | Path,
        jobs: int = 1,
        options: AnimationOptions | None = None,
        step_logs: Mapping[str, PackedSteps] | None = None,
    ) -> None:
        out = Path(out_dir)
        self.options = opts = options or AnimationOptions()
        self.report = PicturesReport()
        shown = _shown_conditions(experiment)
        self.layouts = {c.layout: c.load_layout() for c in shown}
        self.todo = _stale_animations(
            shown, experiment, out, self.layouts, opts, self.report, step_logs or {}
        )
        keep = {animation_path(out, self.layouts[c.layout], c, opts.suffix) for c in shown}
        self.report.removed = _remove_other_animations(out, keep)
        self._pool, self._futures = None, []
        # One core stays with the caller (the summary and the plots; then it helps here).
        workers = min(jobs - 1, len(self.todo))
        if workers >= 1:
            # Fork the workers before any progress thread exists, with what they use loaded
            # once (matplotlib; the simulator if an episode is simulated again).
            import matplotlib.backends.backend_agg  # noqa: F401
            import matplotlib.figure  # noqa: F401

            if any(job[-1] is None for job in self.todo):  # an episode to simulate again
                import sharedtable.sim.world  # noqa: F401

            self._pool = ProcessPoolExecutor(
                max_workers=workers, initializer=_animation_worker, initargs=(os.getpid(),)
            )
            self._futures = [self._pool.submit(animate_condition, *job) for job in self.todo]

    def finish(self, bar, report: PicturesReport) -> None:
        """Draw here the animations no worker has started (all of them with one job), from
        the last one back, then wait for the workers' ones; advances ``bar`` and adds what
        was done to ``report``."""
        report.cached += self.report.cached
        report.removed += self.report.removed
        kept = f", {len(self.report.cached)} unchanged" if self.report.cached else ""
        task = bar.add_task(f"animations ({len(self.todo)} to draw{kept})", total=len(self.todo))
        here = list(self.todo)
        if self._futures:
            pairs = list(zip(self._futures, self.todo, strict=True))
            here = [job for fut, job in reversed(pairs) if fut.cancel()]
        for job in here:
            report.written.append(animate_condition(*job))
            bar.advance(task)
        for fut in as_completed(f for f in self._futures if not f.cancelled()):
            report.written.append(fut.result())
            bar.advance(task)

    def close(self) -> None:
        """Stop the workers (the animations not yet drawn are dropped)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def __enter__(self) -> Animations:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _animation_worker(parent: int) -> None:
    """An animation worker's initializer: it exits with its parent
    (:func:`~sharedtable.experiments.executors._watch_parent`), and its garbage collector
    leaves alone the objects it inherited (``gc.freeze``: fewer collections to scan, fewer
    pages copied from the parent)."""
    import gc

    from sharedtable.experiments.executors import _watch_parent

    _watch_parent(parent)
    gc.freeze()


def write_pictures(
    experiment: Experiment,
    results_df: pd.DataFrame,
    out_dir: str | Path,
    plots: bool = True,
    animations: bool = True,
    jobs: int = 1,
    progress: bool = True,
    options: AnimationOptions | None = None,
    started: Animations | None = None,
) -> PicturesReport:
    """Write an experiment's pictures into ``out_dir``.

    Args:
        experiment: the experiment (its layouts, conditions, first seed, paper values).
        results_df: its results (one row per run; see :func:`sharedtable.viz.plots.plot_results`).
        out_dir: the output folder (exists).
        plots: write ``task_time.png``, ``safety_stops.png`` and ``board_<layout>.png``.
        animations: write ``episode_<layout>_<robot>.gif``, one per condition, of the first
            seed; those whose inputs did not change are kept, those this module drew for
            conditions the experiment no longer has are removed.
        jobs: processes that draw the animations (the caller's included).
        progress: show progress bars on stderr.
        options: how animations are drawn (default :class:`AnimationOptions`).
        started: the animations, if the caller started them already (:class:`Animations`;
            the caller closes them).

    Returns:
        The files written and the animations kept.
    """
    from sharedtable.viz.progress import stderr_progress

    out = Path(out_dir)
    report = PicturesReport()
    anims = started
    if anims is None and animations:
        anims = Animations(experiment, out, jobs, options)
    try:
        with stderr_progress(progress) as bar:
            if plots:
                layouts = {c.layout: c.load_layout() for c in _shown_conditions(experiment)}
                _plots(experiment, results_df, out, layouts, bar, report)
            if anims is not None:
                anims.finish(bar, report)
    finally:
        if anims is not None and started is None:
            anims.close()
    return report


def _plots(experiment, df, out: Path, layouts: dict, bar, report: PicturesReport) -> None:
    from sharedtable.viz.board import save_board_png
    from sharedtable.viz.plots import plot_results

    task = bar.add_task("plots", total=2 + len(layouts))
    paper = {
        k: {"task_time_s": v.task_time_s[0], "safety_stops": v.safety_stops[0]}
        for k, v in experiment.paper_values().items()
    }
    report.written += plot_results(_per_unit(df), out, paper=paper, labels=scenario_labels(df))
    bar.advance(task, 2)
    for lay in layouts.values():
        report.written.append(save_board_png(lay, out / f"board_{lay.name}.png"))
        bar.advance(task)


def scenario_labels(df) -> dict[str, str]:
    """Each scenario of the results in words: ``Easy``; a random-layout set, by its number of
    layouts and its seed, and its unit (``40 random layouts (seed 2), per-layout means``)."""
    from sharedtable.experiments.summary import scenario_of
    from sharedtable.viz.plots import scenario_label

    n = df.groupby(df["layout"].map(scenario_of), sort=False)["layout"].nunique()
    return {
        s: scenario_label(s, k) + ("\nper-layout means" if s.startswith("random:") else "")
        for s, k in n.items()
    }


def _per_unit(df):
    """The plotted values: a named layout's runs; for a random-layout set, its per-layout
    means (the unit of analysis), under the set's name."""
    from sharedtable.experiments.summary import scenario_of

    df = df.assign(scenario=[scenario_of(x) for x in df["layout"]])
    named = df[~df["scenario"].str.startswith("random:")]
    sets = df[df["scenario"].str.startswith("random:")]
    if len(sets):
        keys = [k for k in ("scenario", "setting", "robot", "human", "layout") if k in df.columns]
        sets = sets.groupby(keys, sort=False).mean(numeric_only=True).reset_index()
    import pandas as pd

    out = pd.concat([named, sets], ignore_index=True)
    return out.assign(layout=out["scenario"]).drop(columns="scenario")


def _shown_conditions(experiment) -> list:
    """The conditions pictured: of a random-layout set only its first layout, at most
    :data:`MAX_PICTURES` in all (the experiment's order)."""
    from sharedtable.experiments.summary import scenario_of

    seen: dict[str, str] = {}
    shown = []
    for c in experiment.conditions():
        scen = scenario_of(c.load_layout().name)
        if seen.setdefault(scen, c.layout) != c.layout:
            continue
        shown.append(c)
    return shown[:MAX_PICTURES]


def _remove_other_animations(out: Path, keep: set[Path]) -> list[Path]:
    """Remove the animations this module drew in ``out`` for conditions not in ``keep`` (so a
    folder never shows an old condition's episode beside the new ones); a file that changed
    since it was drawn is not ours to remove, and stays."""
    from sharedtable.viz.cache import SIDECAR_SUFFIX, is_recorded, sidecar_path

    removed = []
    for side in sorted(out.glob(f"episode_*{SIDECAR_SUFFIX}")):
        pic = side.with_name(side.name[: -len(SIDECAR_SUFFIX)])
        if pic not in keep and is_recorded(pic):
            pic.unlink(missing_ok=True)
            sidecar_path(pic).unlink(missing_ok=True)
            removed.append(pic)
    return removed


def _stale_animations(shown, experiment, out: Path, layouts, opts, report, logs) -> list[tuple]:
    """The animation jobs whose file does not hold their inputs (the others go to
    ``report.cached``), each with its run's step log if ``logs`` has it; none for an engine
    that keeps no per-step log of arms (the symbolic game)."""
    from sharedtable.experiments.spec import Run
    from sharedtable.kernel.engine import ENGINES
    from sharedtable.viz.cache import inputs_digest, is_fresh

    seed = experiment.first_seed
    todo = []
    for c in shown:
        if not ENGINES.get(c.engine).step_log:
            continue
        lay = layouts[c.layout]
        path = animation_path(out, lay, c, opts.suffix)
        inputs = animation_inputs(lay, c, seed, opts)
        digest = inputs_digest(inputs)
        if is_fresh(path, digest):
            report.cached.append(path)
        else:
            steps = logs.get(Run(c, seed).run_id)
            todo.append((c, seed, path, opts, digest, inputs, steps))
    return todo


__all__ = [
    "AnimationOptions",
    "Animations",
    "PicturesReport",
    "animate_condition",
    "animation_inputs",
    "animation_path",
    "pictured_runs",
    "write_pictures",
]
