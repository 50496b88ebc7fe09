// piezocrawl explorer: the page's controls, the requests to the server and the SVG
// views. Plain JavaScript, no library: everything the page needs ships in the package.
"use strict";

const COLOURS = ["#2563eb", "#dc2626", "#059669", "#d97706", "#7c3aed", "#0891b2",
  "#db2777", "#65a30d", "#4b5563", "#ea580c"];
const SVGNS = "http://www.w3.org/2000/svg";
const $ = (id) => document.getElementById(id);

const piezo = {
  robot: null,          // robot info from the server
  robotSpec: {preset: "paper"},
  volts: [],            // physical volts per actuator
  payloads: [],         // [{x_mm, g}]
  last: null,           // last state answer
  lastRequest: null,
  gait: null,           // last gait answer
  gaitFile: null,       // {toml|csv: text, name}
  inflight: false,
  pending: false,
  since: null,          // performance.now() of the oldest input not yet drawn
  latencies: [],        // input event -> shape redrawn, ms
  timings: [],          // per answered state: waiting, request (fetch + JSON), drawing, ms
  revision: 0,
};
window.piezo = piezo;

// ------------------------------------------------------------------ helpers
function el(tag, attrs = {}, text) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}
function sv(tag, attrs = {}, text) {
  const e = document.createElementNS(SVGNS, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}
function fmt(v, digits = 3) {
  if (v === null || v === undefined || !isFinite(v)) return "-";
  if (v !== 0 && Math.abs(v) < Math.pow(10, -digits)) return v.toExponential(2);
  return (Math.round(v * 10 ** digits) / 10 ** digits + 0).toFixed(digits);
}
function fixed(v, d = 1) { return v === null || !isFinite(v) ? "-" : (Math.round(v * 10 ** d) / 10 ** d + 0).toFixed(d); }
function colourOf(seg) { return seg.actuator === null ? "#9ca3af" : COLOURS[seg.actuator % COLOURS.length]; }
function setStatus(text, bad = false) {
  const s = $("status"); s.textContent = text; s.classList.toggle("bad", bad);
}
async function api(path, body) {
  const opts = body === undefined ? {} : {method: "POST", headers: {"Content-Type": "application/json"},
    body: JSON.stringify(body)};
  const r = await fetch(path, opts);
  let data;
  try { data = await r.json(); } catch (e) { data = {error: `server answered ${r.status}`}; }
  return {ok: r.ok, status: r.status, data};
}
function niceStep(span) {
  const raw = span / 5, p = Math.pow(10, Math.floor(Math.log10(raw)));
  for (const m of [1, 2, 5, 10]) if (raw <= m * p) return m * p;
  return 10 * p;
}

// ------------------------------------------------------------------ controls
function buildVoltages() {
  const box = $("voltages"); box.replaceChildren();
  const acts = piezo.robot.actuators;
  const on = piezo.robot.on_voltages_V;
  piezo.volts = acts.map((a, k) => (on ? on[k] : 0));
  acts.forEach((a, k) => {
    const n = k + 1;
    const row = el("div", {class: "act"});
    row.append(el("span", {class: "label"}, `${a.label} (${a.type})`));
    const slider = el("input", {type: "range", min: a.min_V, max: a.max_V, step: 1,
      value: piezo.volts[k], "data-testid": `slider-${n}`, "aria-label": `actuator ${a.label} volts`});
    const phys = el("input", {type: "number", step: 1, value: piezo.volts[k],
      "data-testid": `voltage-${n}`, title: "physical volts"});
    const model = el("input", {type: "number", step: 1, class: "model",
      value: fmt(piezo.volts[k] * a.model_per_physical, 1), "data-testid": `model-voltage-${n}`,
      title: "model volts (P2-equivalent)"});
    const rating = el("span", {class: "rating"},
      `rated ${a.min_V} V .. ${a.max_V} V` + (a.model_per_physical !== 1 ?
        ` (model ${fmt(a.min_V * a.model_per_physical, 1)} .. ${fmt(a.max_V * a.model_per_physical, 1)} V)` : ""));
    const err = el("div", {class: "error", "data-testid": `voltage-error-${n}`});
    row.append(slider, phys, model, rating, err);
    box.append(row);
    slider.addEventListener("input", () => setVolt(k, Number(slider.value), "slider"));
    phys.addEventListener("change", () => typedVolt(k, phys.value, 1));
    model.addEventListener("change", () => typedVolt(k, model.value, a.model_per_physical));
  });
}
function voltRow(k) { return $("voltages").children[k]; }
function typedVolt(k, text, factor) {
  const a = piezo.robot.actuators[k], n = k + 1;
  const row = voltRow(k), err = row.querySelector(".error");
  const value = Number(text) / factor;
  const box = row.querySelector(`[data-testid=${factor === 1 ? "voltage" : "model-voltage"}-${n}]`);
  if (text.trim() === "" || !isFinite(value)) {
    err.textContent = `${a.label}: expected a number of volts`; box.classList.add("invalid"); return;
  }
  if (value < a.min_V || value > a.max_V) {
    err.textContent = `${a.label} (type ${a.type}): ${fmt(value, 1).replace(/\.0$/, "")} V is outside ` +
      `the rated range ${a.min_V} V .. ${a.max_V} V; not applied`;
    box.classList.add("invalid");
    return;
  }
  setVolt(k, value, "box");
}
function setVolt(k, value, source) {
  const a = piezo.robot.actuators[k], n = k + 1, row = voltRow(k);
  piezo.volts[k] = value;
  row.querySelector(".error").textContent = "";
  row.querySelectorAll("input").forEach((i) => i.classList.remove("invalid"));
  if (source !== "slider") row.querySelector(`[data-testid=slider-${n}]`).value = value;
  row.querySelector(`[data-testid=voltage-${n}]`).value = Math.round(value * 1000) / 1000;
  row.querySelector(`[data-testid=model-voltage-${n}]`).value = fmt(value * a.model_per_physical, 1);
  changed();
}

function buildPayloads() {
  const box = $("payloads"); box.replaceChildren();
  piezo.payloads.forEach((p, k) => {
    const row = el("div", {class: "payload"});
    const x = el("input", {type: "number", step: 1, value: p.x_mm, "data-testid": `payload-x-${k + 1}`,
      title: "position, mm from the centre"});
    const g = el("input", {type: "number", step: 0.1, min: 0, value: p.g, "data-testid": `payload-g-${k + 1}`,
      title: "mass, g"});
    const rm = el("button", {type: "button"}, "remove");
    const err = el("div", {class: "error", "data-testid": `payload-error-${k + 1}`});
    row.append(labelled(x, "mm"), labelled(g, "g"), rm, err);
    box.append(row);
    const update = () => { p.x_mm = Number(x.value); p.g = Number(g.value); if (checkPayloads()) changed(); };
    x.addEventListener("change", update); g.addEventListener("change", update);
    rm.addEventListener("click", () => { piezo.payloads.splice(k, 1); buildPayloads(); changed(); });
  });
}
function labelled(input, unit) { const s = el("span"); s.append(input, ` ${unit}`); return s; }
function checkPayloads() {
  const half = piezo.robot.length_m * 500;
  let ok = true;
  piezo.payloads.forEach((p, k) => {
    const err = $("payloads").children[k].querySelector(".error");
    let msg = "";
    if (!isFinite(p.x_mm) || p.x_mm < -half || p.x_mm > half) msg = `position: allowed ${-half} .. ${half} mm`;
    else if (!isFinite(p.g) || p.g < 0 || p.g > 500) msg = "mass: allowed 0 .. 500 g";
    err.textContent = msg; ok = ok && !msg;
  });
  return ok;
}

function groundSpec() {
  const kind = $("ground-kind").value, param = $("ground-param").value;
  if (kind === "rig") return {kind: "rig"};
  if (kind === "rig-springs") return {kind: "rig", stiffness: Number(param)};
  if (kind === "platforms" || kind === "profile") return {kind, text: param};
  if (kind === "foundation") return {kind: "foundation", modulus: Number(param)};
  return {kind: "flat"};
}
function groundKindChanged() {
  const kind = $("ground-kind").value, p = $("ground-param"), l = $("ground-param-label");
  const set = {"rig-springs": ["stiffness (N/m)", "5000"], platforms: ["mm START:END[:K],...",
    "-245:-155,-145:-55,-45:45,55:145,155:245"], profile: ["mm X:HEIGHT,... (left to right)",
    "-300:0,0:0,0:0.5,300:0.5"], foundation: ["modulus (N/m^3)", "1e8"]}[kind];
  $("ground-param-row").classList.toggle("hidden", !set);
  l.textContent = set ? set[0] : "";
  if (set) p.value = set[1];
  changed();
}
function num(id, fallback) {
  const v = $(id).value.trim();
  return v === "" ? fallback : Number(v);
}

// ------------------------------------------------------------------ state requests
function stateRequest() {
  const req = {robot: piezo.robotSpec, voltages: piezo.volts.slice(),
    masses: piezo.payloads.map((p) => [p.x_mm / 1000, p.g / 1000]),
    incline_deg: num("incline", 0), ground: groundSpec()};
  const clamp = $("clamp").value;
  if (clamp) req.clamp = clamp;
  return req;
}
function changed() {
  if (piezo.since === null) piezo.since = performance.now();
  if (piezo.inflight) { piezo.pending = true; return; }
  sendState();
}
async function sendState() {
  piezo.inflight = true; piezo.pending = false;
  const started = piezo.since;
  const req = stateRequest();
  let res;
  const sent = performance.now();
  try { res = await api("/api/state", req); } catch (e) { res = {ok: false, data: {error: String(e)}}; }
  if (res.ok) {
    piezo.last = res.data; piezo.lastRequest = req;
    const answered = performance.now();
    drawState(res.data);
    const drawn = performance.now();
    piezo.timings.push({wait: sent - (started === null ? sent : started), request: answered - sent,
      draw: drawn - answered});
    if (started !== null) piezo.latencies.push(drawn - started);
    setStatus(`solved in ${fmt(res.data.solve_ms, 2)} ms${res.data.warm ? " (warm start)" : ""}`);
    clearFieldErrors();
  } else {
    showFieldError(res.data);
  }
  piezo.since = piezo.pending ? performance.now() : null;
  piezo.inflight = false;
  if (piezo.pending) sendState();
}
function clearFieldErrors() { $("ground-error").textContent = ""; }
function showFieldError(data) {
  const field = data.field || "", msg = data.error || "request failed";
  setStatus(msg.split("\n")[0], true);
  let m = field.match(/^(?:model_)?voltages\[(\d+)\]/);
  if (m) { const row = voltRow(Number(m[1])); if (row) row.querySelector(".error").textContent = msg; return; }
  m = field.match(/^masses\[(\d+)\]/);
  if (m) { const row = $("payloads").children[Number(m[1])]; if (row) row.querySelector(".error").textContent = msg; return; }
  if (field.startsWith("ground")) { $("ground-error").textContent = msg; return; }
}

// ------------------------------------------------------------------ drawing
function frame(svg, height, left = 56, right = 14, top = 12, bottom = 26) {
  svg.replaceChildren();
  const L = piezo.robot.length_m * 1000;
  const w = 900 - left - right;
  return {sx: (xm) => left + (xm * 1000 + L / 2) / L * w, left, right, top, bottom, w,
    h: height - top - bottom, height};
}
function xAxis(svg, f) {
  const L = piezo.robot.length_m * 1000, step = niceStep(L);
  for (let x = -Math.floor(L / 2 / step) * step; x <= L / 2 + 1e-9; x += step) {
    const px = f.sx(x / 1000);
    svg.append(sv("line", {x1: px, x2: px, y1: f.top, y2: f.top + f.h, class: "grid"}));
    svg.append(sv("text", {x: px, y: f.height - 8, "text-anchor": "middle"}, `${Math.round(x)}`));
  }
  svg.append(sv("text", {x: 900 - f.right, y: f.height - 8, "text-anchor": "end"}, "mm"));
}
function stripPaths(svg, d, sx, sy, width = 2.5) {
  // one polyline per segment, in its actuator's colour
  for (const seg of piezo.robot.segments) {
    const pts = [];
    // which segment a sample is on goes by its strip coordinate (s_m in a gait's
    // frames, where x_m is the contracted horizontal position)
    const along = d.s_m || d.x_m;
    d.x_m.forEach((x, i) => { if (along[i] >= seg.start_m - 1e-12 && along[i] <= seg.end_m + 1e-12) pts.push(`${sx(x).toFixed(2)},${sy(d.y_m[i]).toFixed(2)}`); });
    svg.append(sv("polyline", {points: pts.join(" "), fill: "none", stroke: colourOf(seg), "stroke-width": width,
      "stroke-linejoin": "round", "data-segment": seg.label}));
  }
}
function drawGround(svg, d, sx, sy, f) {
  const g = d.ground || {kind: "flat"};
  if (g.platforms) {
    for (const [a, b, h] of g.platforms) {
      svg.append(sv("rect", {x: sx(a), y: sy(h), width: sx(b) - sx(a), height: Math.max(3, f.top + f.h - sy(h)),
        fill: "#e5e7eb", stroke: "#6b7280"}));
    }
  } else if (g.profile) {
    groundLine(svg, g, sx, sy, f);
  } else {
    svg.append(sv("line", {x1: f.left, x2: 900 - f.right, y1: sy(0), y2: sy(0), class: "ground",
      "stroke-dasharray": g.kind === "foundation" ? "6 3" : ""}));
  }
}
function groundLine(svg, g, sx, sy, f) {
  // the floor as a line: a profile's vertices (clipped to the view), else y = 0
  if (!g || !g.profile) {
    svg.append(sv("line", {x1: f.left, x2: 900 - f.right, y1: sy(0), y2: sy(0), class: "ground"}));
    return;
  }
  const half = piezo.robot.length_m / 2;
  const pts = profileOver(g.profile, -half, half).map(([x, h]) => [sx(x), sy(h)]);
  svg.append(sv("polyline", {points: pts.map(([a, b]) => `${a.toFixed(2)},${b.toFixed(2)}`).join(" "),
    fill: "none", class: "ground", "data-testid": "ground-profile"}));
}
function profileAt(v, x) {
  // a profile's height at x, interpolated on its piece (at a step: the higher value)
  let best = -Infinity;
  for (let i = 0; i + 1 < v.length; i++) {
    const [x0, h0] = v[i], [x1, h1] = v[i + 1];
    if (x < x0 || x > x1) continue;
    best = Math.max(best, x1 > x0 ? h0 + (x - x0) / (x1 - x0) * (h1 - h0) : Math.max(h0, h1));
  }
  return best;
}
function profileOver(v, lo, hi) {
  // the profile's vertices inside [lo, hi], with its heights at lo and hi as the ends
  // (not the outer vertices moved in: a slope stays the slope it is)
  return [[lo, profileAt(v, lo)], ...v.filter(([x]) => x > lo && x < hi), [hi, profileAt(v, hi)]];
}
function profileRange(g) {
  // the floor's heights over the strip, so a view's y range includes them
  if (!g || !g.profile) return [0, 0];
  const half = piezo.robot.length_m / 2;
  const hs = profileOver(g.profile, -half, half).map(([, h]) => h);
  return [Math.min(0, ...hs), Math.max(0, ...hs)];
}
function drawState(d) {
  if (!d.x_m) { drawWarnings(d); return; }
  // the shape and the scales first; the other views in the next frame, so that the
  // browser paints the shape without waiting for them
  drawShape(d); drawScales(d); drawWarnings(d);
  piezo.revision += 1;
  const s = $("shape");
  s.setAttribute("data-revision", piezo.revision);
  s.setAttribute("data-max-height", d.max_height_m);
  requestAnimationFrame(() => { if (piezo.last === d) { drawTrue(d); drawForces(d); drawReadings(d); } });
}
function drawTrue(d) {
  const svg = $("shape-true"), f = frame(svg, 70, 56, 14, 8, 22);
  const ymax = Math.max(...d.y_m), ymin = Math.min(profileRange(d.ground)[0], ...d.y_m);
  const mmpx = f.w / (piezo.robot.length_m * 1000);           // px per mm, both axes
  const base = f.top + f.h - 4;
  const sy = (y) => base - (y - ymin) * 1000 * mmpx;
  xAxis(svg, f);
  groundLine(svg, d.ground, f.sx, sy, f);
  stripPaths(svg, d, f.sx, sy, 1.5);
  svg.append(sv("text", {x: 4, y: f.top + 10}, "true scale"));
  svg.append(sv("text", {x: 4, y: f.top + 24}, `max ${fmt(ymax * 1000, 2)} mm`));
}
function drawShape(d) {
  const svg = $("shape"), f = frame(svg, 230);
  const floor = profileRange(d.ground);
  let ymax = Math.max(1e-6, floor[1], ...d.y_m), ymin = Math.min(floor[0], ...d.y_m);
  if (d.ground && d.ground.platforms) for (const p of d.ground.platforms) ymin = Math.min(ymin, p[2]);
  const span = ymax - ymin, pad = 0.08 * span;
  const sy = (y) => f.top + f.h - (y - ymin + pad) / (span + 2 * pad) * f.h;
  xAxis(svg, f);
  // y axis in mm
  const step = niceStep(span * 1000);
  for (let y = Math.ceil(ymin * 1000 / step) * step; y <= ymax * 1000 + 1e-9; y += step) {
    svg.append(sv("line", {x1: f.left, x2: 900 - f.right, y1: sy(y / 1000), y2: sy(y / 1000), class: "grid"}));
    svg.append(sv("text", {x: f.left - 6, y: sy(y / 1000) + 4, "text-anchor": "end"}, fmt(y, step < 1 ? 2 : 0)));
  }
  svg.append(sv("text", {x: 4, y: f.top + 4}, "y (mm)"));
  drawGround(svg, d, f.sx, sy, f);
  for (const c of d.contacts) {
    if (c.kind === "flat") {
      svg.append(sv("line", {x1: f.sx(c.x_start_m), x2: f.sx(c.x_end_m), y1: sy(0) + 5, y2: sy(0) + 5,
        stroke: "#111827", "stroke-width": 4, "data-contact": "flat"}));
    } else {
      const px = f.sx(c.x_start_m), py = sy(Math.min(...d.y_m.filter((_, i) => Math.abs(d.x_m[i] - c.x_start_m) < 2e-3)) || 0);
      svg.append(sv("path", {d: `M${px},${py + 2} l-5,9 h10 z`, fill: "#111827", "data-contact": "point"}));
    }
  }
  for (const [x, m] of d.payloads) {
    const i = d.x_m.reduce((b, v, j) => (Math.abs(v - x) < Math.abs(d.x_m[b] - x) ? j : b), 0);
    svg.append(sv("rect", {x: f.sx(x) - 5, y: sy(d.y_m[i]) - 12, width: 10, height: 10, fill: "#374151",
      "data-payload": m}));
    svg.append(sv("text", {x: f.sx(x), y: sy(d.y_m[i]) - 16, "text-anchor": "middle"}, `${fmt(m * 1000, 1)} g`));
  }
  stripPaths(svg, d, f.sx, sy);
  const scale = (span + 2 * pad) / f.h / (piezo.robot.length_m / f.w);
  $("scale-note").textContent = `(below: vertical scale x${fmt(1 / scale, 0)})`;
  // segment labels
  for (const seg of piezo.robot.segments) {
    svg.append(sv("text", {x: f.sx((seg.start_m + seg.end_m) / 2), y: f.top + 10, "text-anchor": "middle",
      fill: colourOf(seg)}, seg.label));
  }
}
function drawForces(d) {
  const svg = $("forces"), f = frame(svg, 190);
  const q = d.force_density_N_m, pf = d.point_forces;
  const qmax = Math.max(1e-9, ...q);
  const fmax = Math.max(1e-9, ...pf.map((p) => Math.abs(p[1])));
  const base = f.top + f.h;
  xAxis(svg, f);
  svg.append(sv("line", {x1: f.left, x2: 900 - f.right, y1: base, y2: base, class: "axis"}));
  const sq = (v) => base - v / qmax * f.h * 0.45;
  const pts = [`${f.left},${base}`];
  d.x_m.forEach((x, i) => pts.push(`${f.sx(x).toFixed(2)},${sq(q[i]).toFixed(2)}`));
  pts.push(`${900 - f.right},${base}`);
  svg.append(sv("polygon", {points: pts.join(" "), fill: "#bfdbfe", stroke: "#2563eb", "stroke-width": 1}));
  svg.append(sv("text", {x: 4, y: f.top + 4}, "ground force"));
  if (qmax > 1e-9) svg.append(sv("text", {x: 4, y: f.top + 18, fill: "#2563eb"}, `q max ${fmt(qmax, 3)} N/m`));
  svg.append(sv("text", {x: 4, y: f.top + 32, fill: "#dc2626"}, "point forces"));
  for (const [x, F] of pf) {
    const len = Math.abs(F) / fmax * f.h * 0.9, px = f.sx(x);
    svg.append(sv("line", {x1: px, x2: px, y1: base, y2: base - len, stroke: "#dc2626", "stroke-width": 2.5,
      "data-point-force": F}));
    svg.append(sv("path", {d: `M${px},${base - len - 6} l-4,7 h8 z`, fill: "#dc2626"}));
    svg.append(sv("text", {x: px + 5, y: base - len + 4}, `${fmt(F * 1000, 2)} mN`));
  }
}
function drawScales(d) {
  const box = $("scales"); box.replaceChildren();
  const forces = d.actuator_forces_N, top = Math.max(1e-9, ...forces.map(Math.abs));
  const acts = piezo.robot.actuators;
  forces.forEach((F, k) => {
    const seg = piezo.robot.segments.find((s) => s.actuator === k);
    const row = el("div", {class: "scale", "data-testid": `scale-${k + 1}`, "data-value": F});
    const bar = el("div", {class: "bar"});
    const fill = el("div", {class: "fill"});
    fill.style.width = `${Math.max(0, F) / top * 100}%`;
    fill.style.background = colourOf(seg);
    bar.append(fill);
    row.append(el("span", {}, `${acts[k].label} (${acts[k].type})`), bar, el("span", {class: "val"}, `${fmt(F * 1000, 2)} mN`));
    box.append(row);
  });
}
function drawReadings(d) {
  const t = $("readings"); t.replaceChildren();
  const mm = (v) => `${fmt(v * 1000, 3)} mm`;
  const a = d.asymmetry;
  const rows = [
    ["ground force left / right half", `${fmt(d.half_forces_N[0] * 1000, 2)} / ${fmt(d.half_forces_N[1] * 1000, 2)} mN`],
  ];
  if (a && a.raised_end) {
    rows.push([`asymmetry (${a.raised_end} end raised)`, `exact ${fmt(100 * a.exact_ratio, 2)} %`]);
    if (a.formula_ratio_paper !== null) {
      rows.push(["seesaw formula", `${fmt(100 * a.formula_ratio_paper, 2)} % (paper's F_g,R) / ${fmt(100 * a.formula_ratio_right_half, 2)} % (far half)`]);
    }
  } else rows.push(["asymmetry", "neither end raised alone (seesaw level)"]);
  rows.push(["end clearance left / right", `${mm(d.end_clearance_m[0])} / ${mm(d.end_clearance_m[1])}`]);
  rows.push(["contraction", mm(d.contraction_m)]);
  rows.push(["max height", `${mm(d.max_height_m)} at ${fixed(d.max_height_position_m * 1000, 1)} mm`]);
  rows.push(["largest slope", `${fmt(d.max_slope_rad, 4)} rad`]);
  if (d.platform_forces_N) rows.push(["platform forces", d.platform_forces_N.map((v) => fmt(v * 1000, 2)).join(", ") + " mN"]);
  for (const r of d.clamp_reactions) rows.push([`clamp ${r.side}`, `${fmt(r.force_N * 1000, 3)} mN, ${fmt(r.moment_Nm * 1000, 4)} mN m`]);
  rows.push(["weight", `${fmt(d.weight_N * 1000, 2)} mN`]);
  rows.push(["solver", d.message]);
  for (const [k, v] of rows) { const tr = el("tr"); tr.append(el("td", {}, k), el("td", {}, v)); t.append(tr); }
}
function drawWarnings(d) {
  const ul = $("warnings"); ul.replaceChildren();
  for (const w of d.warnings || []) ul.append(el("li", {}, w));
  const badge = $("badge"), n = (d.warnings || []).length;
  const serious = d.limit || !d.success || d.max_slope_rad > 0.3;
  badge.classList.toggle("hidden", n === 0);
  badge.textContent = serious ? (d.limit ? "limit case" : !d.success ? "not certified" : "beyond small slopes")
    : `${n} warning${n > 1 ? "s" : ""}`;
  badge.title = (d.warnings || []).join("\n");
}

// ------------------------------------------------------------------ robot panel
async function loadRobot(query) {
  const res = await api(`/api/robot${query}`);
  if (!res.ok) { setStatus(res.data.error, true); return; }
  $("robot-toml").value = res.data.toml;
  $("robot-file-name").textContent = res.data.name;
  piezo.robotSpec = res.data.preset ? {preset: res.data.preset} : {toml: res.data.toml, name: res.data.name};
  if (res.data.preset) $("preset").value = res.data.preset;
  useRobot(res.data.robot);
}
function useRobot(info) {
  piezo.robot = info;
  $("robot-name").textContent = `robot ${info.name}: ${info.actuators.length} actuators, ` +
    `${fmt(info.length_m * 1000, 0)} mm, ${fmt(info.mass_kg * 1000, 1)} g`;
  $("robot-errors").replaceChildren();
  piezo.payloads = [];
  buildVoltages(); buildPayloads(); buildGaitTable();
  changed();
}
async function applyRobot() {
  const text = $("robot-toml").value, name = $("robot-file-name").textContent || "robot.toml";
  const res = await api("/api/robot", {robot: {toml: text, name}});
  const ul = $("robot-errors"); ul.replaceChildren();
  if (!res.ok) {
    const fields = res.data.fields && res.data.fields.length ? res.data.fields : [{message: res.data.error}];
    const head = (res.data.error || "").split("\n")[0];
    if (res.data.fields && res.data.fields.length && head !== fields[0].message) ul.append(el("li", {class: "head"}, head));
    for (const f of fields) {
      const li = el("li", {"data-field": f.field || "", "data-line": f.line || ""},
        (f.line ? `line ${f.line}: ` : "") + f.message);
      li.addEventListener("click", () => selectLine(f.line));
      ul.append(li);
    }
    setStatus("the robot file has errors (beside it)", true);
    return;
  }
  piezo.robotSpec = {toml: text, name};
  useRobot(res.data.robot);
}
function selectLine(line) {
  if (!line) return;
  const ta = $("robot-toml"), lines = ta.value.split("\n");
  const start = lines.slice(0, line - 1).join("\n").length + (line > 1 ? 1 : 0);
  ta.focus(); ta.setSelectionRange(start, start + lines[line - 1].length);
}
function download(name, text, type) {
  const a = el("a", {href: URL.createObjectURL(new Blob([text], {type})), download: name});
  document.body.append(a); a.click(); a.remove();
}
function figureSvg() {
  const parts = ["shape-true", "shape", "forces"].map((id) => $(id));
  let y = 0, body = "";
  const style = "<style>text{font:11px sans-serif;fill:#374151}.grid{stroke:#eef0f3}.axis{stroke:#9ca3af}.ground{stroke:#4b5563;stroke-width:1.5}</style>";
  for (const p of parts) {
    const h = Number(p.getAttribute("viewBox").split(" ")[3]);
    body += `<g transform="translate(0,${y})">${p.innerHTML}</g>`; y += h;
  }
  return `<svg xmlns="${SVGNS}" width="900" height="${y}" viewBox="0 0 900 ${y}"><rect width="900" height="${y}" fill="#fff"/>${style}${body}</svg>`;
}
function downloadPng() {
  const svg = figureSvg(), img = new Image();
  img.onload = () => {
    const c = el("canvas", {width: img.width * 2, height: img.height * 2}), ctx = c.getContext("2d");
    ctx.scale(2, 2); ctx.drawImage(img, 0, 0);
    c.toBlob((b) => { const a = el("a", {href: URL.createObjectURL(b), download: "piezocrawl-state.png"});
      document.body.append(a); a.click(); a.remove(); });
  };
  img.src = "data:image/svg+xml;charset=utf-8," + encodeURIComponent(svg);
}

// ------------------------------------------------------------------ gait panel
function buildGaitTable() {
  const t = $("gait-table"); t.replaceChildren();
  const acts = piezo.robot.actuators, on = piezo.robot.on_voltages_V || acts.map(() => 0);
  const head = el("tr"); head.append(el("th", {}, "label"));
  acts.forEach((a) => head.append(el("th", {}, `${a.label} (V)`)));
  t.append(head);
  const n = acts.length;
  const rows = n === 5 ? [[0, 0, 0, 0, on[4]], [0, on[1], on[2], on[3], on[4]], [on[0], on[1], on[2], on[3], 0], [on[0], 0, 0, 0, 0]]
    : [acts.map(() => 0), on.slice()];
  rows.forEach((r, k) => addStep(`step ${k + 1}`, r));
}
function addStep(label, volts) {
  const tr = el("tr");
  const l = el("input", {value: label}); l.style.width = "90px";
  const td = el("td"); td.append(l); tr.append(td);
  volts.forEach((v) => { const c = el("td"); c.append(el("input", {type: "number", value: v, step: 1})); tr.append(c); });
  $("gait-table").append(tr);
}
function gaitSpec() {
  const kind = $("gait-kind").value;
  if (kind === "forward" || kind === "backward") return kind;
  if (kind === "file") return piezo.gaitFile || "forward";
  const steps = [...$("gait-table").querySelectorAll("tr")].slice(1).map((tr) => {
    const inputs = tr.querySelectorAll("input");
    return {label: inputs[0].value, voltages: [...inputs].slice(1).map((i) => Number(i.value))};
  });
  return {name: "custom", steps};
}
async function runGait() {
  const req = {robot: piezo.robotSpec, gait: gaitSpec(), mode: $("gait-mode").value,
    cycles: Math.round(num("gait-cycles", 2)), mu: num("mu", 0.3), incline_deg: num("incline", 0),
    masses: piezo.payloads.map((p) => [p.x_mm / 1000, p.g / 1000]), ground: groundSpec()};
  const ms = num("mu-static", null);
  if (ms !== null) req.mu_static = ms;
  $("gait-error").textContent = "";
  $("run-gait").disabled = true;
  setStatus("simulating the gait...");
  const t0 = performance.now();
  const res = await api("/api/gait", req);
  $("run-gait").disabled = false;
  if (!res.ok) { $("gait-error").textContent = res.data.error; setStatus("gait refused", true); return; }
  piezo.gait = res.data;
  setStatus(`gait simulated in ${fmt((performance.now() - t0) / 1000, 2)} s`);
  drawGaitResult(res.data);
}
function drawGaitResult(g) {
  const pc = $("per-cycle");
  const v = g.steady_per_cycle_m;
  pc.setAttribute("data-value", v === null ? "" : v);
  pc.textContent = v === null ? "slides down" : `${fmt(v * 1e6, 2)} um`;
  $("speed").textContent = g.speed_m_s === null ? "-" : `${fmt(g.speed_m_s * 1e6, 3)} um/s`;
  $("gait-note").textContent = `(${g.gait}, ${g.mode}, ${g.cycles} cycle(s); mean over them ` +
    `${g.per_cycle_m === null ? "-" : fmt(g.per_cycle_m * 1e6, 2)} um; ${g.step_time_s} s per step)` +
    (g.warnings.length ? ` warnings: ${g.warnings.join(" | ")}` : "");
  const t = $("steps"); t.replaceChildren();
  const head = el("tr");
  for (const h of ["step", "left tip", "left foot", "centre", "right foot", "right tip", "anchor", "its slip", "max slip"]) head.append(el("th", {}, h));
  t.append(head);
  const um = (v) => (v === null ? "-" : fixed(v * 1e6, 2));
  for (const s of g.steps) {
    const tr = el("tr");
    for (const c of [s.label, um(s.tips_m[0]), um(s.feet_m[0]), um(s.centre_m), um(s.feet_m[1]), um(s.tips_m[1]), s.anchor, um(s.anchor_slip_m), um(s.max_slip_m)]) tr.append(el("td", {}, c));
    t.append(tr);
  }
  const note = el("tr"); const td = el("td", {colspan: 9, class: "muted"}, "displacements in um (+x forward), first cycle");
  note.append(td); t.append(note);
  startAnimation();
}
const anim = {playing: true, t: 0, last: null, handle: null, frame: 0};
function startAnimation() {
  anim.t = 0; anim.last = null; anim.playing = true; $("anim-play").textContent = "pause";
  if (!anim.handle) anim.handle = requestAnimationFrame(tick);
}
function tick(now) {
  anim.handle = null;
  const g = piezo.gait;
  if (!g || !g.frames.length) return;
  if (anim.playing) {
    if (anim.last !== null) anim.t = (anim.t + (now - anim.last) / 1000 / (0.9 * (g.frames.length - 1))) % 1;
    anim.last = now;
    $("anim-time").value = Math.round(anim.t * 1000);
  } else anim.last = null;
  drawFrame(g, anim.t);
  anim.handle = requestAnimationFrame(tick);
}
function drawFrame(g, t) {
  const frames = g.frames, n = frames.length - 1;
  const pos = t * n, k = Math.min(n - 1, Math.floor(pos)), u = pos - k;
  const a = frames[k], b = frames[k + 1];
  const mix = (p, q) => p.map((v, i) => v + (q[i] - v) * u);
  const x = mix(a.x_m, b.x_m), y = mix(a.y_m, b.y_m);
  const centre = a.centre_m + (b.centre_m - a.centre_m) * u;
  const svg = $("anim");
  svg.setAttribute("data-frame", Number(svg.getAttribute("data-frame")) + 1);
  const f = frame(svg, 150, 56, 14, 12, 22);
  const floor = profileRange(g.ground);
  const ymax = Math.max(floor[1], ...frames.flatMap((fr) => fr.y_m));
  const ymin = Math.min(floor[0], ...frames.flatMap((fr) => fr.y_m));
  const sy = (v) => f.top + f.h - (v - ymin) / (ymax - ymin || 1) * f.h * 0.9;
  xAxis(svg, f);
  groundLine(svg, g.ground, f.sx, sy, f);
  stripPaths(svg, {x_m: x, y_m: y, s_m: a.s_m}, f.sx, sy);
  svg.append(sv("text", {x: 4, y: f.top + 4}, "exaggerated"));
  const label = u < 0.5 ? a.label : b.label;
  $("anim-label").textContent = `${label}; centre moved ${fmt(centre * 1e6, 2)} um`;
  // the centre's motion, on its own magnified axis
  const total = Math.max(1e-9, ...frames.map((fr) => Math.abs(fr.centre_m)));
  const y0 = 185, x0 = 60, w = 780;
  svg.append(sv("line", {x1: x0, x2: x0 + w, y1: y0, y2: y0, class: "axis"}));
  svg.append(sv("text", {x: x0, y: y0 + 18}, "0"));
  svg.append(sv("text", {x: x0 + w, y: y0 + 18, "text-anchor": "end"}, `${fmt(total * 1e6, 1)} um (first cycle)`));
  svg.append(sv("text", {x: 4, y: y0 - 8}, "centre"));
  svg.append(sv("circle", {cx: x0 + centre / total * w, cy: y0, r: 6, fill: "#dc2626"}));
}

// ------------------------------------------------------------------ wiring
async function start() {
  const presets = await api("/api/presets");
  for (const p of presets.data.presets) $("preset").append(el("option", {value: p}, p));
  $("model-toggle").addEventListener("change", (e) => $("voltages").classList.toggle("show-model", e.target.checked));
  $("add-payload").addEventListener("click", () => {
    piezo.payloads.push({x_mm: Math.round(-piezo.robot.length_m * 500), g: 5}); buildPayloads(); changed();
  });
  $("ground-kind").addEventListener("change", groundKindChanged);
  for (const id of ["ground-param", "clamp", "incline"]) $(id).addEventListener("change", changed);
  $("load-preset").addEventListener("click", () => loadRobot(`?preset=${encodeURIComponent($("preset").value)}`));
  $("apply-robot").addEventListener("click", applyRobot);
  $("robot-file").addEventListener("change", async (e) => {
    const file = e.target.files[0];
    if (!file) return;
    if (file.size > 65536) { $("robot-errors").replaceChildren(el("li", {}, `${file.name}: ${file.size} bytes is over the limit of 65536`)); return; }
    $("robot-toml").value = await file.text(); $("robot-file-name").textContent = file.name; applyRobot();
  });
  $("gait-file").addEventListener("change", async (e) => {
    const file = e.target.files[0];
    if (!file) return;
    const text = await file.text();
    piezo.gaitFile = file.name.toLowerCase().endsWith(".csv") ? {csv: text, name: file.name} : {toml: text, name: file.name};
    $("gait-kind").value = "file";
  });
  $("gait-kind").addEventListener("change", () => $("custom-gait").classList.toggle("hidden", $("gait-kind").value !== "custom"));
  $("add-step").addEventListener("click", () => addStep(`step ${$("gait-table").rows.length}`, piezo.robot.actuators.map(() => 0)));
  $("remove-step").addEventListener("click", () => { const t = $("gait-table"); if (t.rows.length > 3) t.deleteRow(-1); });
  $("run-gait").addEventListener("click", runGait);
  $("anim-play").addEventListener("click", () => { anim.playing = !anim.playing; $("anim-play").textContent = anim.playing ? "pause" : "play"; if (anim.playing) startAnimation(); });
  $("anim-time").addEventListener("input", (e) => { anim.playing = false; $("anim-play").textContent = "play"; anim.t = Number(e.target.value) / 1000; });
  $("dl-robot").addEventListener("click", () => download($("robot-file-name").textContent || "robot.toml", $("robot-toml").value, "application/toml"));
  $("dl-state").addEventListener("click", () => download("piezocrawl-state.json", JSON.stringify({request: piezo.lastRequest, answer: piezo.last}, null, 1), "application/json"));
  $("dl-svg").addEventListener("click", () => download("piezocrawl-state.svg", figureSvg(), "image/svg+xml"));
  $("dl-png").addEventListener("click", downloadPng);
  await loadRobot("");
}
start();
