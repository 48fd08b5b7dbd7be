// Bridge page of roll_monitor: renders the display server's JSON (/api/events, Server-Sent
// Events; the browser reconnects by itself). Read-only: it only ever GETs. Texts arrive
// formatted (fixed decimals); this script places them and draws three small SVGs.
"use strict";

const LINK_LOST_S = 4;           // no event for this long: the page itself shows STALE
const SVG = "http://www.w3.org/2000/svg";
let lastEventMs = 0;
let lastState = null;

function $(id) { return document.getElementById(id); }

function el(name, attrs, parent, text) {
  const node = document.createElementNS(SVG, name);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, v);
  if (text !== undefined) node.textContent = text;
  if (parent) parent.appendChild(node);
  return node;
}

function num(text) {
  if (text === "∞") return Infinity;
  const v = parseFloat(text);
  return Number.isFinite(v) ? v : null;
}

function levelColour(level) {
  return { OK: "var(--ok)", WARN: "var(--warn)", ERROR: "var(--error)" }[level] || "var(--stale)";
}

// -- palette (this screen only; nothing is sent anywhere) ---------------------------------
function setPalette(name) {
  document.body.dataset.palette = name;
  $("palette").textContent = name === "night" ? "DAY" : "NIGHT";
  try { localStorage.setItem("roll_monitor_palette", name); } catch (e) { /* private mode */ }
}
$("palette").addEventListener("click", () =>
  setPalette(document.body.dataset.palette === "night" ? "day" : "night"));
(function initialPalette() {
  const asked = new URLSearchParams(location.search).get("palette");
  let stored = null;
  try { stored = localStorage.getItem("roll_monitor_palette"); } catch (e) { /* private mode */ }
  setPalette(asked === "day" || asked === "night" ? asked : (stored || "night"));
})();

// -- rendering ------------------------------------------------------------------------------
function render(s, linkLost) {
  const stale = linkLost || s.stale;
  document.body.dataset.stale = String(stale);
  document.body.dataset.stamp = s.stamp_s === null ? "" : String(s.stamp_s);
  $("source").textContent = linkLost ? "display link lost" : s.source;
  $("clock").textContent = s.stamp_s === null ? "---------- --:--:--" : new Date(s.stamp_s * 1000).toISOString().slice(0, 19).replace("T", " ");
  $("age").textContent = s.age_s === null ? "n/a" : s.age_s.toFixed(1);

  for (const box of document.querySelectorAll(".level")) {
    const part = s.levels[box.dataset.part];
    const level = linkLost ? "STALE" : part.level;
    box.dataset.level = level;
    box.querySelector(".lv").textContent = level;
    box.title = part.message;
  }
  for (const node of document.querySelectorAll("[data-field]")) node.textContent = s.fields[node.dataset.field];
  for (const node of document.querySelectorAll("[data-level-of]")) {
    const text = s.fields[node.dataset.levelOf];
    node.textContent = text;
    node.dataset.level = text;
  }
  $("t0src").textContent = s.sources.t0;
  $("gmsrc").textContent = s.fields.t0_source;
  $("tesrc").textContent = s.sources.te;
  $("t0why").textContent = s.why.t0;
  $("gmwhy").textContent = s.why.gm;
  $("advice").textContent = adviceText(s.fields, s.levels.advisory);

  for (const row of s.inputs) {
    const tr = document.querySelector(`#inputs tr[data-input="${row.name}"]`);
    if (!tr) continue;
    const state = stale ? (row.state === "none" ? "none" : "STALE") : row.state;
    tr.dataset.state = state;
    tr.children[1].textContent = row.age;
    tr.children[2].textContent = state === "none" ? "none" : state;
  }
  renderWarnings(s, linkLost);
  drawBands(s.fields);
  drawPolar(s.fields);
  drawTrend(s.trend);
}

function adviceText(f, advisory) {
  if (f.recommended_heading_deg === "n/a") return advisory.message;
  if (f.recommended_heading_deg === f.heading_deg && f.recommended_speed_kn === f.speed_kn)
    return "Hold heading and speed: clear of every band";
  const clear = f.recommended_level === "OK" ? "clear" : `still ${f.recommended_level}`;
  const path = f.recommended_path_level === "OK" || f.recommended_path_level === "n/a" ? ""
             : ". The turn crosses a band: slow down first, or turn quickly";
  return `Recommend ${f.recommended_heading_deg.padStart(3, "0")}° at ${f.recommended_speed_kn} kn` +
         ` (Te ${f.recommended_te_s} s, ${clear})${path}`;
}

function renderWarnings(s, linkLost) {
  const list = $("warnlist");
  list.replaceChildren();
  const rows = linkLost ? [{ part: "display", level: "STALE", message: "no update from the display server" }]
                        : s.warnings;
  if (rows.length === 0) {
    const li = document.createElement("li");
    li.className = "okline";
    li.textContent = "no warnings";
    list.appendChild(li);
  }
  for (const w of rows) {
    const li = document.createElement("li");
    li.className = w.level;
    li.dataset.part = w.part;
    const lv = document.createElement("span");
    lv.className = "lv";
    lv.textContent = w.level;
    li.appendChild(lv);
    li.appendChild(document.createTextNode(`${w.part}: ${w.message}`));
    li.title = w.message;
    list.appendChild(li);
  }
}

// Te/T0 from 0 to 1.6: the principal parametric zone at 0.5 (Te ~ T0/2; its alarm band as the
// node gives it, a half-width on |2 Te/T0 - 1|), synchronous roll and the second parametric
// zone at 1 (MSC.1/Circ.1228 §4.2.3).
function drawBands(f) {
  const svg = $("bands");
  svg.replaceChildren();
  const x = (r) => 10 + (Math.min(Math.max(r, 0), 1.6) / 1.6) * 380;
  el("line", { x1: 10, y1: 34, x2: 390, y2: 34, stroke: "var(--line)", "stroke-width": 2 }, svg);
  const half = num(f.principal_alarm_half_width);
  if (half !== null) {
    el("rect", { x: x(0.5 - half / 2), y: 20, width: x(0.5 + half / 2) - x(0.5 - half / 2), height: 28,
                 fill: levelColour(f.parametric_level), opacity: 0.35 }, svg);
  }
  for (const [r, label] of [[0.5, "parametric"], [1.0, "synchronous"]]) {
    el("line", { x1: x(r), y1: 18, x2: x(r), y2: 50, stroke: "var(--dim)", "stroke-width": 2 }, svg);
    el("text", { x: x(r), y: 13, "text-anchor": "middle", "font-size": 13 }, svg, label);
  }
  for (const r of [0, 1.5]) el("text", { x: x(r), y: 58, "text-anchor": "middle", "font-size": 11 }, svg, r.toFixed(1));
  const ratio = num(f.te_over_t0);
  if (ratio !== null) {
    const px = x(ratio);
    const level = f.parametric_level === "ERROR" || f.synchronous_level === "ERROR" ? "ERROR"
                : (f.parametric_level === "WARN" || f.synchronous_level === "WARN" ? "WARN" : "OK");
    el("path", { d: `M${px - 9},18 L${px + 9},18 L${px},36 Z`, fill: levelColour(level), stroke: "var(--fg)" }, svg);
  }
}

// North up; own heading and speed as a solid arrow, the recommended change dashed, the
// waves as an arrow coming in from the rim. Rings every 5 kn up to a little above both speeds.
function drawPolar(f) {
  const svg = $("polar");
  svg.replaceChildren();
  const cx = 200, cy = 200, R = 170;
  const speed = num(f.speed_kn) ?? num(f.input_speed_kn);
  const heading = num(f.heading_deg) ?? num(f.input_heading_deg);
  const recSpeed = num(f.recommended_speed_kn), recHeading = num(f.recommended_heading_deg);
  const top = Math.max(10, Math.ceil((Math.max(speed || 0, recSpeed || 0) * 1.15) / 5) * 5);
  const at = (deg, r) => [cx + r * Math.sin(deg * Math.PI / 180), cy - r * Math.cos(deg * Math.PI / 180)];
  for (let v = 5; v <= top; v += 5) {
    el("circle", { cx, cy, r: (v / top) * R, fill: "none", stroke: "var(--line)", "stroke-width": 1 }, svg);
    el("text", { x: cx + 3, y: cy - (v / top) * R + 13, "font-size": 12 }, svg, `${v} kn`);
  }
  for (let d = 0; d < 360; d += 30) {
    const [x1, y1] = at(d, R), [x2, y2] = at(d, R + 6), [tx, ty] = at(d, R + 18);
    el("line", { x1, y1, x2, y2, stroke: "var(--dim)", "stroke-width": 2 }, svg);
    const label = { 0: "N", 90: "E", 180: "S", 270: "W" }[d] || String(d).padStart(3, "0");
    el("text", { x: tx, y: ty + 5, "text-anchor": "middle", "font-size": 13 }, svg, label);
  }
  const wave = num(f.wave_from_deg);
  if (wave !== null) {
    const [x1, y1] = at(wave, R - 2), [x2, y2] = at(wave, R - 48);
    arrow(svg, x1, y1, x2, y2, "var(--dim)", "", 4);
    const [tx, ty] = at(wave + 10, R - 30);
    el("text", { x: tx, y: ty + 5, "text-anchor": "middle", "font-size": 13 }, svg, "waves");
  }
  if (recSpeed !== null && recHeading !== null && !(recHeading === heading && recSpeed === speed)) {
    const [x, y] = at(recHeading, (recSpeed / top) * R);
    arrow(svg, cx, cy, x, y, levelColour(f.recommended_level), "10 7", 5);
  }
  if (speed !== null && heading !== null) {
    const [x, y] = at(heading, Math.max(speed / top, 0.05) * R);
    arrow(svg, cx, cy, x, y, levelColour(f.current_level), "", 7);
  }
  el("circle", { cx, cy, r: 5, fill: "var(--fg)" }, svg);
}

function arrow(svg, x1, y1, x2, y2, colour, dash, width) {
  const a = Math.atan2(y2 - y1, x2 - x1), h = 14;
  el("line", { x1, y1, x2, y2, stroke: colour, "stroke-width": width, "stroke-dasharray": dash,
               "stroke-linecap": "round" }, svg);
  const p1 = [x2 - h * Math.cos(a - 0.45), y2 - h * Math.sin(a - 0.45)];
  const p2 = [x2 - h * Math.cos(a + 0.45), y2 - h * Math.sin(a + 0.45)];
  el("path", { d: `M${x2},${y2} L${p1[0]},${p1[1]} L${p2[0]},${p2[1]} Z`, fill: colour }, svg);
}

// Roll of the last window (1 point per second of status time) and the amplitude envelope.
function drawTrend(t) {
  const svg = $("trend");
  svg.replaceChildren();
  const W = 400, H = 160;
  let peak = 5;
  for (const v of [...t.roll, ...t.amplitude]) if (v !== null) peak = Math.max(peak, Math.abs(v));
  const scale = Math.ceil(peak / 5) * 5;
  const x = (s) => W + (s / t.window_s) * W;
  const y = (deg) => H / 2 - (deg / scale) * (H / 2 - 4);
  el("line", { x1: 0, y1: H / 2, x2: W, y2: H / 2, stroke: "var(--line)" }, svg);
  $("trendscale").textContent = String(scale);
  const series = (values, sign) => {
    let d = "";
    t.t.forEach((s, i) => {
      const v = values[i];
      d += v === null ? " " : `${d === "" || d.endsWith(" ") ? "M" : "L"}${x(s).toFixed(1)},${y(sign * v).toFixed(1)}`;
    });
    return d.trim();
  };
  el("path", { d: series(t.amplitude, 1), fill: "none", stroke: "var(--dim)", "stroke-width": 2 }, svg);
  el("path", { d: series(t.amplitude, -1), fill: "none", stroke: "var(--dim)", "stroke-width": 2 }, svg);
  el("path", { id: "rollpath", d: series(t.roll, 1), fill: "none", stroke: "var(--fg)", "stroke-width": 2,
               "data-points": String(t.t.length) }, svg);
}

// -- the event stream -------------------------------------------------------------------------
function connect() {
  const events = new EventSource("/api/events");
  events.onmessage = (event) => {
    try {
      lastState = JSON.parse(event.data);
      lastEventMs = Date.now();
      render(lastState, false);
    } catch (e) {
      console.error("bad state from the display server", e);
    }
  };
}
setInterval(() => {
  if (lastState !== null && Date.now() - lastEventMs > LINK_LOST_S * 1000) render(lastState, true);
}, 1000);
connect();
