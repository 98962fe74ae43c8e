"""The overhead camera's frames for the experimenter's page (live/frame_feed.py): downscaled
JPEGs of the newest frame only, published from a thread of their own, never after ``close``,
and a failure that never reaches the trial."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

cv2 = pytest.importorskip("cv2")

from sharedtable.live.cameras import Frame  # noqa: E402
from sharedtable.live.frame_feed import OverheadFrames, overhead_jpeg  # noqa: E402
from sharedtable.live.progress import LiveFrame  # noqa: E402


def _frame(value: int, t_s: float, shape=(480, 640, 3)) -> LiveFrame:
    image = np.full(shape, value, np.uint8)
    return LiveFrame(Frame(image, round(t_s * 30), t_s), t_s, 1, None, None, None, False)


def _decode(jpeg: bytes) -> np.ndarray:
    return cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)


def test_a_frame_is_downscaled_to_its_width_keeping_its_aspect_and_its_picture():
    rng = np.random.default_rng(3)
    image = np.zeros((480, 640, 3), np.uint8)
    image[:240] = (255, 0, 0)  # the top half blue (BGR)
    image[240:, :, 1] = rng.integers(100, 140, (240, 640), dtype=np.uint8)  # noisy green
    jpeg = overhead_jpeg(image)
    shown = _decode(jpeg)
    assert jpeg[:2] == b"\xff\xd8" and shown.shape == (240, 320, 3)
    assert shown[60, 160, 0] > 240 and shown[60, 160, 1:].max() < 15
    assert abs(float(shown[180:, :, 1].mean()) - float(image[240:, :, 1].mean())) < 3
    assert len(jpeg) < 20_000  # small enough to poll once a second
    small = np.zeros((90, 160, 3), np.uint8)  # never upscaled
    assert _decode(overhead_jpeg(small)).shape == (90, 160, 3)
    assert _decode(overhead_jpeg(image, width_px=100)).shape == (75, 100, 3)
    with pytest.raises(ValueError, match="quality in 0-100"):
        OverheadFrames(lambda jpeg, t_s: None, quality=101)


def test_only_the_newest_frame_is_published_and_only_once():
    published: list[tuple[np.ndarray, float]] = []
    frames = OverheadFrames(lambda jpeg, t_s: published.append((_decode(jpeg), t_s)))
    assert frames.publish_newest() is False  # nothing yet
    for k, value in enumerate((10, 120, 200)):
        frames.on_frame(_frame(value, 0.5 * k))
    assert frames.publish_newest() is True and frames.publish_newest() is False
    assert len(published) == 1 and published[0][1] == 1.0
    assert abs(float(published[0][0].mean()) - 200) < 2  # the last frame's picture
    taken = _frame(50, 2.0)
    frames.on_frame(taken)
    taken.frame.image[:] = 255  # the camera reuses its buffer: the kept copy is unchanged
    frames.publish_newest()
    assert abs(float(published[1][0].mean()) - 50) < 2 and frames.published == 2


def test_the_thread_publishes_until_closed_and_nothing_after():
    published: list[float] = []
    came = threading.Event()

    def publish(jpeg: bytes, t_s: float) -> None:
        published.append(t_s)
        came.set()

    frames = OverheadFrames(publish, interval_s=0.01).start()
    frames.on_frame(_frame(90, 1.5))
    assert came.wait(30), "the thread published nothing"
    frames.close()
    frames.on_frame(_frame(90, 2.5))  # after close: kept, never published by the thread
    time.sleep(0.05)
    assert published == [1.5]
    frames.close()  # twice is fine


def test_a_failed_publication_is_logged_and_the_trial_goes_on(caplog):
    def refuse(jpeg: bytes, t_s: float) -> None:
        raise OSError("the disk is full")

    frames = OverheadFrames(refuse, interval_s=0.01)
    frames.on_frame(_frame(10, 0.1))
    frames._publish_logged()  # what the thread calls: no exception
    assert "the overhead frame was not published (the disk is full)" in caplog.text
    assert frames.published == 0
