// The experimenter's view of a live trial (sharedtable live --db): polls WATCH.url and draws
// the newest progress on the table of table.js (the perceived board, the robot's arm as its
// capsules on the table plane, its safety band red while the safety path holds it) and,
// while the trial runs, the overhead camera's newest frame (fetched only when it changed).
// Included in experimenter_participant.html after table.js (a Jinja include: no double braces
// in this file).
(() => {
  const scenes = JSON.parse(document.getElementById("live-scenes").textContent);
  const statusEl = document.getElementById("live-status");
  const factsEl = document.getElementById("live-facts");
  const placesEl = document.getElementById("live-places");
  const svg = document.getElementById("live-table");
  const cameraEl = document.getElementById("live-camera");
  const frameEl = document.getElementById("live-frame");
  const frameCaption = document.getElementById("live-frame-caption");
  const ENDED = {finished: "finished: every block placed", failed: "ended without every block placed",
    interrupted: "stopped before the end"};
  window.watchUpdates = 0;  // answers drawn (tests read these)
  window.watchLast = null;
  window.watchFrames = 0;  // camera frames loaded
  let table = null, shownScenario = null, capsules = null, failures = 0, shownFrame = null;
  frameEl.addEventListener("load", () => { window.watchFrames += 1; });

  function setText(node, text) { if (node.textContent !== text) node.textContent = text; }
  function fixed(value, decimals) {  // at most `decimals` decimals, trailing zeros dropped
    const text = Number(value).toFixed(decimals);
    return text.includes(".") ? text.replace(/\.?0+$/, "") : text;
  }

  // The robot's arm as capsules (segments [m] with radii [m]), band and body per segment.
  function drawCapsules(arm) {
    if (!capsules) {  // the band under the blocks (as the play page's), the arm above them
      capsules = {band: table.el("g", {}), body: table.el("g", {}, table.layers.armLayer)};
      svg.insertBefore(capsules.band, table.layers.blockLayer);
    }
    const C = table.colors;
    capsules.band.replaceChildren();
    capsules.body.replaceChildren();
    if (!arm) return;
    const scene = scenes[shownScenario];
    arm.segments.forEach(([[ax, ay], [bx, by]], i) => {
      const r = arm.radii[i];
      table.fit([[ax, ay], [bx, by]], r + scene.stop_distance_m);
      const line = {x1: ax, y1: -ay, x2: bx, y2: -by, "stroke-linecap": "round"};
      table.el("line", {...line, stroke: arm.stopped ? C.zone_stopped : C.zone_ok,
        "stroke-opacity": arm.stopped ? C.zone_stopped_alpha : C.zone_alpha,
        "stroke-width": 2 * (r + scene.stop_distance_m)}, capsules.band);
      table.el("line", {...line, stroke: arm.stopped ? C.zone_stopped : C.arm_edge,
        "stroke-width": 2 * r + 0.004}, capsules.body);
      table.el("line", {...line, stroke: C.robot_arm, "stroke-width": 2 * r}, capsules.body);
    });
  }

  function drawBoard(p) {
    const scene = scenes[p.scenario];
    svg.toggleAttribute("hidden", !scene);  // an SVG element has no .hidden property
    placesEl.hidden = Boolean(scene);
    if (!scene) {  // a layout this server cannot load: the places, as text
      setText(placesEl, "This server cannot draw scenario " + p.scenario + "; the blocks are at: " +
        Object.entries(p.board).map(([id, [where]]) => `${id} ${where}`).join(", ") + ".");
      return;
    }
    if (shownScenario !== p.scenario) {
      svg.replaceChildren();
      capsules = null;
      table = tableScene(svg, scene, {robot: "Robot's side", human: "Person's side"});
      shownScenario = p.scenario;
    }
    table.draw({blocks: p.board, stopped: Boolean(p.arm && p.arm.stopped)});
    drawCapsules(p.arm);
  }

  // The camera's newest frame while the trial runs (none is kept after its end).
  function drawFrame(p) {
    const frame = p && p.status === "running" ? p.frame : null;
    cameraEl.hidden = !frame;
    if (!frame) { shownFrame = null; return; }
    if (shownFrame !== frame.at) {  // a new frame: fetch it (the address changes with it)
      frameEl.src = frame.url + "?at=" + encodeURIComponent(frame.at);
      shownFrame = frame.at;
    }
    setText(frameCaption, `The overhead camera's newest frame (${fixed(frame.age_s, 0)} s ago; ` +
      "one a second, none kept after the trial)");
  }

  function show(p) {
    window.watchLast = p;
    window.watchUpdates += 1;
    if (!p) {
      setText(statusEl, "No live trial of this participant has run yet: start one with " +
        "sharedtable live --db ... --participant " + WATCH.code + " and it appears here.");
      factsEl.hidden = placesEl.hidden = true;
      svg.toggleAttribute("hidden", true);
      drawFrame(null);
      return;
    }
    const what = `Trial ${p.trial} (${p.letter}: ${p.robot_mode} / ${p.scenario})`;
    let state = p.status === "running" ? "running" : ENDED[p.status];
    if (p.reason) state += ` (${p.reason})`;
    if (p.quiet) state += `; no word from the live loop for ${Math.round(p.age_s)} s: it may have been stopped`;
    setText(statusEl, `${what}: ${state}.`);
    factsEl.hidden = false;
    setText(factsEl, `Turn ${p.turn} · blocks placed ${p.placed} of ${p.blocks} · safety stops ` +
      `${p.safety_stops} · trial time ${fixed(p.time_s, 1)} s · ` +
      (p.arm ? (p.arm.stopped ? "robot held by the safety path · " : "") : "robot pose unknown · ") +
      `updated ${fixed(p.age_s, 0)} s ago (once per turn)`);
    drawBoard(p);
    drawFrame(p);
  }

  async function poll() {
    if (!document.hidden) {
      try {
        const answer = await fetch(WATCH.url, {credentials: "same-origin", cache: "no-store"});
        const body = await answer.json();
        if (!answer.ok) throw new Error(body.error || `HTTP ${answer.status}`);
        failures = 0;
        show(body.progress);
      } catch (error) {
        failures += 1;
        if (failures > 2) setText(statusEl, `Cannot reach the server (${error.message}); retrying…`);
      }
    }
    setTimeout(poll, WATCH.interval_ms);
  }
  poll();
})();
