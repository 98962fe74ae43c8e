"""The live engine as an engine of the turn kernel: registry, protocol, reset, limits, log."""

import numpy as np
import pytest

pytest.importorskip("cv2")
pytest.importorskip("scipy")

from sharedtable.actions import IDLE  # noqa: E402
from sharedtable.board import Cell, Slot  # noqa: E402
from sharedtable.errors import SharedTableError  # noqa: E402
from sharedtable.kernel import ENGINES, Engine, make_engine  # noqa: E402
from sharedtable.layout import load_layout  # noqa: E402
from sharedtable.live.engine import LiveEngine  # noqa: E402
from sharedtable.live.frame_log import FrameLog, read_frame_log  # noqa: E402
from sharedtable.live.observer import TableObserver  # noqa: E402
from sharedtable.live.pacing import ManualPacer  # noqa: E402
from sharedtable.live.rig import run_trial, synthetic_rig  # noqa: E402
from sharedtable.live.sim_arm import SimArm  # noqa: E402
from sharedtable.live.sim_table import SimTable  # noqa: E402
from sharedtable.live.synthetic_camera import SyntheticCamera, TableSnapshot  # noqa: E402
from sharedtable.perception.calibration import calibrate  # noqa: E402
from sharedtable.robots.base import ManualClock  # noqa: E402


@pytest.fixture(scope="module")
def fig2():
    return load_layout("fig2")


def test_the_live_engine_is_registered_lazily_and_is_an_engine(fig2):
    assert "live" in ENGINES
    rig = synthetic_rig(fig2, human="closest")
    assert isinstance(rig.engine, LiveEngine) and isinstance(rig.engine, Engine)
    assert rig.engine.timed and rig.engine.name == "live"


def test_a_person_acts_one_trial_per_engine_and_reset_comes_first(fig2):
    engine = synthetic_rig(fig2, human="closest").engine
    with pytest.raises(SharedTableError, match="reset the live engine"):
        engine.step(IDLE, None)
    board = engine.reset()
    assert board == fig2.state and engine.time_s == 0.0
    with pytest.raises(SharedTableError, match="human is a person"):
        engine.step(IDLE, IDLE)
    with pytest.raises(SharedTableError, match="one trial"):
        engine.reset()


def test_reset_refuses_a_table_that_is_not_the_layout(fig2):
    clock = ManualClock()
    table = SimTable(fig2, clock, human="closest")
    wrong = fig2.state.moved("1", Cell.parse("A1"))  # block 1 is not where the layout says
    g = fig2.geometry
    camera = SyntheticCamera(lambda: TableSnapshot(wrong), g, np.random.default_rng(0))
    engine = make_engine(
        "live",
        fig2,
        camera=camera,
        arm=SimArm(table),
        observer=TableObserver(calibrate(camera.empty_image(), g), g),
        display=table,
        clock=clock,
        pacer=ManualPacer(clock, 30.0),
        start_timeout_s=1.0,
    )
    with pytest.raises(
        SharedTableError, match="does not see layout 'fig2' on the table: block 1 at A1, not C6"
    ):
        engine.reset()


def test_the_time_limit_fails_the_trial(fig2):
    rig = synthetic_rig(fig2, human="closest", max_trial_s=2.0)
    episode = run_trial(rig, "task-oriented")
    assert episode.metrics.failed and not episode.metrics.all_placed
    assert episode.turns[-1].failed and episode.turns[-1].end_s == pytest.approx(2.0, abs=0.05)


def test_the_frame_log_replays_to_the_final_board(fig2, tmp_path):
    path = tmp_path / "frames.jsonl"
    log = FrameLog(path, {"layout": "fig2", "board": fig2.state.to_dict()})
    rig = synthetic_rig(fig2, human="closest", frame_loss=0.1, frame_log=log, seed=4)
    episode = run_trial(rig, "supportive", seed=4)
    assert log.close() == path
    header, frames = read_frame_log(path)
    board = type(fig2.state).from_dict(header["board"])
    for entry in frames:
        for m in entry.get("moves", []):
            src = Slot.parse(m["from"]) if m["from"].startswith("S") else Cell.parse(m["from"])
            assert board.block(m["block"]).location == src
            dst = Slot.parse(m["to"]) if m["to"].startswith("S") else Cell.parse(m["to"])
            board = board.moved(m["block"], dst)
    assert board == episode.final_state and board.done()
    lost = [e for e in frames if e.get("lost")]
    assert len(lost) == rig.engine.frames_lost > 0
    assert sum("frame" in e for e in frames) == rig.engine.frames + rig.engine.frames_lost
    starts = [e["turn_start"] for e in frames if "turn_start" in e]
    ends = [e for e in frames if "turn_end" in e]
    assert [e["turn_end"] for e in ends] == starts
    assert [e["robot_done"] for e in ends] == [t.robot_done for t in episode.turns]
    assert starts == list(range(1, episode.metrics.turns + 1))
    setup = [e for e in frames if e.get("turn") == 0]  # homing and the table's check
    assert len(setup) >= rig.engine.filter.k and all("frame" in e for e in setup)


def test_a_failed_trial_keeps_its_partial_log(tmp_path):
    path = tmp_path / "frames.jsonl"
    log = FrameLog(path, {"layout": "fig2"})
    log.write({"frame": 0})
    kept = log.close(ok=False)
    assert kept.name == "frames.jsonl.partial" and not path.exists()
    assert len(kept.read_text().splitlines()) == 2
