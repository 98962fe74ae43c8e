import numpy as np
import pytest
from PIL import Image

from sharedtable.cli import run


def call(capsys, *args):
    code = run(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def no_simulation(monkeypatch):
    """Make any simulation fail loudly: a bad input must be refused before the episode runs."""
    import sharedtable.sim.world as world

    def boom(*a, **k):
        raise AssertionError("the episode ran before the input was checked")

    monkeypatch.setattr(world, "simulate_episode", boom)


def test_render_gif_and_overwrite(capsys, tmp_path):
    out = tmp_path / "fig2.gif"
    args = ("render", "fig2", "--robot", "task-oriented", "--out", str(out), "--stride", "80")
    code, stdout, err = call(capsys, *args)
    assert code == 0 and stdout.startswith(f"wrote {out}") and stdout.count("\n") == 1
    assert "error" not in err
    with Image.open(out) as im:
        assert im.n_frames > 1 and im.size == (480, 480)
    code, _, err = call(capsys, *args)
    assert code == 2 and err.startswith("error:") and "--force" in err
    code, _, _ = call(capsys, *args, "--force")
    assert code == 0


def test_render_mp4(capsys, tmp_path):
    import imageio_ffmpeg

    out = tmp_path / "fig2.mp4"
    code, stdout, _ = call(capsys, "render", "fig2", "-o", str(out), "--stride", "30")
    assert code == 0 and "wrote" in stdout
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    frames = [np.frombuffer(f, np.uint8) for f in reader]
    assert tuple(meta["size"]) == (480, 480) and len(frames) > 5


def test_render_png(capsys, tmp_path):
    out = tmp_path / "easy.png"
    code, _, _ = call(capsys, "render", "easy", "--out", str(out))
    assert code == 0
    with Image.open(out) as im:
        assert im.format == "PNG"


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--fps", "nan"], "fps"),
        (["--fps", "1e-9"], "fps"),
        (["--fps", "inf"], "fps"),
        (["--fps", "500"], "fps"),
        (["--speed", "nan"], "speed"),
        (["--speed", "0"], "speed"),
        (["--stride", "-1"], "stride"),
        (["--seed", "-3"], "seed"),
    ],
)
def test_bad_numbers_are_refused_before_simulating(capsys, tmp_path, no_simulation, extra, message):
    out = tmp_path / "x.gif"
    code, stdout, err = call(capsys, "render", "fig2", "--out", str(out), *extra)
    assert code == 2 and err.startswith("error:") and message in err, err
    assert err.count("\n") == 1 and "Traceback" not in err and stdout == ""
    assert not out.exists()


def test_bad_output_paths_are_refused_before_simulating(capsys, tmp_path, no_simulation):
    (tmp_path / "folder.gif").mkdir()
    (tmp_path / "old.gif").write_bytes(b"keep me")
    cases = {
        tmp_path / "missing" / "x.gif": "does not exist",
        tmp_path / "folder.gif": "is a folder",
        tmp_path / "old.gif": "--force",
        tmp_path / "x.avi": "suffix",
    }
    for out, message in cases.items():
        code, _, err = call(capsys, "render", "fig2", "--out", str(out))
        assert code == 2 and err.startswith("error:") and message in err, (out, err)
        assert err.count("\n") == 1
    assert (tmp_path / "old.gif").read_bytes() == b"keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["folder.gif", "old.gif"]


def test_render_bad_names(capsys, tmp_path):
    code, _, err = call(capsys, "render", "nope", "--out", str(tmp_path / "x.gif"))
    assert code == 2 and err.startswith("error:")
    code, _, err = call(
        capsys, "render", "fig2", "--planner", "bad", "--out", str(tmp_path / "y.gif")
    )
    assert code == 2 and err.startswith("error:")
    assert not list(tmp_path.iterdir())


def test_progress_goes_to_stderr_only(capsys, tmp_path, monkeypatch):
    from rich.console import Console

    monkeypatch.setattr(Console, "is_terminal", property(lambda self: True))
    out = tmp_path / "p.gif"
    code, stdout, err = call(capsys, "render", "fig2", "--out", str(out), "--stride", "60")
    assert code == 0
    assert stdout.startswith("wrote") and stdout.count("\n") == 1  # the result only
    assert "simulating fig2" in err and "drawing p.gif" in err
