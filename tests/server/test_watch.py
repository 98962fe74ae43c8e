"""The experimenter's view of a running live trial: ``GET /api/participants/{id}/live``
returns the newest progress row the live loop published, behind the experimenter's
credentials, and the lab participant's page carries the view (nonce'd scripts only)."""

from __future__ import annotations

import json
import re
from datetime import UTC, datetime, timedelta

import numpy as np
from server_helpers import enrol, staff_post

from sharedtable.layout import load_layout
from sharedtable.trials.progress import ProgressPublisher, board_cells, snapshot

ARM = {"segments": [[[0.0, 0.39], [0.2, 0.3]], [[0.2, 0.3], [0.1, 0.1]]], "radii": [0.035] * 2}


def _publisher(client, p: dict, k: int, ago_s: float = 0.0) -> ProgressPublisher:
    publisher = ProgressPublisher.for_trial(client.app.state.db, p["code"], k)
    publisher.clock = lambda: datetime.now(UTC) - timedelta(seconds=ago_s)
    return publisher


def test_the_route_returns_null_then_the_newest_run_as_it_goes(client):
    p = enrol(client)
    url = f"/api/participants/{p['id']}/live"
    assert client.get(url).json() == {"progress": None}
    k = 1
    scenario = p["schedule"][k]["scenario"]
    lay = load_layout(scenario)
    publisher = _publisher(client, p, k)
    publisher.start(snapshot(lay.state, lay.geometry))
    first = client.get(url).json()["progress"]
    assert (first["trial"], first["status"], first["turn"], first["placed"]) == (2, "running", 0, 0)
    assert first["robot_mode"] == p["schedule"][k]["robot"] and first["scenario"] == scenario
    assert re.fullmatch(r"[A-Z]", first["letter"])
    assert first["arm"] is None and first["board"] == board_cells(lay.state, lay.geometry)
    publisher.publish(snapshot(lay.state, lay.geometry, 3, 21.25, 2, ARM | {"stopped": True}))
    now = client.get(url).json()["progress"]
    assert (now["turn"], now["time_s"], now["safety_stops"]) == (3, 21.25, 2)
    assert now["arm"] == ARM | {"stopped": True}
    assert 0 <= now["age_s"] < 30 and not now["quiet"]
    assert now["blocks"] == len(lay.state.blocks)
    publisher.end("interrupted", "stopped with Ctrl-C")
    ended = client.get(url).json()["progress"]
    assert (ended["status"], ended["reason"]) == ("interrupted", "stopped with Ctrl-C")
    assert ended["ended_at"] is not None and ended["turn"] == 3


def test_a_running_trial_not_heard_from_for_long_is_flagged_quiet(client):
    p = enrol(client)
    lay = load_layout(p["schedule"][0]["scenario"])
    _publisher(client, p, 0, ago_s=600.0).start(snapshot(lay.state, lay.geometry))
    progress = client.get(f"/api/participants/{p['id']}/live").json()["progress"]
    assert progress["quiet"] and 599 <= progress["age_s"] < 700


def test_the_route_needs_the_experimenters_credentials_and_a_participant(client):
    p = enrol(client)
    assert client.get("/api/participants/999999/live").status_code == 404
    assert "no participant with id 999999" in client.get("/api/participants/999999/live").text
    client.auth = None
    refused = client.get(f"/api/participants/{p['id']}/live")
    assert refused.status_code == 401 and "progress" not in refused.text


def test_the_camera_frame_is_served_while_the_run_runs_behind_the_credentials(client):
    import cv2

    from sharedtable.live.frame_feed import overhead_jpeg

    p = enrol(client)
    lay = load_layout(p["schedule"][0]["scenario"])
    publisher = _publisher(client, p, 0)
    frame_url = f"/api/participants/{p['id']}/live/frame"
    assert client.get(frame_url).status_code == 404  # no live trial yet
    publisher.start(snapshot(lay.state, lay.geometry))
    live = client.get(f"/api/participants/{p['id']}/live").json()["progress"]
    assert live["frame"] is None and client.get(frame_url).status_code == 404
    image = np.zeros((480, 640, 3), np.uint8)
    image[:, 320:] = (0, 0, 255)  # the right half red (BGR)
    publisher.publish_frame(overhead_jpeg(image), 3.25)
    live = client.get(f"/api/participants/{p['id']}/live").json()["progress"]
    assert live["frame"]["url"] == frame_url and live["frame"]["t_s"] == 3.25
    assert 0 <= live["frame"]["age_s"] < 30
    answer = client.get(frame_url)
    assert answer.headers["content-type"] == "image/jpeg"
    assert answer.headers["cache-control"] == "no-store"
    shown = cv2.imdecode(np.frombuffer(answer.content, np.uint8), cv2.IMREAD_COLOR)
    assert shown.shape == (240, 320, 3)
    assert shown[120, 40].max() < 20 and shown[120, 280, 2] > 230  # black left, red right
    credentials, client.auth = client.auth, None
    refused = client.get(frame_url)
    assert refused.status_code == 401 and refused.headers["content-type"] != "image/jpeg"
    client.auth = credentials
    publisher.end("finished")
    assert client.get(frame_url).status_code == 404
    assert client.get(f"/api/participants/{p['id']}/live").json()["progress"]["frame"] is None


def test_a_lab_participants_page_carries_the_view_and_a_browser_ones_does_not(client):
    p = enrol(client)
    page = client.get(f"/experimenter/participants/{p['id']}")
    assert page.status_code == 200
    html = page.text
    assert 'id="live-table"' in html and f"/api/participants/{p['id']}/live" in html
    assert 'id="live-frame"' in html  # the camera's frame, shown while a trial runs
    nonce = re.search(r"'nonce-([^']+)'", page.headers["content-security-policy"]).group(1)
    scripts = re.findall(r"<script([^>]*)>", html)
    assert len(scripts) == 2 and all(f'nonce="{nonce}"' in s for s in scripts)
    scenes = json.loads(re.search(r'id="live-scenes"[^>]*>(.*?)</script>', html, re.S).group(1))
    assert set(scenes) == {t["scenario"] for t in p["schedule"]}
    assert all(s["rows"] == 7 and s["cols"] == 15 for s in scenes.values())

    made = staff_post(client, "/experimenter/studies", {"name": "online", "trial_mode": "browser"})
    assert made.status_code == 200
    online = enrol(client, study="online")
    assert 'id="live-table"' not in client.get(f"/experimenter/participants/{online['id']}").text


def test_a_scenario_the_server_cannot_load_has_no_scene(client):
    from sharedtable.server.studies import add_participant, create_study
    from sharedtable.study.design import Design

    with client.app.state.db.write() as session:
        study = create_study(
            session, "rig", Design(scenarios=("easy", "bench-2")), rng=np.random.default_rng(1)
        )
        pid = add_participant(session, study).id
    html = client.get(f"/experimenter/participants/{pid}").text
    scenes = json.loads(re.search(r'id="live-scenes"[^>]*>(.*?)</script>', html, re.S).group(1))
    assert scenes["bench-2"] is None and scenes["easy"]["rows"] == 7
