"""The overhead camera's frames for the experimenter's page (``sharedtable live --db``).

:class:`OverheadFrames` takes every frame the live loop hands to ``on_frame`` but only keeps
the newest (a copy of its image: no encoding, no database in the frame period, so the safety
path's timing does not change). A background thread wakes every ``interval_s`` and, if a
newer frame came, encodes it as a small JPEG (:func:`overhead_jpeg`) and publishes it
(:meth:`~sharedtable.trials.progress.ProgressPublisher.publish_frame`). :meth:`close` stops
the thread, waiting for a write in progress, before the run's ending is written (which deletes
the row's frame).
"""

from __future__ import annotations

import logging
import threading
from collections.abc import Callable

import numpy as np

from sharedtable.live.progress import LiveFrame

log = logging.getLogger(__name__)

FRAME_INTERVAL_S = 1.0
"""[s] how often a frame is published (the experimenter's page polls once a second)."""
FRAME_WIDTH_PX = 320
"""[px] the published frame's width (its height keeps the camera's aspect ratio)."""
JPEG_QUALITY = 70
"""The published frame's JPEG quality (OpenCV's 0-100; 70: about 10-20 KB at 320 x 240)."""


def overhead_jpeg(
    image_bgr: np.ndarray, width_px: int = FRAME_WIDTH_PX, quality: int = JPEG_QUALITY
) -> bytes:
    """``image_bgr`` (uint8, height x width x 3) as a JPEG ``width_px`` wide (never wider
    than the image), its aspect ratio kept."""
    import cv2

    height, width = image_bgr.shape[:2]
    if width > width_px:
        size = (width_px, max(1, round(height * width_px / width)))
        image_bgr = cv2.resize(image_bgr, size, interpolation=cv2.INTER_AREA)
    ok, encoded = cv2.imencode(".jpg", image_bgr, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:  # pragma: no cover - OpenCV encodes any uint8 BGR image
        raise ValueError("OpenCV could not encode the frame as JPEG")
    return encoded.tobytes()


class OverheadFrames:
    """Publishes the newest overhead frame every ``interval_s`` (see the module docstring).

    Args:
        publish: called with ``(jpeg, t_s)``: the encoded frame and its time [s] on the trial
            clock (e.g. ``ProgressPublisher.publish_frame``).
        interval_s: [s] at most one frame per this period.
        width_px: [px] the published frame's width.
        quality: its JPEG quality (0-100).
    """

    def __init__(
        self,
        publish: Callable[[bytes, float], None],
        interval_s: float = FRAME_INTERVAL_S,
        width_px: int = FRAME_WIDTH_PX,
        quality: int = JPEG_QUALITY,
    ) -> None:
        if interval_s <= 0 or width_px <= 0 or not 0 <= quality <= 100:
            raise ValueError("interval_s and width_px must be positive, quality in 0-100")
        self.publish = publish
        self.interval_s = interval_s
        self.width_px = width_px
        self.quality = quality
        self.published = 0  # frames published
        self._lock = threading.Lock()
        self._newest: tuple[np.ndarray, float] | None = None  # not yet published
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def on_frame(self, frame: LiveFrame) -> None:
        """The live loop's frame callback: keep a copy of the newest image."""
        image = frame.frame.image.copy()
        with self._lock:
            self._newest = (image, frame.t_s)

    def publish_newest(self) -> bool:
        """Encode and publish the newest frame if one came since the last; True if so."""
        with self._lock:
            newest, self._newest = self._newest, None
        if newest is None:
            return False
        image, t_s = newest
        self.publish(overhead_jpeg(image, self.width_px, self.quality), t_s)
        self.published += 1
        return True

    def start(self) -> OverheadFrames:
        """Start the publishing thread (a daemon: it never keeps the process alive)."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="overhead-frames", daemon=True)
            self._thread.start()
        return self

    def close(self) -> None:
        """Stop the thread, waiting for a write in progress; nothing is published after."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
            self._thread = None

    def _run(self) -> None:
        while not self._stop.wait(self.interval_s):
            self._publish_logged()

    def _publish_logged(self) -> None:
        """Publish; an encoding failure is logged once per frame, never raised (the trial
        goes on; the publisher already skips a failed database write)."""
        try:
            self.publish_newest()
        except Exception as exc:  # noqa: BLE001 - a picture for the page never stops a trial
            log.warning("the overhead frame was not published (%s)", exc)
