"""The experimenter watches a live trial in headless Chromium (Playwright): the participant's
page is open before ``sharedtable live --db`` starts, and without a reload it shows the trial
appear, run turn by turn and finish, with the board drawn where the live loop saw it and the
overhead camera's newest frame beside it while the trial runs.

The live trial is the hardware-free loop (``--backend sim --camera synthetic``) in real time
(``--realtime``: the two turns of ``fig2`` take some 8 s), in its own process, writing into
the server's SQLite file. The ``browser`` and ``shots`` fixtures are in ``conftest.py``.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

import httpx
import pytest
from server_helpers import AUTH, STAFF, staff_post

from sharedtable.layout import load_layout

FRAME_SHOWN = """() => {  // the camera's frame as the page shows it, once one has loaded
  const img = document.getElementById("live-frame"), last = window.watchLast;
  if (!window.watchFrames || !img.complete || !last || last.status !== "running") return null;
  return {visible: !document.getElementById("live-camera").hidden,
          width: img.naturalWidth, height: img.naturalHeight};
}"""
FRAME_PIXELS = """() => {  // the shown frame's grey levels: their spread (max - min)
  const img = document.getElementById("live-frame"), canvas = document.createElement("canvas");
  canvas.width = img.naturalWidth; canvas.height = img.naturalHeight;
  const context = canvas.getContext("2d");
  context.drawImage(img, 0, 0);
  const data = context.getImageData(0, 0, canvas.width, canvas.height).data;
  let low = 255, high = 0;
  for (let i = 0; i < data.length; i += 4) {
    const grey = (data[i] + data[i + 1] + data[i + 2]) / 3;
    low = Math.min(low, grey); high = Math.max(high, grey);
  }
  return {spread: high - low};
}"""
POLL_S = 0.2  # [s] how often the test reads what the page shows
DEADLINE_S = 240.0  # [s] for the live trial to finish on a loaded machine


def _lab_participant(base: str) -> dict:
    """A participant of a lab study whose scenarios are fig2 and easy, consented on paper."""
    with httpx.Client(base_url=base, auth=AUTH, timeout=30) as client:
        made = staff_post(
            client, "/experimenter/studies", {"name": "lab", "scenarios": "fig2, easy"}
        )
        assert made.status_code == 303, made.text  # to the new study's page
        p = client.post("/api/participants", json={"study": "lab"}).json()
        assert client.post(f"/api/participants/{p['id']}/consent").status_code == 200
    return p


SYNTHETIC = ["--camera", "synthetic", "--backend", "sim", "--realtime", "--fps", "10"]
TWIN = ["--camera", "mujoco", "--backend", "mujoco"]


def _live(db: str, code: str, trial: int, table: list[str] = SYNTHETIC) -> subprocess.Popen:
    main = "import sys; from sharedtable.cli import main; sys.argv[0] = 'sharedtable'; main()"
    argv = ["live", "--layout", "fig2", "--robot", "task-oriented", *table, "--db", db]
    argv += ["--participant", code, "--trial", str(trial), "--quiet"]
    return subprocess.Popen(
        [sys.executable, "-c", main, *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )


def test_the_participants_page_shows_a_live_trial_as_it_runs(browser, server, shots):
    p = _lab_participant(server.url)
    conditions = [(t["robot"], t["scenario"]) for t in p["schedule"]]
    trial = conditions.index(("task-oriented", "fig2")) + 1
    page = browser.new_context(viewport={"width": 1100, "height": 1000}, **STAFF).new_page()
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(f"{server.url}/experimenter/participants/{p['id']}")
    page.wait_for_function("() => window.watchUpdates >= 1")
    assert "No live trial of this participant has run yet" in page.inner_text("#live-status")
    assert page.locator("#live-table").is_hidden()

    process = _live(server.db, p["code"], trial)
    seen: list[tuple[str, int]] = []
    camera: list[dict] = []  # the camera's frame as shown, while the trial ran
    deadline = time.monotonic() + DEADLINE_S
    try:
        while True:
            assert time.monotonic() < deadline, "the live trial did not finish in time"
            last = page.evaluate("window.watchLast")
            shown = page.evaluate(FRAME_SHOWN)
            if shown is not None:
                camera.append(shown)
            if last is not None and (not seen or seen[-1] != (last["status"], last["turn"])):
                seen.append((last["status"], last["turn"]))
                if last["status"] == "running" and last["turn"] == 1:
                    page.locator("#live").screenshot(path=shots / "experimenter-live-trial.png")
            if last is not None and last["status"] != "running":
                break
            time.sleep(POLL_S)
        out, err = process.communicate(timeout=120)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0, err.decode()
    assert seen[0] == ("running", 0) and seen[-1] == ("finished", 2), seen
    assert [turn for _, turn in seen] == sorted(turn for _, turn in seen)
    assert ("running", 1) in seen  # a turn in the middle, drawn while the trial ran

    status = page.inner_text("#live-status")
    assert f"Trial {trial} (" in status and "task-oriented / fig2): finished" in status
    facts = page.inner_text("#live-facts")
    lay = load_layout("fig2")
    assert f"Turn 2 · blocks placed {len(lay.state.blocks)} of {len(lay.state.blocks)}" in facts
    for b in lay.state.blocks:  # each block drawn at its destination's centre
        x, y = lay.geometry.location_xy(b.destination)
        transform = page.locator(f'#live-table g[data-block="{b.id}"]').get_attribute("transform")
        drawn = [float(v) for v in transform.removeprefix("translate(").rstrip(")").split(",")]
        assert abs(drawn[0] - x) < 1e-4 and abs(drawn[1] + y) < 1e-4, (b.id, transform)
    assert camera, "no camera frame was shown while the trial ran"
    wrong = [c for c in camera if not (c["visible"] and (c["width"], c["height"]) == (320, 240))]
    assert not wrong, wrong
    assert page.evaluate("window.watchFrames") >= 2  # a newer frame replaced the first
    assert page.locator("#live-camera").is_hidden()  # the run ended: its frame is deleted
    capsules = page.locator("#live-table line").count()
    assert capsules == 3 * 2  # band, edge and body of each of the planar robot's two links
    assert errors == []


@pytest.mark.slow
def test_the_twins_rendered_frames_appear_on_the_participants_page(browser, server, shots):
    """The MuJoCo twin's closed loop (``--camera mujoco --backend mujoco``) with ``--db``: the
    page shows the twin's rendered overhead frames while the trial runs (about a minute)."""
    if os.environ.get("SHAREDTABLE_REQUIRE_MUJOCO") != "1":
        pytest.importorskip("mujoco")
    p = _lab_participant(server.url)
    trial = [(t["robot"], t["scenario"]) for t in p["schedule"]].index(("task-oriented", "fig2"))
    page = browser.new_context(viewport={"width": 1100, "height": 1000}, **STAFF).new_page()
    page.goto(f"{server.url}/experimenter/participants/{p['id']}")
    page.wait_for_function("() => window.watchUpdates >= 1")
    process = _live(server.db, p["code"], trial + 1, TWIN)
    shown = None
    deadline = time.monotonic() + DEADLINE_S
    try:
        while shown is None and process.poll() is None:
            assert time.monotonic() < deadline, "no frame of the twin was shown in time"
            shown = page.evaluate(FRAME_SHOWN)
            time.sleep(POLL_S)
        if shown is not None:
            page.locator("#live").screenshot(path=shots / "experimenter-live-twin.png")
            pixels = page.evaluate(FRAME_PIXELS)
        out, err = process.communicate(timeout=DEADLINE_S)
    finally:
        if process.poll() is None:
            process.kill()
    assert process.returncode == 0, err.decode()
    assert shown == {"visible": True, "width": 320, "height": 240}, shown
    assert pixels["spread"] > 40  # a rendered scene, not a blank image
    page.wait_for_function("() => window.watchLast && window.watchLast.status !== 'running'")
    assert page.locator("#live-camera").is_hidden()
