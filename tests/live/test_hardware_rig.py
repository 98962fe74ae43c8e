"""The lab's rig without the lab: a device camera (a fake OpenCV capture showing a rendered
table), the UR5 model in real time, the terminal's turn signal; and the pacers."""

import io

import numpy as np
import pytest

cv2 = pytest.importorskip("cv2")
pytest.importorskip("scipy")

from sharedtable.board import Cell  # noqa: E402
from sharedtable.errors import SharedTableError  # noqa: E402
from sharedtable.layout import load_layout  # noqa: E402
from sharedtable.live.cameras import open_camera  # noqa: E402
from sharedtable.live.pacing import ManualPacer, RealTimePacer  # noqa: E402
from sharedtable.live.rig import hardware_rig  # noqa: E402
from sharedtable.live.station import TerminalDisplay  # noqa: E402
from sharedtable.live.synthetic_camera import SyntheticCamera, TableSnapshot  # noqa: E402
from sharedtable.perception.calibration import calibrate  # noqa: E402
from sharedtable.robots.base import ManualClock  # noqa: E402


class RenderedCapture:
    """A cv2.VideoCapture stand-in whose frames are a synthetic camera's."""

    def __init__(self, camera: SyntheticCamera):
        self.camera = camera

    def isOpened(self):  # noqa: N802 (OpenCV's name)
        return True

    def set(self, prop, value):
        return True

    def get(self, prop):
        w, h = self.camera.resolution
        return {cv2.CAP_PROP_FRAME_WIDTH: w, cv2.CAP_PROP_FRAME_HEIGHT: h}.get(prop, 0.0)

    def read(self):
        return True, self.camera.read().image

    def release(self):
        pass


def _rig(board, layout):
    g = layout.geometry
    synthetic = SyntheticCamera(lambda: TableSnapshot(board), g, np.random.default_rng(3))
    calibration = calibrate(synthetic.empty_image(), g)
    camera = open_camera("0", capture_factory=lambda i: RenderedCapture(synthetic))
    rig = hardware_rig(
        layout,
        camera=camera,
        calibration=calibration,
        backend="ur5-kinematic",
        display=TerminalDisplay(io.StringIO()),
    )
    rig.engine.start_timeout_s = 2.0
    return rig


def test_the_lab_rig_homes_the_robot_and_checks_the_table():
    easy = load_layout("easy")
    rig = _rig(easy.state, easy)
    assert rig.engine.reset() == easy.state
    assert rig.backend.name == "ur5-kinematic" and rig.table is None
    assert rig.engine.frames >= rig.engine.filter.k
    rig.close()


def test_the_lab_rig_refuses_a_table_set_up_wrongly():
    easy = load_layout("easy")
    wrong = easy.state.moved("R1", Cell.parse("C3"))
    rig = _rig(wrong, easy)
    with pytest.raises(SharedTableError, match="block R1 at C3, not E3"):
        rig.engine.reset()
    rig.close()


def test_the_sim_backend_is_not_a_lab_robot():
    easy = load_layout("easy")
    with pytest.raises(SharedTableError, match="simulated table's"):
        hardware_rig(easy, camera=None, calibration=None, backend="sim")


def test_the_terminal_signals_each_turn():
    out = io.StringIO()
    display = TerminalDisplay(out)
    display.signal_turn(3)
    assert out.getvalue() == "turn 3: go\n" and display.scans() == []


def test_pacers_hold_the_frame_period():
    clock = ManualClock(5.0)
    pacer = ManualPacer(clock, 30.0)
    for _ in range(300):
        pacer.wait()
    assert clock() == pytest.approx(5.0 + 10.0, abs=1e-9)  # no drift over 300 frames
    now, slept = [0.0], []

    def sleep(dt):
        slept.append(dt)
        now[0] += dt

    rt = RealTimePacer(10.0, clock=lambda: now[0], sleep=sleep)
    rt.wait()  # the first frame is due at once
    now[0] += 0.03  # 30 ms of work
    rt.wait()
    assert slept == [pytest.approx(0.07)]
    now[0] += 0.25  # a late loop does not burst to catch up
    rt.wait()
    rt.wait()
    assert slept[-1] == pytest.approx(0.1)
