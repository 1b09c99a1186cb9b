// The field mirror page: a snapshot, then batches of updates over one WebSocket (see agritwin/fleet/mirror/server.py).
// Plain JavaScript, nothing fetched from elsewhere.
"use strict";

const SVG_NS = "http://www.w3.org/2000/svg";
const MAP_MARGIN_M = 1.0;
// Without a field (no --field/--scenario) the robots are drawn at the agribot's size (field_layout.robot_outline_m).
const DEFAULT_ROBOT_M = { length: 0.8, width: 0.83 };
// On a large field a robot to scale would be a speck: it is drawn at least this many screen pixels long.
const ROBOT_MIN_PX = 18;
// Robot ids and row numbers keep these screen sizes at any zoom.
const ROBOT_LABEL_PX = 15;
const ROW_LABEL_PX = 13;
const LABEL_GAP_PX = 4;
const LABEL_HALO_PX = 3;  // a white edge keeps a label readable over rows and soil
// Rows too close on screen for every number: only every k-th row is numbered, so numbers never overlap.
const ROW_LABEL_MIN_PITCH_PX = 16;
// Rows are numbered for the farmer from 1: row id 0 is "row 1" (agritwin/fleet/mirror/field_layout.py).
const ROW_NUMBER_BASE = 1;
const RESIZE_REDRAW_MS = 200;
const RECONNECT_MIN_MS = 1000;
const RECONNECT_MAX_MS = 10000;
const AGE_REFRESH_MS = 500;
const TWIN_REFRESH_MS = 2000;
const TANK_EMPTY_BELOW_L = 0.01;  // as the "tank empty" alert (alerts.AlertParams.tank_empty_below_l)
const TANK_NAMES = { broad: "broad-leaf", narrow: "grass" };
const rowName = (id) => `row ${id + ROW_NUMBER_BASE}`;
const MODE_TEXT = {
  row: (r) => `working ${rowName(r.row_id)}`, exit: (r) => `finishing ${rowName(r.row_id)}`,
  turn: () => "turning in the headland", lost: (r) => `stopped in ${rowName(r.row_id)}: cannot see the crop`,
  hold: () => "waiting in the headland", idle: () => "idle", done: () => "finished",
};

const token = new URLSearchParams(location.search).get("token") || sessionStorage.getItem("agritwin-token");
const view = { field: null, robots: {}, rows: [], totals: null, alerts: [], server: null, receivedMs: 0 };
const seen = { lastSeq: {}, gaps: {}, updates: 0, missed: 0 };
// Missing sequence numbers remembered per gap, so a message that comes late (a robot's retransmission) is taken
// off "missed"; a larger gap is counted but not remembered.
const MAX_TRACKED_GAP = 1000;
const tankMax = {};
const twinOn = {};
let frameOf = {};  // field metres → the map's coordinates, and the map's screen pixels per metre
let reconnectMs = RECONNECT_MIN_MS;

function el(tag, attrs = {}, text = null) {
  const e = tag.startsWith("svg:") ? document.createElementNS(SVG_NS, tag.slice(4)) : document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text !== null) e.textContent = text;
  return e;
}

// The page's CSP forbids inline style attributes; CSSOM properties are allowed.
function filled(pct) {
  const d = el("div");
  d.style.width = `${Math.max(0, Math.min(100, pct)).toFixed(0)}%`;
  return d;
}

function withToken(path, extra = "") {
  return `${path}?token=${encodeURIComponent(token)}${extra}`;
}

// ---- the map -------------------------------------------------------------------------------------------------
function drawField() {
  const svg = document.getElementById("map");
  svg.replaceChildren();
  const f = view.field;
  document.getElementById("field-name").textContent = f ? `· ${f.name}` : "";
  let pts = f ? f.perimeter : [];
  if (!f) {
    const poses = Object.values(view.robots).filter((r) => r.pose).map((r) => [r.pose.x_m, r.pose.y_m]);
    pts = poses.length ? poses : [[0, 0], [10, 10]];
  }
  const xs = pts.map((p) => p[0]), ys = pts.map((p) => p[1]);
  const minX = Math.min(...xs) - MAP_MARGIN_M, maxY = Math.max(...ys) + MAP_MARGIN_M;
  const w = Math.max(...xs) - Math.min(...xs) + 2 * MAP_MARGIN_M, h = Math.max(...ys) - Math.min(...ys) + 2 * MAP_MARGIN_M;
  svg.setAttribute("viewBox", `0 0 ${w.toFixed(2)} ${h.toFixed(2)}`);
  const box = svg.getBoundingClientRect();  // the viewBox is fitted into the box, aspect kept
  const pxPerM = Math.min(box.width / w, box.height / h) || 1;
  frameOf = { X: (x) => x - minX, Y: (y) => maxY - y, pxPerM };
  const toPts = (line) => line.map((p) => `${frameOf.X(p[0]).toFixed(3)},${frameOf.Y(p[1]).toFixed(3)}`).join(" ");
  if (f) {
    svg.append(el("svg:polygon", { class: "perimeter", points: toPts(f.perimeter) }));
    for (const o of f.obstacles) svg.append(el("svg:polygon", { class: "obstacle", points: toPts(o) }));
    const rows = el("svg:g", { id: "rows" });
    for (const r of f.rows) {
      rows.append(el("svg:polyline", { class: "row", "data-row-id": r.id, "data-status": "waiting", points: toPts(r.line) }));
    }
    svg.append(rows, rowNumbers(f));
  }
  svg.append(el("svg:g", { id: "robots-layer" }));
  drawRows();
  for (const r of Object.values(view.robots)) drawRobot(r);
  declutterLabels();
}

// Each row's number just before its start, in the headland; every k-th row when rows are close on screen.
function rowNumbers(f) {
  const g = el("svg:g", { class: "row-numbers" });
  const every = Math.max(1, Math.ceil(ROW_LABEL_MIN_PITCH_PX / (f.row_spacing_m * frameOf.pxPerM)));
  const fontM = ROW_LABEL_PX / frameOf.pxPerM;
  for (const r of f.rows) {
    if (r.id % every !== 0 || r.line.length < 2) continue;
    const [x0, y0] = [frameOf.X(r.line[0][0]), frameOf.Y(r.line[0][1])];
    const [x1, y1] = [frameOf.X(r.line[1][0]), frameOf.Y(r.line[1][1])];
    const d = Math.hypot(x1 - x0, y1 - y0) || 1;
    const back = fontM * 1.2;  // clear of the row's end cap
    g.append(el("svg:text", { class: "row-label", x: (x0 - (back * (x1 - x0)) / d).toFixed(3),
      y: (y0 - (back * (y1 - y0)) / d).toFixed(3), "font-size": fontM.toFixed(3), "text-anchor": "middle",
      "dominant-baseline": "central", "data-row-id": r.id }, String(r.id + ROW_NUMBER_BASE)));
  }
  return g;
}

function drawRows() {
  for (const r of view.rows) {
    const line = document.querySelector(`#rows .row[data-row-id="${r.id}"]`);
    if (!line) continue;
    line.setAttribute("data-status", r.status);
    line.replaceChildren(el("svg:title", {}, `${rowName(r.id)}: ${r.status.replace("_", " ")}` +
      (r.status === "in_progress" ? ` (${r.robot}, ${r.progress_pct.toFixed(0)} %)` : "")));
  }
}

function drawRobot(r) {
  const layer = document.getElementById("robots-layer");
  if (!layer || !r.pose) return;
  let g = layer.querySelector(`.robot[data-robot-id="${r.id}"]`);
  if (!g) {
    // Drawn to scale (at least ROBOT_MIN_PX long) in a unit square: length and width as fractions of the length.
    const size = (view.field && view.field.robot_m) || DEFAULT_ROBOT_M;
    const lengthM = Math.max(size.length, ROBOT_MIN_PX / frameOf.pxPerM);
    const halfW = (size.width / size.length) / 2;
    g = el("svg:g", { class: "robot", "data-robot-id": r.id });
    const body = el("svg:g", { class: "shape" });
    // The body, centred on the robot's reference point, and a white arrow in its front half for the heading.
    body.append(el("svg:rect", { class: "body", x: -0.5, y: -halfW, width: 1, height: 2 * halfW, rx: 0.1,
      "vector-effect": "non-scaling-stroke" }));
    body.append(el("svg:polygon", { class: "nose", points: `0.45,0 0.05,${-halfW * 0.6} 0.05,${halfW * 0.6}` }));
    body.setAttribute("data-scale", lengthM.toFixed(3));
    // The id beside the robot (not over the next row's robot), at a fixed screen size.
    const label = el("svg:text", { class: "robot-label", x: (lengthM / 2 + LABEL_GAP_PX / frameOf.pxPerM).toFixed(3),
      y: 0, "font-size": (ROBOT_LABEL_PX / frameOf.pxPerM).toFixed(3), "stroke-width": (LABEL_HALO_PX / frameOf.pxPerM).toFixed(3),
      "dominant-baseline": "central" }, r.id);
    g.append(body, label);
    layer.append(g);
  }
  const x = frameOf.X(r.pose.x_m), y = frameOf.Y(r.pose.y_m);
  const deg = -r.pose.heading_rad * 180 / Math.PI;  // the page's y points down
  g.setAttribute("transform", `translate(${x.toFixed(3)} ${y.toFixed(3)})`);
  const shape = g.querySelector(".shape");
  shape.setAttribute("transform", `rotate(${deg.toFixed(1)}) scale(${shape.getAttribute("data-scale")})`);
  g.setAttribute("data-map-x", x);
  g.setAttribute("data-map-y", y);
  g.setAttribute("data-x", r.pose.x_m);
  g.setAttribute("data-y", r.pose.y_m);
  g.setAttribute("data-link", r.link.status);
}

// Robots side by side (adjacent rows on a large field) would print their ids over each other: a label that
// would overlap one placed before it (top to bottom) moves down until it is clear.
function declutterLabels() {
  const layer = document.getElementById("robots-layer");
  if (!layer) return;
  const h = (ROBOT_LABEL_PX * 1.15) / frameOf.pxPerM;
  const items = Array.from(layer.querySelectorAll(".robot")).map((g) => {
    const label = g.querySelector(".robot-label");
    return { label, x: parseFloat(g.getAttribute("data-map-x")) + parseFloat(label.getAttribute("x")),
      y: parseFloat(g.getAttribute("data-map-y")), w: label.getComputedTextLength() };
  }).filter((it) => Number.isFinite(it.x) && Number.isFinite(it.y));
  items.sort((a, b) => a.y - b.y || a.x - b.x);
  const placed = [];
  for (const it of items) {
    let y = it.y;
    for (let moved = true; moved;) {
      moved = false;
      for (const p of placed) {
        if (it.x < p.x + p.w && p.x < it.x + it.w && Math.abs(y - p.y) < h) { y = p.y + h; moved = true; }
      }
    }
    placed.push({ x: it.x, y, w: it.w });
    it.label.setAttribute("y", (y - it.y).toFixed(3));
  }
}

// ---- the robots' cards ---------------------------------------------------------------------------------------
// Online / stale / lost by the time since the last message (the central unit's rule); a robot off the link
// says so, and one that signed off when done is "finished", not a worry.
function linkText(r) {
  if (r.link.age_s === null) return r.link.status;
  const age = r.link.age_s + (Date.now() - view.receivedMs) / 1000;
  const ago = `${age < 10 ? age.toFixed(1) : age.toFixed(0)} s ago`;
  if (r.connected) return `${r.link.status} · last message ${ago}`;
  return `${r.mode === "done" ? "finished, signed off" : `${r.link.status}, disconnected`} · last message ${ago}`;
}

function card(r) {
  let c = document.querySelector(`.robot-card[data-robot-id="${r.id}"]`);
  if (!c) {
    c = el("article", { class: "robot-card", "data-robot-id": r.id });
    const h = el("h3", {}, r.id);
    h.append(el("span", { class: "badge source" }), el("span", { class: "badge link" }));
    c.append(h, el("div", { class: "facts mode" }), el("div", { class: "bar progress" }),
      el("div", { class: "facts tanks" }), el("div", { class: "facts weeds" }), el("div", { class: "facts damage" }),
      el("div", { class: "facts rows-done" }));
    const frames = el("div", { class: "frames" });
    const own = el("figure");
    own.append(el("img", { class: "frame", alt: `${r.id}: camera` }), el("figcaption", {}, "robot's camera, rows found"));
    const twin = el("figure", { class: "twin", hidden: "" });
    twin.append(el("img", { class: "twin-img", alt: `${r.id}: twin view` }), el("figcaption", {}, "twin's view of this robot"));
    frames.append(own, twin);
    const btn = el("button", { class: "twin-btn", type: "button" }, "show twin view");
    btn.addEventListener("click", () => toggleTwin(r.id));
    c.append(frames, btn);
    document.getElementById("robots").append(c);
  }
  return c;
}

function drawCard(r) {
  const c = card(r);
  c.querySelector(".badge.source").textContent = { sim: "simulated", real: "real", replay: "replay" }[r.source] || "robot";
  const link = c.querySelector(".badge.link");
  link.className = `badge link ${!r.connected && r.mode === "done" ? "signed-off" : r.link.status}`;
  link.textContent = linkText(r);
  const mode = r.mode ? (MODE_TEXT[r.mode] || (() => r.mode))(r) : "no position yet";
  const onRow = r.row_id !== null && r.row_id !== undefined;
  c.querySelector(".mode").textContent = onRow ? `${mode} · ${r.progress_pct.toFixed(0)} % of the row` : mode;
  const bar = c.querySelector(".bar.progress");
  bar.replaceChildren(filled(onRow ? r.progress_pct : 0));
  const tanks = c.querySelector(".tanks");
  tanks.replaceChildren();
  if (!r.tanks_l && r.source === "replay") tanks.append(el("span", {}, "tank levels: not in the recording"));
  if (r.tanks_l) {
    for (const [k, v] of Object.entries(r.tanks_l)) {
      tankMax[r.id + k] = Math.max(tankMax[r.id + k] || 0, v);
      const full = tankMax[r.id + k] > 0 ? (100 * v) / tankMax[r.id + k] : 0;
      tanks.append(el("span", {}, `${TANK_NAMES[k] || k} tank ${v.toFixed(2)} l`));
      const b = el("div", { class: `bar tank ${v <= TANK_EMPTY_BELOW_L ? "empty" : ""}`, "data-tank": k });
      b.append(filled(full));
      tanks.append(b);
    }
  }
  const w = r.weeds_sprayed;
  c.querySelector(".weeds").textContent = `weeds sprayed: ${w.broad || 0} broad-leaf, ${w.narrow || 0} grass` +
    (r.herbicide_used_l !== null ? ` · ${r.herbicide_used_l.toFixed(3)} l used` : "");
  c.querySelector(".damage").textContent = `crop plants damaged: ${r.plants_damaged}`;
  c.querySelector(".rows-done").textContent = rowsFinished(r);
  const img = c.querySelector("img.frame");
  if (r.frame_seq !== null && img.getAttribute("data-seq") !== String(r.frame_seq)) {
    img.setAttribute("data-seq", r.frame_seq);
    img.src = withToken(`/api/frame/${encodeURIComponent(r.id)}.jpg`, `&n=${r.frame_seq}`);
  }
  c.querySelector(".twin-btn").hidden = !(view.server && view.server.twin) || !r.pose;
}

// "rows finished: 2 of 3 (rows 1, 3)": a count first, then which rows, numbered as on the map.
function rowsFinished(r) {
  const n = r.completed_rows.length;
  const of = r.rows_assigned.length ? ` of ${r.rows_assigned.length}` : "";
  if (!n) return `rows finished: 0${of}`;
  const names = r.completed_rows.map((id) => id + ROW_NUMBER_BASE).join(", ");
  return `rows finished: ${n}${of} (${n === 1 ? "row" : "rows"} ${names})`;
}

function toggleTwin(id) {
  const c = document.querySelector(`.robot-card[data-robot-id="${id}"]`);
  twinOn[id] = !twinOn[id];
  c.querySelector("figure.twin").hidden = !twinOn[id];
  c.querySelector(".twin-btn").textContent = twinOn[id] ? "hide twin view" : "show twin view";
  if (twinOn[id]) refreshTwin(id);
}

function refreshTwin(id) {
  if (!twinOn[id]) return;
  const img = document.querySelector(`.robot-card[data-robot-id="${id}"] img.twin-img`);
  const next = new Image();
  next.onload = () => { img.src = next.src; setTimeout(() => refreshTwin(id), TWIN_REFRESH_MS); };
  next.onerror = () => setTimeout(() => refreshTwin(id), TWIN_REFRESH_MS);
  next.src = withToken(`/api/camera/${encodeURIComponent(id)}.jpg`, `&t=${Date.now()}`);
}

// ---- totals, alerts, footer ----------------------------------------------------------------------------------
function duration(s) {
  if (s === null || s === undefined) return "—";
  if (s < 60) return `${s.toFixed(0)} s`;
  const m = Math.floor(s / 60);
  return m < 60 ? `${m} min ${Math.round(s - 60 * m)} s` : `${Math.floor(m / 60)} h ${m % 60} min`;
}

function drawTotals() {
  const t = view.totals;
  if (!t) return;
  const set = (id, text) => { document.getElementById(id).textContent = text; };
  set("t-area", t.area_covered_m2 === null ? "—" :
    `${t.area_covered_m2.toFixed(0)} m² of ${t.area_total_m2.toFixed(0)} m²` +
    (t.area_total_m2 > 0 ? ` (${((100 * t.area_covered_m2) / t.area_total_m2).toFixed(0)} %)` : ""));
  set("t-rows", `${t.rows_done} of ${t.rows_total}` + (t.rows_in_progress ? ` (${t.rows_in_progress} in progress)` : ""));
  const unassigned = t.rows_unassigned ? ` (${t.rows_unassigned} row${t.rows_unassigned === 1 ? "" : "s"} not given to a robot)` : "";
  set("t-time", (t.time_left_s === 0 ? (unassigned ? "given rows done" : "done") : duration(t.time_left_s)) + unassigned);
  const spraying = t.herbicide_used_l !== null && (t.herbicide_used_l > 0 || t.herbicide_saved_l > 0);
  set("t-used", t.herbicide_used_l === null ? "—" : spraying ? `${t.herbicide_used_l.toFixed(3)} l` : "none (not spraying)");
  set("t-saved", !spraying ? "—" : `${t.herbicide_saved_l.toFixed(3)} l (vs spraying the whole band)`);
  set("t-weeds", `${t.weeds_sprayed.broad} broad-leaf, ${t.weeds_sprayed.narrow} grass`);
  set("t-online", `${t.robots_online} of ${t.robots}`);
}

function drawAlerts() {
  const list = document.getElementById("alert-list");
  list.replaceChildren();
  if (!view.alerts.length) list.append(el("li", { class: "none" }, "none"));
  for (const a of view.alerts) {
    list.append(el("li", { class: a.level, "data-kind": a.kind, "data-robot-id": a.robot_id }, `${a.robot_id}: ${a.text}`));
  }
}

function drawFooter() {
  const s = view.server || {};
  const replay = document.getElementById("replay");
  replay.hidden = !s.replay;
  if (s.replay) replay.textContent = `replay of ${s.replay.file}: ${s.replay.t_s.toFixed(0)} / ${s.replay.duration_s.toFixed(0)} s` +
    (s.replay.done ? " (ended)" : "");
  document.getElementById("footer").textContent = `updates ${seen.updates} · messages missed ${seen.missed} · ` +
    `robots connected ${(s.robots_connected || []).length} · refused clients ${s.rejected_auth || 0} · ` +
    `refused messages ${s.rejected_messages || 0}`;
  document.getElementById("footer").setAttribute("data-missed", seen.missed);
}

// ---- the feed ------------------------------------------------------------------------------------------------
function countMessages(messages, robots) {
  for (const [rid, r] of Object.entries(robots)) {
    // Its newest number went down: the robot restarted its numbering (a new session).
    if (seen.lastSeq[rid] !== undefined && r.last_seq < seen.lastSeq[rid]) {
      delete seen.lastSeq[rid];
      seen.gaps[rid] = new Set();
    }
  }
  for (const [rid, seq] of messages) {
    const last = seen.lastSeq[rid];
    const gaps = seen.gaps[rid] || (seen.gaps[rid] = new Set());
    if (last !== undefined && seq > last + 1) {
      seen.missed += seq - last - 1;
      if (seq - last - 1 <= MAX_TRACKED_GAP) for (let s = last + 1; s < seq; s++) gaps.add(s);
    } else if (gaps.delete(seq)) {
      seen.missed -= 1;
    }
    if (last === undefined || seq > last) seen.lastSeq[rid] = seq;
  }
}

function onSnapshot(m) {
  Object.assign(view, { field: m.field, robots: m.robots, rows: m.rows, totals: m.totals, alerts: m.alerts,
    server: m.server, receivedMs: Date.now() });
  seen.lastSeq = {};
  seen.gaps = {};
  for (const r of Object.values(m.robots)) seen.lastSeq[r.id] = r.last_seq;
  drawField();
  for (const r of Object.values(view.robots)) drawCard(r);
  drawTotals(); drawAlerts(); drawFooter();
}

function onBatch(m) {
  seen.updates += 1;
  countMessages(m.messages, m.robots);
  view.server = m.server;
  view.receivedMs = Date.now();
  let newRobot = false;
  for (const [id, r] of Object.entries(m.robots)) {
    if (!view.robots[id]) newRobot = true;
    view.robots[id] = r;
  }
  if (m.rows) view.rows = m.rows;
  view.totals = m.totals;
  if (m.alerts) view.alerts = m.alerts;
  if (newRobot && !view.field) drawField();
  if (m.rows) drawRows();
  for (const r of Object.values(m.robots)) { drawRobot(r); drawCard(r); }
  declutterLabels();
  drawTotals();
  if (m.alerts) drawAlerts();
  drawFooter();
}

function setConn(text, cls) {
  const c = document.getElementById("conn");
  c.textContent = text;
  c.className = `conn ${cls}`;
}

function connect() {
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  const ws = new WebSocket(`${scheme}://${location.host}${withToken("/ws")}`);
  ws.onopen = () => { reconnectMs = RECONNECT_MIN_MS; setConn("live", "live"); };
  ws.onmessage = (ev) => {
    const m = JSON.parse(ev.data);
    if (m.type === "snapshot") onSnapshot(m); else if (m.type === "batch") onBatch(m);
  };
  ws.onclose = () => {
    setConn(`connection lost, retrying in ${Math.round(reconnectMs / 1000)} s`, "down");
    setTimeout(connect, reconnectMs);
    reconnectMs = Math.min(reconnectMs * 2, RECONNECT_MAX_MS);
  };
}

function start() {
  if (!token) {
    document.getElementById("no-token").hidden = false;
    setConn("no access key", "down");
    return;
  }
  sessionStorage.setItem("agritwin-token", token);
  // Sizes on the map are set in screen pixels: draw it again when the window changes size.
  let resizeTimer = null;
  window.addEventListener("resize", () => {
    clearTimeout(resizeTimer);
    resizeTimer = setTimeout(drawField, RESIZE_REDRAW_MS);
  });
  connect();
  setInterval(() => { for (const r of Object.values(view.robots)) drawCard(r); }, AGE_REFRESH_MS);
}

start();
