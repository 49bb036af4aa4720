// prescribed studio: the page. Fields come from /api/form (generated from the laws'
// dataclasses); every change is sent, debounced, to /api/simulate and redrawn with uPlot.
"use strict";

const DEBOUNCE_MS = 10;
const COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"];
const PIN_COLORS = ["#8c8c8c", "#c49c94", "#98df8a", "#c5b0d5"];
const AXES = ["φ", "θ", "ψ"];
const MAX_PINS = 4;
const ALIASES = { "simulation.control_dt": "control_rate", "simulation.dt": "control_rate",
                  "controller.kind": "controllers" };

const S = {
  base: null, settings: {}, controllers: [], position: null, form: null, last: null, pins: [],
  seq: 0, drawnSeq: 0, inFlight: false, pending: false, timer: null,
  lastInputAt: null, timing: null, kinds: [], panels: [],
};
window.studio = S;

const $ = (sel, root = document) => root.querySelector(sel);
const el = (tag, attrs = {}, ...children) => {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "text") node.textContent = v; else node.setAttribute(k, v);
  }
  for (const c of children) node.append(c);
  return node;
};

async function post(path, body) {
  const response = await fetch(path, {
    method: "POST", headers: { "content-type": "application/json" }, body: JSON.stringify(body),
  });
  return response;
}

async function postJSON(path, body) {
  const response = await post(path, body);
  let data;
  try { data = await response.json(); } catch (e) {
    data = { error: { field: "", message: `the server answered ${response.status}` } };
  }
  return data;
}

function stateBody() {
  const body = { base: S.base, settings: S.settings, controllers: S.controllers };
  if (S.position) body.position = S.position;  // a flight's position controller
  return body;
}

// ----------------------------------------------------------------------------- errors

function clearErrors() {
  for (const slot of document.querySelectorAll(".error")) slot.textContent = "";
}

function showError(error) {
  clearErrors();
  const field = error.field || "";
  const key = ALIASES[field] || field.replace(/\[\d+\]$/, "");
  let slot = null;
  if (error.controller !== null && error.controller !== undefined && S.panels[error.controller]) {
    const panel = S.panels[error.controller];
    slot = panel.querySelector(`[data-error-for="${CSS.escape(field.replace(/\[\d+\]$/, ""))}"]`)
      || panel.querySelector('[data-error-for="controller"]');
  } else if (key) {
    slot = document.querySelector(`#controls [data-error-for="${CSS.escape(key)}"], ` +
                                  `#mc [data-error-for="${CSS.escape(key)}"]`);
  }
  (slot || $("#error-general")).textContent = error.message;
}

// ----------------------------------------------------------------------------- fields

function numberOrNull(text) {
  if (text === "" || text === null) return null;
  const v = Number(text);
  return Number.isFinite(v) ? v : text;
}

function renderField(spec, value, onChange, errorKey) {
  const div = el("div", { class: "field", "data-field": errorKey });
  div.append(el("label", { text: spec.label || spec.name },
                spec.doc ? el("span", { class: "doc", text: " " + spec.doc }) : ""));
  const inputs = el("div", { class: "inputs" });
  div.append(inputs);
  if (spec.type === "number" || spec.type === "int") {
    const range = el("input", { type: "range", min: spec.min, max: spec.max, step: spec.step,
                                "aria-label": spec.name });
    const num = el("input", { type: "number", step: spec.type === "int" ? 1 : "any",
                              "aria-label": spec.name + " value" });
    const set = (v) => {
      num.value = v === null || v === undefined ? "" : String(v);
      if (v !== null && v !== undefined) range.value = String(v);
      num.placeholder = v === null || v === undefined ? "default" : "";
    };
    set(value);
    range.addEventListener("input", () => { num.value = range.value; onChange(Number(range.value)); });
    num.addEventListener("input", () => {
      const v = numberOrNull(num.value);
      if (typeof v === "number") range.value = String(v);
      onChange(v);
    });
    inputs.append(range, num);
    div._set = set;
  } else if (spec.type === "vector") {
    const box = el("span", { class: "vector" });
    const fields = [0, 1, 2].map((i) => el("input", { type: "number", step: "any",
                                                       "aria-label": `${spec.name}[${i}]` }));
    const set = (v) => fields.forEach((f, i) => { f.value = v && v[i] !== null ? String(v[i]) : ""; });
    set(value);
    for (const f of fields) {
      f.addEventListener("input", () => onChange(fields.map((g) => numberOrNull(g.value))));
      box.append(f);
    }
    inputs.append(box);
    div._set = (v) => { if (Array.isArray(v) && v.length === 3 && !Array.isArray(v[0])) set(v); };
  } else if (spec.type === "enum") {
    const select = el("select", { "aria-label": spec.name });
    for (const c of spec.choices) select.append(el("option", { value: c, text: c }));
    select.value = value;
    select.addEventListener("change", () => onChange(select.value));
    inputs.append(select);
    div._set = (v) => { select.value = v; };
  } else if (spec.type === "bool") {
    const box = el("input", { type: "checkbox", "aria-label": spec.name });
    box.checked = !!value;
    box.addEventListener("change", () => onChange(box.checked));
    inputs.append(box);
    div._set = (v) => { box.checked = !!v; };
  } else {
    const text = el("input", { type: "text", "aria-label": spec.name });
    text.value = JSON.stringify(value);
    text.addEventListener("change", () => {
      try { onChange(JSON.parse(text.value)); } catch (e) { onChange(text.value); }
    });
    inputs.append(text);
    div._set = (v) => { if (document.activeElement !== text) text.value = JSON.stringify(v); };
  }
  div.append(el("div", { class: "error", "data-error-for": errorKey }));
  return div;
}

function renderSettings() {
  const box = $("#settings");
  box.replaceChildren();
  for (const spec of S.form.settings) {
    const value = spec.name in S.settings ? S.settings[spec.name] : spec.value;
    box.append(renderField(spec, value, (v) => {
      S.settings[spec.name] = v;
      changed(spec.name === "actuator.model");
    }, spec.name));
  }
}

function renderPanels() {
  const box = $("#panels");
  box.replaceChildren();
  S.panels = S.form.controllers.map((c, i) => {
    const entry = S.controllers[i];
    const panel = el("details", { "data-kind": c.kind });
    if (i === 0) panel.open = true;
    panel.append(el("summary", { text: `${c.kind} parameters` + (i === 0 ? " (the scenario's)" : "") }));
    panel.append(el("div", { class: "error", "data-error-for": "controller" }));
    for (const spec of c.fields) {
      const value = spec.name in entry.params ? entry.params[spec.name] : spec.value;
      panel.append(renderField(spec, value, (v) => {
        if (v === null) delete entry.params[spec.name]; else entry.params[spec.name] = v;
        changed();
      }, `controller.${spec.name}`));
    }
    box.append(panel);
    return panel;
  });
}

// A flight's position controller: its kind (a change asks for the new kind's fields) and
// its fields, laid over the file's [position] table as a law's are over [controller].
function renderPosition() {
  const section = $("#position-section"), box = $("#position-fields"), select = $("#position-kind");
  section.hidden = !S.position;
  box.replaceChildren();
  select.replaceChildren();
  if (!S.position) return;
  const spec = S.form.position;
  for (const kind of spec.kinds) select.append(el("option", { value: kind, text: kind }));
  select.value = spec.kind;
  for (const field of spec.fields) {
    const value = field.name in S.position.params ? S.position.params[field.name] : field.value;
    box.append(renderField(field, value, (v) => {
      if (v === null) delete S.position.params[field.name]; else S.position.params[field.name] = v;
      changed();
    }, `position.${field.name}`));
  }
}

function renderKinds() {
  const box = $("#kinds");
  box.replaceChildren();
  const chosen = S.controllers.map((c) => c.kind);
  const all = [...S.kinds, ...chosen.filter((k) => !S.kinds.includes(k))];
  for (const kind of all) {
    const box1 = el("input", { type: "checkbox", value: kind, "aria-label": `controller ${kind}` });
    box1.checked = chosen.includes(kind);
    box1.addEventListener("change", () => toggleKind(kind, box1.checked));
    box.append(el("label", {}, box1, " " + kind));
  }
}

function showValues(response) {
  const first = response.runs[0];
  if (S.position && first && first.position_values) {
    for (const div of $("#position-fields").querySelectorAll(".field")) {
      const name = div.dataset.field.replace(/^position\./, "");
      if (name in S.position.params || !(name in first.position_values) || !div._set) continue;
      if (div.contains(document.activeElement)) continue;
      div._set(first.position_values[name]);
    }
  }
  response.runs.forEach((run, i) => {
    const panel = S.panels[i];
    if (!panel || !S.controllers[i]) return;
    for (const div of panel.querySelectorAll(".field")) {
      const name = div.dataset.field.replace(/^controller\./, "");
      if (name in S.controllers[i].params || !(name in run.values) || !div._set) continue;
      if (div.contains(document.activeElement)) continue;
      div._set(run.values[name]);
    }
  });
}

// ----------------------------------------------------------------------------- requests

async function loadForm(base, controllers, position = null) {
  const kinds = controllers.map((c) => ({ kind: c.kind }));
  const asked = { base, controllers: kinds };
  if (position) asked.position = { kind: position.kind };
  const form = await postJSON("/api/form", asked);
  if (form.error) { showError(form.error); return false; }
  clearErrors();
  S.base = base;
  S.form = form;
  S.controllers = form.controllers.map((c, i) => ({
    kind: c.kind, params: controllers[i] ? controllers[i].params || {} : {},
  }));
  S.position = !form.flight ? null : {
    kind: form.position.kind,
    params: position && position.kind === form.position.kind ? position.params || {} : {},
  };
  $("#title").textContent = form.title || "";
  $("#mc").hidden = !!form.flight;  // a flight starts from its [initial] table
  renderKinds();
  renderSettings();
  renderPanels();
  renderPosition();
  changed();
  return true;
}

function changed(immediate = false) {
  S.lastInputAt = performance.now();
  clearTimeout(S.timer);
  S.timer = setTimeout(() => { S.timer = null; send(); }, immediate ? 0 : DEBOUNCE_MS);
}

async function send() {
  if (S.inFlight) { S.pending = true; return; }
  S.inFlight = true;
  const seq = ++S.seq;
  const inputAt = S.lastInputAt;
  const sentAt = performance.now();
  $("#busy").textContent = "simulating…";
  try {
    const response = await postJSON("/api/simulate", stateBody());
    const answeredAt = performance.now();
    if (response.error) showError(response.error);
    else {
      clearErrors();
      await draw(response);
      showValues(response);
      const now = performance.now();
      S.timing = { ms: now - inputAt, server_ms: response.elapsed_ms, seq,
                   wait_ms: sentAt - inputAt, answer_ms: answeredAt - sentAt,
                   draw_ms: now - answeredAt };
      $("#timing").textContent = `input → redraw ${S.timing.ms.toFixed(0)} ms ` +
        `(simulation ${response.elapsed_ms.toFixed(0)} ms)`;
    }
    S.drawnSeq = seq;
    document.body.dataset.drawn = String(seq);
  } catch (e) {
    showError({ field: "", message: `the server did not answer: ${e}` });
  } finally {
    S.inFlight = false;
    $("#busy").textContent = "";
    if (S.pending) { S.pending = false; send(); }
  }
}

async function download(path, name) {
  const response = await post(path, stateBody());
  if (!response.ok) {
    const data = await response.json().catch(() => ({ error: { field: "", message: "failed" } }));
    showError(data.error);
    return;
  }
  const url = URL.createObjectURL(await response.blob());
  const a = el("a", { href: url, download: name });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

// ----------------------------------------------------------------------------- drawing
// Each figure is a model, S.plots[id] = { series: [{ meta, name, x, y }], marks }, drawn by
// one small uPlot chart per row (S.charts[id]). marks.x: vertical lines [{ at, label, color }]
// on every row (ts); marks.y: horizontal lines [{ row, at, color }] (tol, the rotors'
// authority). A redraw with the same series only hands uPlot the new arrays (setData); the
// charts are built again when the series change (pins, controllers, motors). null is a gap.

const SYNC = uPlot.sync("t");  // the time charts share their cursor
const ROW_HEIGHT = 112, SINGLE_HEIGHT = 280, AXIS_WIDTH = 64;
const DASH = { dash: [6, 4], dot: [2, 3] };
S.plots = {};
S.charts = {};

function runSets() {
  const flight = !!S.last.flight;  // pins of the other sort have other curves: left out
  const sets = S.pins.flatMap((pin, p) => (pin.flight === flight
    ? [{ runs: pin.runs, pin: p, label: pin.label }] : []));
  sets.push({ runs: S.last.runs, pin: null, label: "" });
  return sets;
}

function lineStyle(set, i) {
  if (set.pin === null) return { color: COLORS[i % COLORS.length], width: 1.5, dash: null };
  return { color: PIN_COLORS[set.pin % PIN_COLORS.length], width: 1, dash: "dot" };
}

function traceName(set, run, extra) {
  return (set.pin === null ? run.kind : `pin ${set.pin + 1} ${run.kind}`) + (extra ? ` ${extra}` : "");
}

function sameValues(a, b) {
  if (a === b) return true;
  if (a.length !== b.length) return false;
  for (let i = 0; i < a.length; i++) if (a[i] !== b[i]) return false;
  return true;
}

// uPlot's aligned data [x, y1, y2, …]: one x when every series has it, else joined on the
// union of the x values (uPlot.join leaves undefined, which uPlot spans, where a series has
// no point; its nulls stay gaps).
function aligned(series) {
  if (series.every((s) => sameValues(s.x, series[0].x))) return [series[0].x, ...series.map((s) => s.y)];
  return uPlot.join(series.map((s) => [s.x, s.y]));
}

function extendRange(min, max, levels) {
  for (const v of levels) {
    if (v === null || !Number.isFinite(v)) continue;
    min = min === null ? v : Math.min(min, v);
    max = max === null ? v : Math.max(max, v);
  }
  return [min, max];
}

function drawMarks(u, fig, row) {
  const { ctx } = u, { left, top, width, height } = u.bbox, ratio = uPlot.pxRatio || 1;
  ctx.save();
  ctx.beginPath();
  ctx.rect(left, top, width, height);
  ctx.clip();
  ctx.lineWidth = ratio;
  ctx.font = `${11 * ratio}px system-ui, sans-serif`;
  for (const mark of fig.marks.x) {
    const x = Math.round(u.valToPos(mark.at, "x", true));
    ctx.strokeStyle = ctx.fillStyle = mark.color;
    ctx.setLineDash(DASH[mark.dash || "dash"].map((d) => d * ratio));
    ctx.beginPath();
    ctx.moveTo(x, top);
    ctx.lineTo(x, top + height);
    ctx.stroke();
    if (mark.label && row === 0) {  // beside the line, on its left near the right edge
      const w = ctx.measureText(mark.label).width, gap = 3 * ratio;
      ctx.fillText(mark.label, x + gap + w > left + width ? x - gap - w : x + gap, top + 11 * ratio);
    }
  }
  for (const mark of fig.marks.y) {
    if (mark.row !== row) continue;
    const y = Math.round(u.valToPos(mark.at, "y", true));
    ctx.strokeStyle = mark.color;
    ctx.setLineDash(DASH.dot.map((d) => d * ratio));
    ctx.beginPath();
    ctx.moveTo(left, y);
    ctx.lineTo(left + width, y);
    ctx.stroke();
  }
  ctx.restore();
}

function decade(v) {
  return v !== null && v > 0 && Math.abs(Math.log10(v) - Math.round(Math.log10(v))) < 1e-9;
}

function logTicks(u, splits) {
  return splits.map((v) => (decade(v) ? `1e${Math.round(Math.log10(v))}` : ""));
}

function chartOptions(holder, fig, r, width) {
  const row = fig.rows[r], last = r === fig.rows.length - 1;
  const yRange = (u, min, max) => {
    [min, max] = extendRange(min, max, holder.fig.marks.y.filter((m) => m.row === r).map((m) => m.at));
    if (fig.bars) return [0, max === null ? 1 : 1.05 * max];
    if (fig.log) return min === null ? [1e-6, 1] : uPlot.rangeLog(min, max, 10, true);
    return min === null ? [-1, 1] : uPlot.rangeNum(min, max, 0.1, true);
  };
  const xRange = (u, min, max) => {
    if (fig.bars && min !== null) {  // the bins' edges, not their centres
      min -= holder.fig.binWidth / 2;
      max += holder.fig.binWidth / 2;
    }
    [min, max] = extendRange(min, max, holder.fig.marks.x.map((m) => m.at));
    return min === null ? [0, 1] : min === max ? [min - 0.5, max + 0.5] : [min, max];
  };
  return {
    width, height: fig.rows.length > 1 ? ROW_HEIGHT + (last ? 30 : 0) : SINGLE_HEIGHT,
    legend: { show: false },
    cursor: fig.bars ? { drag: { x: false, y: false } } : { sync: { key: SYNC.key } },
    scales: { x: { time: false, range: xRange },
              y: fig.log ? { distr: 3, log: 10, range: yRange } : { range: yRange } },
    axes: [
      last ? { label: fig.xLabel, labelSize: 16, size: 30 }
        : { values: (u, splits) => splits.map(() => ""), size: 4, ticks: { show: false } },
      { label: row.label, labelSize: 16, size: AXIS_WIDTH - 16,
        ...(fig.log ? { values: logTicks,
                        grid: { filter: (u, splits) => splits.map((v) => (decade(v) ? v : null)) } }
          : {}) },
    ],
    series: [{}, ...row.series.map((s) => ({
      label: s.name, stroke: s.color, width: s.width, dash: s.dash ? DASH[s.dash] : undefined,
      alpha: s.alpha === undefined ? 1 : s.alpha, points: { show: false }, spanGaps: false,
      ...(fig.bars ? { fill: s.color, paths: uPlot.paths.bars({ size: [1, Infinity], gap: 1 }) } : {}),
    }))],
    hooks: { draw: [(u) => drawMarks(u, holder.fig, r)] },
  };
}

function renderLegend(fig) {
  const legend = el("div", { class: "legend" });
  const seen = new Set();
  for (const row of fig.rows) {
    for (const s of row.series) {
      if (seen.has(s.name)) continue;
      seen.add(s.name);
      const swatch = el("span", { class: "swatch" });
      swatch.style.borderTopColor = s.color;
      swatch.style.borderTopStyle = s.dash === "dot" ? "dotted" : s.dash ? "dashed" : "solid";
      swatch.style.opacity = s.alpha === undefined ? 1 : s.alpha;
      const item = el("button", { type: "button", class: "entry", "data-name": s.name }, swatch, s.name);
      legend.append(item);
    }
  }
  return legend;
}

function toggleSeries(holder, name, item) {
  const show = item.classList.toggle("off") === false;
  holder.charts.forEach((u, r) => holder.fig.rows[r].series.forEach((s, i) => {
    if (s.name === name) u.setSeries(i + 1, { show });
  }));
}

// Draw figure `fig` ({ rows: [{ label, series }], marks, log, bars, xLabel, title }) in the
// div `id`: the model is kept in S.plots[id], what uPlot draws is read from it.
function render(id, fig) {
  const div = document.getElementById(id);
  div.hidden = false;
  S.plots[id] = { series: fig.rows.flatMap((row) => row.series.map((s) => ({
    meta: s.meta, name: s.name, x: s.x, y: s.y }))), marks: fig.marks };
  const key = JSON.stringify([fig.title, fig.log, fig.bars, fig.rows.map((row) => [row.label,
    row.series.map((s) => [s.name, s.color, s.width, s.dash, s.alpha])])]);
  let holder = S.charts[id];
  if (holder && holder.key === key) {
    holder.fig = fig;
    holder.title.textContent = fig.title;
    fig.rows.forEach((row, r) => holder.charts[r].setData(aligned(row.series)));
    return;
  }
  if (holder) holder.charts.forEach((u) => u.destroy());
  const title = el("div", { class: "title", text: fig.title });
  holder = { key, fig, title, charts: [] };
  S.charts[id] = holder;
  const legend = renderLegend(fig);
  legend.addEventListener("click", (e) => {
    const item = e.target.closest(".entry");
    if (item) toggleSeries(holder, item.dataset.name, item);
  });
  div.replaceChildren(title, legend);
  const width = Math.max(200, div.clientWidth);
  holder.charts = fig.rows.map((row, r) => new uPlot(chartOptions(holder, fig, r, width),
                                                      aligned(row.series), div));
  if (!div._observer) {
    div._observer = new ResizeObserver(() => {
      const now = S.charts[id], w = Math.max(200, div.clientWidth);
      if (now && now.charts.length && w !== now.charts[0].width) {
        now.charts.forEach((u) => u.setSize({ width: w, height: u.height }));
      }
    });
    div._observer.observe(div);
  }
}

function hide(id) {
  const holder = S.charts[id];
  if (holder) holder.charts.forEach((u) => u.destroy());
  delete S.charts[id];
  delete S.plots[id];
  const div = document.getElementById(id);
  div.replaceChildren();
  div.hidden = true;
}

function tsMarks(ts) {
  return ts === null || ts === undefined ? [] : [{ at: ts, label: "ts", color: "#888", dash: "dash" }];
}

function lineSeries(run, set, i, y, what, axis, extra = {}) {
  return { x: run.traces.t, y, name: traceName(set, run, extra.suffix), ...lineStyle(set, i),
           ...extra.style, meta: { kind: run.kind, what, axis, pin: set.pin } };
}

function axisRows(key, units, names = AXES) {
  const rows = names.map((name) => ({ label: `${name} ${units}`, series: [] }));
  for (const set of runSets()) {
    set.runs.forEach((run, i) => rows.forEach((row, a) => row.series.push(
      lineSeries(run, set, i, run.traces[key][a], key, a))));
  }
  return rows;
}

// The values a log axis can place: a value ≤ 0 is a gap there.
function positive(y) {
  return y.some((v) => v !== null && v <= 0) ? y.map((v) => (v !== null && v > 0 ? v : null)) : y;
}

async function draw(response) {
  S.last = response;
  if (response.flight) return drawFlight(response);
  for (const id of FLIGHT_PLOTS) hide(id);
  hidePath();
  const ts = response.ts, first = response.runs[0];
  const figure = (title, rows, more = {}) => ({
    title, rows, xLabel: "t (s)", log: false, bars: false, marks: { x: tsMarks(ts), y: [] }, ...more });
  const attitude = axisRows("theta", "(rad)");
  attitude.forEach((row, a) => row.series.push({
    x: first.traces.t, y: first.traces.theta_d[a], name: "Θd", color: "#000", width: 1,
    dash: "dash", meta: { kind: null, what: "theta_d", axis: a, pin: null } }));
  render("plot-attitude", figure("Θ and Θd against t (s)", attitude));
  render("plot-z1", figure("z1 = Θ − Θd against t (s)", axisRows("z1", "(rad)")));
  const norms = [];
  for (const set of runSets()) {
    set.runs.forEach((run, i) => norms.push(
      lineSeries(run, set, i, positive(run.traces.z1_norm), "z1_norm", null)));
  }
  const tolMark = { row: 0, at: response.tol, color: "#0a7a2f" };
  render("plot-z1-log", figure("max|z1| (rad), log scale", [{ label: "max|z1| (rad)", series: norms }],
                               { log: true, marks: { x: tsMarks(ts), y: [tolMark] } }));
  const authority = (response.authority || []).flatMap((a, row) => [a, -a].map(
    (at) => ({ row, at, color: "#b00020" })));
  render("plot-torque", figure("τ commanded against t (s)",
                               axisRows("tau", "(N·m)", ["τ1", "τ2", "τ3"]),
                               { marks: { x: tsMarks(ts), y: authority } }));
  const motors = [];
  for (const set of runSets()) {
    set.runs.forEach((run, i) => {
      if (!run.traces.motor_speed) return;
      run.traces.motor_speed.forEach((w, m) => motors.push(lineSeries(run, set, i, w, "motor_speed", m, {
        suffix: `w${m + 1}`, style: { width: 1, alpha: 0.5 + 0.5 * (m === 0) } })));
    });
  }
  if (motors.length) {
    render("plot-motors", figure("motor speeds (rad/s)", [{ label: "ω (rad/s)", series: motors }]));
  } else hide("plot-motors");
  renderMetrics(response);
  await new Promise((resolve) => requestAnimationFrame(() => resolve()));
}

// ----------------------------------------------------------------------------- flights

const FLIGHT_PLOTS = ["plot-position", "plot-position-error", "plot-rates", "plot-thrust"];
const XYZ = ["x", "y", "z"];

function hidePath() {
  $("#plot-path3d").hidden = true;
}

// The 3-D path: every run's p (pins dotted) and the first run's r_d (black, dashed).
function drawPath(response) {
  const div = $("#plot-path3d");
  div.hidden = false;
  if (!S.pathView) {
    div.append(el("div", { class: "title", text: "flown path p and reference r_d (m); drag to rotate" }));
    S.pathLegend = el("div", { class: "legend" });
    div.append(S.pathLegend);
    S.pathView = new PathView(div, (view) => { S.view3d = view; });
    S.view3d = S.pathView.view;
  }
  const series = [];
  for (const set of runSets()) {
    set.runs.forEach((run, i) => {
      const style = lineStyle(set, i);
      series.push({ name: traceName(set, run), color: style.color, width: style.width,
                    dash: style.dash ? DASH[style.dash] : null, x: run.traces.position[0],
                    y: run.traces.position[1], z: run.traces.position[2],
                    meta: { kind: run.kind, what: "position", pin: set.pin } });
    });
  }
  const first = response.runs[0].traces;
  series.push({ name: "r_d", color: "#000", width: 1, dash: DASH.dash, x: first.position_ref[0],
                y: first.position_ref[1], z: first.position_ref[2],
                meta: { kind: null, what: "position_ref", pin: null } });
  S.plots["plot-path3d"] = { series, marks: null };
  S.pathLegend.replaceChildren(...series.map((s) => {
    const swatch = el("span", { class: "swatch" });
    swatch.style.borderTopColor = s.color;
    swatch.style.borderTopStyle = s.dash ? "dashed" : "solid";
    return el("span", { class: "entry" }, swatch, s.name);
  }));
  S.pathView.setSeries(series);
}

async function drawFlight(response) {
  const first = response.runs[0];
  const figure = (title, rows, more = {}) => ({
    title, rows, xLabel: "t (s)", log: false, bars: false, marks: { x: [], y: [] }, ...more });
  hide("plot-z1");
  hide("plot-z1-log");
  drawPath(response);
  const position = axisRows("position", "(m)", XYZ);
  position.forEach((row, a) => row.series.push({
    x: first.traces.t, y: first.traces.position_ref[a], name: "r_d", color: "#000", width: 1,
    dash: "dash", meta: { kind: null, what: "position_ref", axis: a, pin: null } }));
  render("plot-position", figure("p and r_d against t (s)", position));
  const errors = [];
  for (const set of runSets()) {
    set.runs.forEach((run, i) => errors.push(
      lineSeries(run, set, i, run.traces.position_error, "position_error", null)));
  }
  render("plot-position-error", figure("position error ‖p − r_d‖ (m)",
                                       [{ label: "‖p − r_d‖ (m)", series: errors }]));
  const attitude = axisRows("theta", "(rad)");
  attitude.forEach((row, a) => row.series.push({
    x: first.traces.t, y: first.traces.theta_d[a], name: "Θd", color: "#000", width: 1,
    dash: "dash", meta: { kind: null, what: "theta_d", axis: a, pin: null } }));
  render("plot-attitude", figure("Θ and Θd against t (s)", attitude));
  render("plot-rates", figure("ω against t (s)", axisRows("rate", "(rad/s)", ["p", "q", "r"])));
  render("plot-torque", figure("τ commanded against t (s)", axisRows("tau", "(N·m)", ["τ1", "τ2", "τ3"])));
  const thrust = [];
  for (const set of runSets()) {
    set.runs.forEach((run, i) => thrust.push(lineSeries(run, set, i, run.traces.thrust, "thrust", null)));
  }
  render("plot-thrust", figure("thrust commanded (N)", [{ label: "f (N)", series: thrust }]));
  const motors = [];
  for (const set of runSets()) {
    set.runs.forEach((run, i) => run.traces.motor_speed.forEach((w, m) => motors.push(
      lineSeries(run, set, i, w, "motor_speed", m, {
        suffix: `w${m + 1}`, style: { width: 1, alpha: 0.5 + 0.5 * (m === 0) } }))));
  }
  render("plot-motors", figure("rotor speeds (rad/s)", [{ label: "ω (rad/s)", series: motors }]));
  renderMetrics(response);
  await new Promise((resolve) => requestAnimationFrame(() => resolve()));
}

// A histogram of `values`: ⌈√n⌉ bins (5 to 40) of equal width over their range.
function histogram(values) {
  let lo = Math.min(...values), hi = Math.max(...values);
  if (!(hi - lo > 1e-9)) { lo -= 0.05; hi += 0.05; }
  const bins = Math.min(40, Math.max(5, Math.ceil(Math.sqrt(values.length))));
  const width = (hi - lo) / bins;
  const counts = new Array(bins).fill(0);
  for (const v of values) counts[Math.min(bins - 1, Math.floor((v - lo) / width))] += 1;
  return { centres: counts.map((_, b) => lo + (b + 0.5) * width), counts, width };
}

const METRICS = [
  ["status", "status", null], ["error_at_ts", "max|z1| at ts (rad)", 2],
  ["error_after_ts", "max|z1| after ts (rad)", 2], ["steady_error", "steady max|z1| (rad)", 3],
  ["peak_torque", "peak |τ| (N·m)", 3], ["settling_time", "settling (s)", 3],
  ["saturation_time", "saturated (s)", 3],
];

function formatValue(value, digits) {
  if (value === null || value === undefined) return "—";
  if (digits === null) return String(value);
  if (digits === 2) return value.toExponential(2);
  return Number(value.toPrecision(digits)).toString();
}

const FLIGHT_METRICS = [
  ["status", "status", null], ["position_rmse", "position RMSE (m)", 3],
  ["position_max_error", "max ‖p − r_d‖ (m)", 3], ["final_position_error", "final ‖p − r_d‖ (m)", 3],
  ["attitude_rmse", "attitude RMSE (rad)", 3], ["attitude_max_error", "max attitude error (rad)", 3],
  ["thrust_peak", "peak thrust (N)", 3], ["torque_peak_x", "peak |τ1| (N·m)", 3],
  ["torque_peak_y", "peak |τ2| (N·m)", 3], ["torque_peak_z", "peak |τ3| (N·m)", 3],
  ["saturation_time", "saturated (s)", 3], ["energy", "energy (J)", 4],
];

function renderMetrics(response) {
  const head = $("#metrics thead"), body = $("#metrics tbody");
  const claims = response.runs[0].verdicts.map((v) => v.claim);
  const metrics = response.flight ? FLIGHT_METRICS : METRICS;
  head.replaceChildren(el("tr", {}, el("th", { text: "controller" }),
                          ...metrics.map(([, label]) => el("th", { text: label })),
                          ...claims.map((c) => el("th", { text: c }))));
  body.replaceChildren(...response.runs.map((run) => {
    const row = el("tr", { "data-kind": run.kind }, el("td", { text: run.kind }));
    for (const [key, , digits] of metrics) {
      row.append(el("td", { "data-metric": key, "data-value": JSON.stringify(run.metrics[key]),
                            text: formatValue(run.metrics[key], digits) }));
    }
    for (const v of run.verdicts) {
      const word = v.holds === true ? "holds" : v.holds === false ? "fails" : "—";
      const cls = v.holds === true ? "holds" : v.holds === false ? "fails" : "na";
      row.append(el("td", { class: cls, title: v.detail, "data-claim": v.claim, text: word },
                    el("span", { class: "detail", text: v.detail })));
    }
    return row;
  }));
}

// ----------------------------------------------------------------------------- actions

async function toggleKind(kind, on) {
  let next = S.controllers.filter((c) => c.kind !== kind);
  if (on) next = [...next, { kind, params: {} }];
  if (!next.length) { renderKinds(); return; }
  if (!(await loadForm(S.base, next, S.position))) renderKinds();
}

async function addCustomKind() {
  const kind = $("#custom-kind").value.trim();
  if (!kind || S.controllers.some((c) => c.kind === kind)) return;
  await toggleKind(kind, true);
}

async function uploadFile(file) {
  if (!file) return;
  if (file.size > S.limits.upload) {
    showError({ field: "upload", message: `${file.name} is larger than the ${S.limits.upload} ` +
                "byte limit on input files" });
    return;
  }
  const text = await file.text();
  const previous = S.settings;
  S.settings = {};
  if (!(await loadForm({ upload: text, name: file.name }, []))) S.settings = previous;
}

async function monteCarlo() {
  const runs = numberOrNull($("#mc-runs").value);
  $("#mc-result").textContent = "running…";
  const out = await postJSON("/api/monte-carlo", { ...stateBody(), runs });
  if (out.error) { $("#mc-result").textContent = ""; showError(out.error); return; }
  const what = out.metric === "error_at_ts" ? "max|z1| at ts" : "steady max|z1|";
  const statuses = Object.entries(out.statuses).map(([k, v]) => `${k} ${v}`).join(", ");
  $("#mc-result").textContent = `success ${out.success} / ${out.runs} ` +
    `(${(100 * out.fraction).toFixed(1)} %: status ok and ${what} ≤ ${out.tol} rad); ${statuses}`;
  const logs = out.errors.filter((e) => e !== null && e > 0).map((e) => Math.log10(e));
  if (!logs.length) hide("plot-mc");
  else {
    const bins = histogram(logs);
    render("plot-mc", {
      title: `log10 ${what} (rad), ${out.runs} initial states`, xLabel: `log10 ${what} (rad)`,
      log: false, bars: true, binWidth: bins.width,
      marks: { x: [{ at: Math.log10(out.tol), label: "tol", color: "#0a7a2f", dash: "dot" }], y: [] },
      rows: [{ label: "runs", series: [{
        x: bins.centres, y: bins.counts, name: what, color: COLORS[0], width: 1,
        meta: { kind: S.controllers[0].kind, what: out.metric, axis: null, pin: null } }] }],
    });
  }
  S.monteCarlo = out;
}

async function init() {
  const options = await (await fetch("/api/options")).json();
  S.kinds = options.kinds;
  S.limits = options.limits;
  const select = $("#scenario");
  for (const name of options.scenarios) select.append(el("option", { value: name, text: name }));
  select.value = options.initial;
  select.addEventListener("change", () => { S.settings = {}; loadForm({ scenario: select.value }, []); });
  $("#upload").addEventListener("change", (e) => uploadFile(e.target.files[0]));
  $("#add-kind").addEventListener("click", addCustomKind);
  $("#pin").addEventListener("click", () => {
    if (!S.last) return;
    S.pins.push({ runs: S.last.runs, label: S.last.runs.map((r) => r.kind).join(", "),
                  flight: !!S.last.flight });
    if (S.pins.length > MAX_PINS) S.pins.shift();
    draw(S.last);
  });
  $("#unpin").addEventListener("click", () => { S.pins = []; if (S.last) draw(S.last); });
  $("#download-toml").addEventListener("click", () => (S.controllers.length > 1
    ? download("/api/scenarios.zip", "scenarios.zip")
    : download("/api/scenario.toml", "scenario.toml")));
  $("#download-csv").addEventListener("click", () => download("/api/trajectory.csv", "trajectory.csv"));
  $("#mc-run").addEventListener("click", monteCarlo);
  $("#position-kind").addEventListener("change", (e) => {
    loadForm(S.base, S.controllers, { kind: e.target.value, params: {} });
  });
  await loadForm({ scenario: options.initial }, []);
}

init();
