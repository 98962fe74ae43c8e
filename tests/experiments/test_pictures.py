import dataclasses
import json

import pytest

from sharedtable.experiments import pictures
from sharedtable.experiments.spec import load_experiment
from sharedtable.viz import cache


@pytest.fixture
def experiment(tmp_path):
    """A one-condition experiment on a copy of the fig2 layout (so the test may edit it)."""
    from sharedtable.layout import layout_to_toml, load_layout

    lay_path = tmp_path / "tiny_layout.toml"
    lay_path.write_text(
        layout_to_toml(load_layout("fig2")).replace('name = "fig2"', 'name = "tiny"')
    )
    spec = tmp_path / "tiny.toml"
    spec.write_text(
        f'name = "tiny"\nruns = 1\nlayouts = ["{lay_path}"]\nrobots = ["task-oriented"]\n'
        "[sim]\nmax_episode_s = 30.0\n"
    )
    return spec, lay_path


def draw(spec, out, jobs=1, **kw):
    exp = load_experiment(spec)
    return pictures.write_pictures(exp, None, out, plots=False, jobs=jobs, progress=False, **kw)


def forbid_simulation(monkeypatch):
    import sharedtable.sim.world as world

    def boom(*a, **k):
        raise AssertionError("simulated although nothing changed")

    monkeypatch.setattr(world, "simulate_episode", boom)


def test_unchanged_inputs_skip_the_animation(experiment, tmp_path, monkeypatch):
    spec, _ = experiment
    out = tmp_path / "out"
    out.mkdir()
    first = draw(spec, out)
    gif = out / "episode_tiny_task-oriented.gif"
    assert first.written == [gif] and not first.cached
    side = json.loads(cache.sidecar_path(gif).read_text())
    assert side["inputs"]["seed"] == 0 and side["inputs"]["layout"]["name"] == "tiny"
    before = gif.read_bytes()
    forbid_simulation(monkeypatch)
    second = draw(spec, out)
    assert second.cached == [gif] and not second.written
    assert gif.read_bytes() == before


def test_changed_inputs_redraw(experiment, tmp_path, monkeypatch):
    spec, lay_path = experiment
    out = tmp_path / "out"
    out.mkdir()
    draw(spec, out)
    gif = out / "episode_tiny_task-oriented.gif"
    # a layout with the same name but another block position
    lay_path.write_text(lay_path.read_text().replace('at = "B13"', 'at = "B12"'))
    assert draw(spec, out).written == [gif]
    # other rendering options
    assert draw(spec, out, options=pictures.AnimationOptions(fps=10)).written == [gif]
    # the same again: nothing to do
    assert draw(spec, out, options=pictures.AnimationOptions(fps=10)).cached == [gif]
    # a file that was damaged (or replaced) is drawn again
    gif.write_bytes(gif.read_bytes()[:100])
    assert draw(spec, out, options=pictures.AnimationOptions(fps=10)).written == [gif]


def test_sim_parameters_and_seed_are_in_the_key(layouts):
    from sharedtable.experiments.spec import Agent, Condition
    from sharedtable.sim.config import SimConfig

    robot, human = Agent("supportive", "supportive"), Agent("closest", "closest")

    lay = layouts["fig2"]
    opts = pictures.AnimationOptions()
    c = Condition("fig2", robot, human, "exact", SimConfig())
    base = cache.inputs_digest(pictures.animation_inputs(lay, c, 0, opts))
    assert base == cache.inputs_digest(pictures.animation_inputs(lay, c, 0, opts))
    other_cfg = Condition("fig2", robot, human, "exact", SimConfig(stop_distance_m=0.07))
    variants = [
        pictures.animation_inputs(lay, c, 1, opts),
        pictures.animation_inputs(lay, other_cfg, 0, opts),
        pictures.animation_inputs(lay, c, 0, pictures.AnimationOptions(suffix=".mp4")),
        pictures.animation_inputs(layouts["easy"], c, 0, opts),
    ]
    assert len({base} | {cache.inputs_digest(v) for v in variants}) == 1 + len(variants)


def test_sidecar_from_elsewhere_is_not_trusted(tmp_path):
    pic = tmp_path / "p.gif"
    pic.write_bytes(b"GIF89a...")
    cache.record(pic, "abc", {"x": 1})
    assert cache.is_fresh(pic, "abc") and not cache.is_fresh(pic, "abd")
    cache.sidecar_path(pic).write_text("not json")
    assert not cache.is_fresh(pic, "abc")


def test_worker_processes_draw_each_condition_once(experiment, tmp_path):
    spec, _ = experiment
    spec.write_text(
        spec.read_text().replace(
            'robots = ["task-oriented"]', 'robots = ["task-oriented", "supportive"]'
        )
    )
    out = tmp_path / "out"
    out.mkdir()
    first = draw(spec, out, jobs=2)
    names = sorted(p.name for p in first.written)
    assert names == [
        "episode_tiny_supportive.gif",
        "episode_tiny_task-oriented.gif",
    ]
    for p in first.written:
        assert cache.sidecar_path(p).is_file()
    assert sorted(p.name for p in draw(spec, out, jobs=2).cached) == names


def test_animations_of_conditions_no_longer_run_are_removed(experiment, tmp_path):
    """Issue 27: an old condition's animation never sits beside the new ones (a file changed
    since it was drawn is not ours to remove)."""
    spec, _ = experiment
    two = spec.read_text().replace(
        'robots = ["task-oriented"]', 'robots = ["task-oriented", "supportive"]'
    )
    spec.write_text(two)
    out = tmp_path / "out"
    out.mkdir()
    draw(spec, out)
    old = out / "episode_tiny_supportive.gif"
    assert old.is_file() and cache.sidecar_path(old).is_file()
    spec.write_text(two.replace('"task-oriented", "supportive"', '"task-oriented"'))
    report = draw(spec, out)
    assert report.removed == [old] and not old.exists() and not cache.sidecar_path(old).exists()
    assert (out / "episode_tiny_task-oriented.gif").is_file()
    spec.write_text(two)
    draw(spec, out)
    old.write_bytes(old.read_bytes() + b"edited by hand")
    spec.write_text(two.replace('"task-oriented", "supportive"', '"task-oriented"'))
    assert draw(spec, out).removed == [] and old.is_file()


def test_a_runs_step_log_is_the_episode_simulated_again():
    """The animated run keeps its step log (issue 28): the same entries as the episode
    simulated again with a step log, and the same results row as the run without one."""
    from sharedtable.experiments.runner import STEP_LOG_KEY, WALL_CLOCK_COLUMNS, execute_run
    from sharedtable.experiments.spec import Run
    from sharedtable.runs import make_episode

    exp = load_experiment("paper")
    c = next(c for c in exp.conditions() if c.label == "hard/task-oriented")
    run = Run(c, 3)
    logged = execute_run(run, "paper", log_runs=frozenset({run.run_id}))
    plain = execute_run(run, "paper")
    packed = logged.pop(STEP_LOG_KEY)
    assert STEP_LOG_KEY not in plain
    for key in WALL_CLOCK_COLUMNS:
        logged.pop(key), plain.pop(key)
    assert logged == plain and plain["safety_stops"] > 0  # a stop in the picture
    world, _ = make_episode(c.load_layout(), seed=3, log_steps=True, **c.episode_options())
    entries = packed.entries()
    assert len(entries) == len(packed) == len(world.steps) > 500
    assert entries == world.steps
    assert [type(v) for v in entries[-1].values()] == [type(v) for v in world.steps[-1].values()]
    assert entries[-1]["t"] == pytest.approx(plain["task_time_s"], abs=0.05)


def test_reproduce_animates_the_runs_step_logs_without_simulating(
    experiment, tmp_path, monkeypatch
):
    """``reproduce``'s runs keep the pictured runs' step logs and the animations draw them:
    no episode is simulated again, and the file is the one a fresh simulation draws."""
    import sharedtable.runs
    from sharedtable.experiments.runner import run_experiment

    spec, _ = experiment
    spec.write_text(spec.read_text().replace("runs = 1", "runs = 2"))
    exp = load_experiment(spec)
    wanted = pictures.pictured_runs(exp)
    assert wanted == {r.run_id for r in exp.runs() if r.seed == exp.first_seed}
    out = tmp_path / "out"
    report = run_experiment(exp, out, progress=False, log_runs=wanted)
    assert set(report.step_logs) == wanted and report.executed == 2
    assert not any(c.startswith("_") for c in report.results.columns)  # not stored

    def boom(*a, **k):
        raise AssertionError("simulated again")

    monkeypatch.setattr(sharedtable.runs, "make_episode", boom)
    with pictures.Animations(exp, out, step_logs=report.step_logs) as anims:
        done = pictures.PicturesReport()
        anims.finish(_NoBar(), done)
    gif = out / "episode_tiny_task-oriented.gif"
    assert done.written == [gif]
    monkeypatch.undo()
    again = tmp_path / "again"
    again.mkdir()
    assert draw(spec, again).written == [again / gif.name]  # simulated again, same inputs
    assert gif.read_bytes() == (again / gif.name).read_bytes()
    assert json.loads(cache.sidecar_path(gif).read_text()) == json.loads(
        cache.sidecar_path(again / gif.name).read_text()
    )


def test_no_step_log_is_kept_for_an_engine_that_films_itself():
    pytest.importorskip("mujoco")
    exp = load_experiment("paper", engine="mujoco")
    assert pictures.pictured_runs(exp) == frozenset()


class _NoBar:
    def add_task(self, *a, **k):
        return 0

    def advance(self, *a, **k):
        pass


def test_every_drawing_option_and_the_code_are_in_the_key(layouts, monkeypatch):
    """The animation's cache key changes with each drawing option and with the package's
    code (issue 28 changed how frames are drawn: old files must be drawn again)."""
    import sharedtable.provenance as provenance
    from sharedtable.experiments.spec import Agent, Condition
    from sharedtable.sim.config import SimConfig

    lay = layouts["fig2"]
    c = Condition("fig2", Agent("supportive", "supportive"), Agent("closest", "closest"), "exact",
                  SimConfig())  # fmt: skip
    opts = pictures.AnimationOptions()

    def key(options=opts):
        return cache.inputs_digest(pictures.animation_inputs(lay, c, 0, options))

    base = key()
    changed = {"fps": 10.0, "speed": 1.0, "max_frames": 100, "width_px": 480, "suffix": ".mp4"}
    keys = {key(dataclasses.replace(opts, **{k: v})) for k, v in changed.items()}
    assert len(keys) == len(changed) and base not in keys
    monkeypatch.setattr(provenance, "code_fingerprint", lambda: "edited")
    edited_sim = key()
    assert edited_sim != base
    monkeypatch.setattr(cache, "drawing_digest", lambda: "edited")  # the drawing code
    assert key() not in (base, edited_sim)
