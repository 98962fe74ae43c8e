import math

import numpy as np
import pytest
from PIL import Image
from viz_helpers import gif_durations, gif_frames, rgb

from sharedtable.errors import SharedTableError
from sharedtable.outputs import output_file
from sharedtable.viz import animation, encode
from sharedtable.viz.frames import Caption


@pytest.fixture(scope="module")
def fig2_frames(fig2_episode, fig2_renderer):
    """The fig2 episode's frames at the default playback (RGB PIL images)."""
    _, world = fig2_episode
    steps = world.steps
    idx = animation.frame_indices(len(steps), animation.playback_stride(steps))
    return animation.render_frames(fig2_renderer, steps, idx, "fig2")


def quantized(frames):
    pal = encode.gif_palette(frames)
    return pal, [rgb(f.quantize(palette=pal, dither=Image.Dither.NONE)) for f in frames]


def test_gif_round_trip_shows_every_frame_exactly(fig2_frames, tmp_path):
    frames = fig2_frames[:30]
    pal, expected = quantized(frames)
    w = encode.GifWriter(tmp_path / "a.gif", 15, frames[0].size, pal)
    for f in frames:
        w.write(f)
    path = w.close()
    decoded = gif_frames(path)
    # identical consecutive frames are merged, so compare against the distinct ones
    distinct = [
        e for k, e in enumerate(expected) if k == 0 or not np.array_equal(e, expected[k - 1])
    ]
    assert len(decoded) == len(distinct) == w.frames_written
    for got, want in zip(decoded, distinct, strict=True):
        assert np.array_equal(got, want)


def test_the_palette_keeps_the_frames_colours(fig2_frames):
    """The 64 colours, chosen from 8 frames, show every frame of the episode close to its
    true colours: Pillow's octree gives a mean error of about 1.4 levels (of 255, the worst
    channel) with 0.2 % of the pixels off by more than 24 on easy and hard (median cut, used
    before: 1.8-4.0 levels and 0.7-0.8 %, a block under the zone visibly off in hue)."""
    picks = animation.palette_samples([Caption()] * len(fig2_frames))
    pal = encode.gif_palette([fig2_frames[k] for k in picks])
    errors = []
    for f in fig2_frames[::3]:
        shown = rgb(f.quantize(palette=pal, dither=Image.Dither.NONE)).astype(int)
        errors.append(np.abs(shown - np.asarray(f, dtype=int)).max(axis=2))
    err = np.stack(errors)
    assert err.mean() < 2.0
    assert (err > 24).mean() < 0.004


def test_identical_frames_lengthen_the_previous_delay(fig2_frames, tmp_path):
    a, b = fig2_frames[0], fig2_frames[10]
    w = encode.GifWriter(tmp_path / "d.gif", 10, a.size, encode.gif_palette([a, b]))
    for f in (a, a, a, b):
        w.write(f)
    w.close()
    assert gif_durations(tmp_path / "d.gif") == [300, 100]


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_a_repeated_frame_is_the_frame_again(fig2_frames, tmp_path, suffix):
    a, b = fig2_frames[0], fig2_frames[10]
    out = tmp_path / f"rep{suffix}"
    w = encode.open_writer(out, 10, a.size, [a, b])
    with pytest.raises(SharedTableError, match="none written yet"):
        w.repeat()
    w.write(a)
    w.repeat()
    w.repeat()
    w.write(b)
    w.close()
    if suffix == ".gif":
        assert gif_durations(out) == [300, 100]  # as three writes of the same frame
        return
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(out))
    next(reader)
    assert len(list(reader)) == 4


def test_gif_delays_keep_the_frame_rate(fig2_frames, tmp_path):
    frames = fig2_frames[:15]
    w = encode.GifWriter(tmp_path / "r.gif", 15, frames[0].size, encode.gif_palette(frames))
    for f in frames:
        w.write(f)
    w.close()
    total_ms = sum(gif_durations(tmp_path / "r.gif"))
    assert total_ms == 1000  # 15 frames at 15 fps, centisecond delays rounded cumulatively


def test_gif_size_bound(fig2_episode, tmp_path):
    """Delta frames must pay off.

    A palette GIF that stores every 480 px frame whole costs 6-8 % of the raw 8-bit frames
    for these pictures (measured on fig2, easy and hard); storing only the changed pixels
    costs 2-2.5 %. The bound, 4 %, fails if the delta encoding is lost.
    """
    lay, world = fig2_episode
    path = animation.animate_episode(lay, world.steps, tmp_path / "f.gif", config=world.config)
    with Image.open(path) as im:
        w, h = im.size
        n = im.n_frames
    assert path.stat().st_size <= 0.04 * n * w * h


def test_partial_file_until_close(fig2_frames, tmp_path):
    out = tmp_path / "p.gif"
    w = encode.GifWriter(out, 15, fig2_frames[0].size, encode.gif_palette(fig2_frames[:2]))
    w.write(fig2_frames[0])
    assert not out.exists() and encode.partial_path(out).exists()
    w.abort()
    assert not out.exists() and not encode.partial_path(out).exists()


@pytest.mark.parametrize("suffix", [".mp4", ".webm"])
def test_video_is_written_and_readable(fig2_frames, tmp_path, suffix):
    import imageio_ffmpeg

    frames = fig2_frames[:12]
    out = tmp_path / f"v{suffix}"
    w = encode.open_writer(out, 15, frames[0].size, frames[:2])
    for f in frames:
        w.write(f)
    w.close()
    assert out.exists() and not encode.partial_path(out).exists()
    reader = imageio_ffmpeg.read_frames(str(out))
    meta = reader.__next__()
    assert tuple(meta["size"]) == frames[0].size
    decoded = [
        np.frombuffer(b, np.uint8).reshape(frames[0].size[1], frames[0].size[0], 3) for b in reader
    ]
    assert len(decoded) == len(frames)
    for got, want in zip(decoded, frames, strict=True):  # lossy, but the same picture
        assert np.abs(got.astype(int) - rgb(want)).mean() < 6


@pytest.mark.parametrize("fps", [float("nan"), float("inf"), 1e-9, 0.0, -5.0, 51.0, "fast"])
def test_bad_fps(fps):
    with pytest.raises(SharedTableError, match="fps"):
        encode.check_fps(fps)


@pytest.mark.parametrize("fps", [1, 15, 50.0])
def test_good_fps(fps):
    assert math.isclose(encode.check_fps(fps), float(fps))


def test_output_file_checks(tmp_path):
    (tmp_path / "here.gif").write_bytes(b"x")
    (tmp_path / "folder.gif").mkdir()
    (tmp_path / "file").write_text("")
    cases = {
        tmp_path / "missing" / "a.gif": "does not exist",
        tmp_path / "folder.gif": "is a folder",
        tmp_path / "here.gif": "--force",
        tmp_path / "file" / "a.gif": "not a folder",
    }
    for path, message in cases.items():
        with pytest.raises(SharedTableError, match=message):
            output_file(path)
    assert output_file(tmp_path / "here.gif", force=True)
    assert output_file(tmp_path / "new.gif")


def test_unknown_suffix_and_missing_ffmpeg(tmp_path, monkeypatch):
    with pytest.raises(SharedTableError, match="suffix"):
        encode.check_animation_path(tmp_path / "x.avi")
    import imageio_ffmpeg

    def no_ffmpeg():
        raise RuntimeError("no ffmpeg")

    monkeypatch.setattr(imageio_ffmpeg, "get_ffmpeg_exe", no_ffmpeg)
    with pytest.raises(SharedTableError, match="imageio-ffmpeg"):
        encode.check_animation_path(tmp_path / "x.mp4")
    assert encode.check_animation_path(tmp_path / "x.gif").suffix == ".gif"


def test_a_palette_of_more_colours_than_a_gif_frame_uses_is_refused(tmp_path):
    """Index GIF_COLORS is the transparent one: a palette reaching it would show holes."""
    pal = Image.new("P", (1, 1))
    pal.putpalette(list(range(256)) * 3)
    with pytest.raises(SharedTableError, match="at most 64 colours"):
        encode.GifWriter(tmp_path / "p.gif", 15, (16, 16), pal)
    assert not list(tmp_path.iterdir())  # nothing opened
