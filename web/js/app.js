// The page: wires the map, the tools, the settings, the flights, playback, charts and the
// "why" heat map together. The map document (obstacles, bounds, start, goal, time budget) is
// app.doc; every finished edit goes through app.commit() into the undo history.

import * as api from './api.js';
import { Camera } from './view.js';
import { History } from './history.js';
import { TOOLS, closePolygon, installTools } from './tools.js';
import { render } from './render.js';
import { Settings, fieldLabel } from './settings.js';
import { SelectionPanel } from './selection.js';
import { Playback, stepIndexAt } from './playback.js';
import { Charts } from './charts.js';
import { HeatMap, terms } from './heatmap.js';
import { JsonDialog, normaliseRequest } from './io.js';
import { MODES, MODE_LABEL } from './modes.js';
import { DEG, clone, fmt, obstacleBox } from './geom.js';

const $ = (id) => document.getElementById(id);

const EMPTY_DOC = {
  world: { obstacles: [], bounds: { min: [-50, -150], max: [350, 150] } },
  start: { position: [0, 0], heading: 0, velocity: [10, 0, 0] },
  goal: { position: [300, 0], radius: 5 },
  max_time: 300,
};

const canvas = $('map');
const app = {
  canvas,
  ctx: canvas.getContext('2d'),
  cam: new Camera(),
  doc: clone(EMPTY_DOC),
  history: new History(),
  sel: null,
  tool: 'select',
  draft: null,
  flights: {}, // mode -> { request, reply?, error?, radius }
  flightsStale: false,
  time: 0,
  why: null, // { mode, index, state, reply? }
  showPredicted: true,
  errorTarget: null,
  radius: 1.5,
  vehicleRadius: () => app.radius,
};

let scenarios = [];
let frame = 0;
let flying = false;
let flightGen = 0; // bumped whenever the flights are cleared, so late replies of old flights are dropped

app.redraw = () => {
  if (frame) return;
  frame = requestAnimationFrame(() => {
    frame = 0;
    render(app);
  });
  $('btn-undo').disabled = !app.history.canUndo();
  $('btn-redo').disabled = !app.history.canRedo();
  $('btn-delete').disabled = !(app.sel && app.sel.kind === 'obstacle');
};

app.commit = () => {
  if (app.history.commit(app.doc)) afterMapChange();
  selection.render();
  app.redraw();
};

function afterMapChange() {
  if (Object.keys(app.flights).length) app.flightsStale = true;
  app.errorTarget = null;
  selection.setError(null);
  renderMapFields();
  renderLegend();
}

app.select = (ref) => {
  app.sel = ref;
  selection.render();
  app.redraw();
};

app.setTool = (tool) => {
  if (app.draft && app.draft.type === 'polygon' && tool !== 'polygon') app.draft = null;
  app.tool = tool;
  for (const b of document.querySelectorAll('#toolbar [data-tool]')) b.setAttribute('aria-pressed', String(b.dataset.tool === tool));
  $('hint').textContent = TOOLS[tool];
  canvas.style.cursor = tool === 'select' || tool === 'pan' ? 'grab' : 'crosshair';
  app.redraw();
};

app.deleteSelected = () => {
  if (!app.sel || app.sel.kind !== 'obstacle') return;
  app.doc.world.obstacles.splice(app.sel.index, 1);
  app.sel = null;
  app.commit();
};

app.showCoords = (w) => {
  $('coords').textContent = `x ${fmt(w[0], 1)} m (north)  y ${fmt(w[1], 1)} m (east)`;
};

/** The trajectory step nearest screen point s, within 6 px: { mode, index } or null. */
app.trajectoryPointAt = (s) => {
  let best = null;
  let bestD = 6;
  for (const mode of MODES) {
    const tr = app.flights[mode]?.reply?.trajectory;
    if (!tr) continue;
    tr.forEach((p, index) => {
      const q = app.cam.toScreen(p.position);
      const d = Math.hypot(q[0] - s[0], q[1] - s[1]);
      if (d < bestD) {
        bestD = d;
        best = { mode, index };
      }
    });
  }
  return best;
};

function setDoc(doc) {
  app.doc = doc;
  if (app.sel && app.sel.kind === 'obstacle' && !doc.world.obstacles[app.sel.index]) app.sel = null;
  afterMapChange();
  selection.render();
  app.redraw();
}

function undo() {
  const d = app.history.undo();
  if (d) setDoc(d);
}

function redo() {
  const d = app.history.redo();
  if (d) setDoc(d);
}

function fitView() {
  const b = app.doc.world.bounds;
  let box;
  if (b) box = [b.min[0], b.min[1], b.max[0], b.max[1]];
  else {
    const boxes = app.doc.world.obstacles.map(obstacleBox);
    const pts = [app.doc.start.position, app.doc.goal.position];
    boxes.push(...pts.map((p) => [p[0] - 10, p[1] - 10, p[0] + 10, p[1] + 10]));
    box = [0, 1, 2, 3].map((k) => (k < 2 ? Math.min : Math.max)(...boxes.map((x) => x[k])));
  }
  app.cam.fit(box);
  app.redraw();
}

// ---- The map fields (bounds, time budget) ----

function renderMapFields() {
  const b = app.doc.world.bounds;
  $('bounds-on').checked = !!b;
  const v = b || EMPTY_DOC.world.bounds;
  [['bmin-x', v.min[0]], ['bmin-y', v.min[1]], ['bmax-x', v.max[0]], ['bmax-y', v.max[1]]].forEach(([id, x]) => {
    $(id).value = String(x);
    $(id).disabled = !b;
  });
  $('max-time').value = app.doc.max_time ?? '';
  $('map-error').textContent = '';
  document.querySelectorAll('#sec-map .field').forEach((f) => f.classList.remove('invalid'));
}

function readMapFields() {
  const n = (id) => Number($(id).value);
  app.doc.world.bounds = $('bounds-on').checked ? { min: [n('bmin-x'), n('bmin-y')], max: [n('bmax-x'), n('bmax-y')] } : null;
  const t = $('max-time').value.trim();
  app.doc.max_time = t === '' ? undefined : Number(t);
  if (app.doc.max_time === undefined) delete app.doc.max_time;
  app.commit();
}

// ---- Requests ----

function exportMode() {
  const on = MODES.filter((m) => $(`mode-${m}`).checked);
  return on.includes('hybrid') || !on.length ? 'hybrid' : on[0];
}

function buildRequest(mode) {
  const { vehicle, planner } = settings.read();
  planner.mode = mode;
  planner.objective = $('objective').value;
  const world = { obstacles: clone(app.doc.world.obstacles) };
  if (app.doc.world.bounds) world.bounds = clone(app.doc.world.bounds);
  const req = { vehicle, planner, world, start: clone(app.doc.start), goal: clone(app.doc.goal) };
  if (app.doc.max_time !== undefined) req.max_time = app.doc.max_time;
  return req;
}

/** Load a request (scenario, import) into the map and the settings; returns a problem or null. */
function loadRequest(v, { fit = true } = {}) {
  const { request: r, problem } = normaliseRequest(v);
  if (problem) return problem;
  const st = r.start;
  const doc = {
    world: { obstacles: clone(r.world.obstacles), bounds: r.world.bounds ? clone(r.world.bounds) : null },
    start: { position: [...st.position], heading: st.heading ?? 0, velocity: st.velocity ? [...st.velocity] : [0, 0, 0] },
    goal: { position: [...r.goal.position], radius: r.goal.radius ?? 5 },
  };
  if (r.max_time !== undefined) doc.max_time = r.max_time;
  settings.load(r.vehicle || {}, r.planner || {});
  app.radius = settings.read().vehicle.radius ?? 1.5;
  const objective = r.planner && r.planner.objective;
  $('objective').value = objective === 'paper' || objective === 'navigation' ? objective : 'progress';
  app.sel = null;
  clearFlights();
  app.doc = doc;
  app.history.commit(doc);
  setDoc(doc);
  app.flightsStale = false;
  clearErrors();
  if (fit) fitView();
  return null;
}

// ---- Flying ----

function clearFlights() {
  flightGen += 1;
  app.flights = {};
  app.flightsStale = false;
  app.why = null;
  heat.clear();
  $('why-error').textContent = '';
  playback.pause();
  playback.setDuration(0);
  renderResults();
  renderLegend();
  charts.draw(app.flights, 0);
}

function clearErrors() {
  $('fly-error').textContent = '';
  settings.clearErrors();
  selection.setError(null);
  app.errorTarget = null;
  $('map-error').textContent = '';
  document.querySelectorAll('#sec-map .field').forEach((f) => f.classList.remove('invalid'));
}

function setBusy(busy) {
  flying = busy;
  $('btn-fly').disabled = busy;
  $('btn-fly').textContent = busy ? 'Flying…' : 'Fly';
}

async function fly() {
  if (flying) return;
  clearErrors();
  const modes = MODES.filter((m) => $(`mode-${m}`).checked);
  if (!modes.length) {
    $('fly-error').textContent = 'Tick at least one mode to fly.';
    return;
  }
  clearFlights();
  const gen = flightGen;
  setBusy(true);
  const t0 = performance.now();
  $('fly-status').textContent = `simulating ${modes.join(', ')}…`;
  for (const m of modes) app.flights[m] = { pending: true };
  renderResults();
  await Promise.all(modes.map(async (mode) => {
    const request = buildRequest(mode);
    const res = await api.simulate(request);
    if (gen !== flightGen) return;
    app.flights[mode] = res.ok ? { request, reply: res.data, radius: app.radius } : { request, error: res.error };
    renderResults();
    renderLegend();
    updateDuration();
    app.redraw();
  }));
  setBusy(false);
  if (gen !== flightGen) {
    $('fly-status').textContent = 'the map changed: that flight was dropped';
    return;
  }
  const failed = modes.filter((m) => app.flights[m].error);
  $('fly-status').textContent = `done in ${fmt((performance.now() - t0) / 1000, 1)} s`;
  if (failed.length) showServiceErrors(failed.map((m) => ({ what: m, error: app.flights[m].error })), 'fly');
  if (modes.some((m) => app.flights[m].reply)) {
    playback.set(0);
    playback.play();
  }
}

function updateDuration() {
  const ends = MODES.map((m) => app.flights[m]?.reply?.trajectory).filter((t) => t && t.length).map((t) => t[t.length - 1].t);
  playback.setDuration(ends.length ? Math.max(...ends) : 0);
  charts.draw(app.flights, app.time);
}

/** Show service errors in plain words near their cause. list: [{ what, error }]. */
function showServiceErrors(list, where) {
  const groups = new Map();
  for (const { what, error } of list) {
    const k = `${error.code}|${error.field}|${error.message}`;
    if (!groups.has(k)) groups.set(k, { error, whats: [] });
    groups.get(k).whats.push(what);
  }
  const lines = [];
  for (const { error, whats } of groups.values()) {
    const label = fieldLabel(error.field);
    const fieldText = error.field ? ` (field ${error.field}${label ? `: ${label}` : ''})` : '';
    const status = error.status ? `HTTP ${error.status}, ${error.code}` : error.code;
    lines.push(`${where === 'fly' ? `${whats.join(', ')}: ` : ''}the service said: ${error.message}${fieldText} [${status}]`);
    markField(error.field, `${error.message}${fieldText}`);
  }
  $(where === 'fly' ? 'fly-error' : 'why-error').textContent = lines.join('\n');
}

function markField(field, message) {
  if (!field) return;
  if (settings.showError(field, message)) return;
  if (field === 'planner.objective' || field === 'planner.mode') return;
  const m = /^world\.obstacles\.(\d+)/.exec(field);
  if (m && app.doc.world.obstacles[Number(m[1])]) {
    app.errorTarget = { kind: 'obstacle', index: Number(m[1]) };
    app.sel = { kind: 'obstacle', index: Number(m[1]) };
    selection.setError({ path: field, message });
    app.redraw();
    return;
  }
  if (field.startsWith('start') || field.startsWith('goal')) {
    app.sel = { kind: field.startsWith('start') ? 'start' : 'goal' };
    selection.setError({ path: field, message });
    app.redraw();
    return;
  }
  if (field.startsWith('world.bounds') || field === 'max_time') {
    $('sec-map').open = true;
    $('map-error').textContent = message;
    document.querySelectorAll('#sec-map .field').forEach((f) => {
      if (field.startsWith(f.dataset.field)) f.classList.add('invalid');
    });
  }
}

function renderResults() {
  const tbody = document.querySelector('#results tbody');
  tbody.innerHTML = '';
  for (const mode of MODES) {
    const fl = app.flights[mode];
    if (!fl) continue;
    const tr = document.createElement('tr');
    tr.dataset.mode = mode;
    const cell = (field, text, cls) => {
      const td = document.createElement('td');
      td.dataset.mode = mode;
      td.dataset.field = field;
      td.textContent = text;
      if (cls) td.className = cls;
      tr.append(td);
      return td;
    };
    const name = document.createElement('td');
    name.innerHTML = `<i class="sw" data-mode="${mode}"></i>`;
    name.append(mode);
    tr.append(name);
    if (fl.pending) {
      cell('outcome', 'flying…');
      ['time', 'path_length', 'min_clearance'].forEach((f) => cell(f, ''));
    } else if (fl.error) {
      cell('outcome', 'error', 'o-error').title = fl.error.message;
      ['time', 'path_length', 'min_clearance'].forEach((f) => cell(f, ''));
    } else {
      const r = fl.reply;
      cell('outcome', String(r.outcome), `o-${r.outcome}`);
      cell('time', fmt(r.time, 1));
      cell('path_length', fmt(r.path_length, 1));
      cell('min_clearance', fmt(r.min_clearance, 2));
      const st = r.stats || {};
      const pt = st.plan_time_us || {};
      tr.title = `${st.steps ?? r.trajectory?.length ?? '?'} steps; planning ${fmt(pt.median, 0)} µs median, ${fmt(pt.p99, 0)} µs p99`;
    }
    const td = document.createElement('td');
    if (fl.reply?.trajectory?.length) {
      const b = document.createElement('button');
      b.type = 'button';
      b.textContent = 'why?';
      b.title = 'Show the candidates the planner scored at the playback time';
      b.dataset.why = mode;
      b.addEventListener('click', () => app.whyAt(mode, stepIndexAt(fl.reply.trajectory, app.time)));
      td.append(b);
    }
    tr.append(td);
    tbody.append(tr);
  }
}

function renderLegend() {
  const el = $('legend');
  el.innerHTML = '';
  for (const mode of MODES) {
    const fl = app.flights[mode];
    if (!fl || !fl.reply) continue;
    const d = document.createElement('div');
    d.innerHTML = `<i class="sw" data-mode="${mode}"></i>`;
    d.append(`${MODE_LABEL[mode]}: ${fl.reply.outcome}, ${fmt(fl.reply.time, 1)} s`);
    el.append(d);
  }
  if (app.why && app.why.reply && app.showPredicted) {
    const d = document.createElement('div');
    d.innerHTML = '<i class="sw dashed"></i>';
    d.append('chosen rollout (why)');
    el.append(d);
  }
  if (app.flightsStale && el.childElementCount) {
    const d = document.createElement('div');
    d.className = 'muted';
    d.textContent = 'map changed since this flight: fly again';
    el.append(d);
  }
}

// ---- Why ----

app.whyAt = async (mode, index) => {
  const fl = app.flights[mode];
  const step = fl?.reply?.trajectory?.[index];
  if (!step) return;
  const state = { position: step.position, heading: step.heading, velocity: step.velocity };
  const r = fl.request;
  const req = { vehicle: r.vehicle, planner: r.planner, world: r.world, state, goal: r.goal, evaluation: true };
  const why = { mode, index, state, t: step.t };
  app.why = why;
  playback.pause();
  playback.set(step.t);
  $('why-error').textContent = '';
  $('why-info').textContent = `Asking the ${mode} planner at t = ${fmt(step.t, 1)} s…`;
  $('sec-why').scrollIntoView({ block: 'nearest' });
  app.redraw();
  const res = await api.plan(req);
  if (app.why !== why) return; // a newer click won
  if (!res.ok) {
    $('why-info').textContent = `${mode} at t = ${fmt(step.t, 1)} s:`;
    showServiceErrors([{ what: mode, error: res.error }], 'why');
    heat.clear();
    return;
  }
  why.reply = res.data;
  const p = res.data;
  const c = p.command || [0, 0, 0];
  const sc = p.score || {};
  const cand = p.candidates || {};
  $('why-info').textContent = `${MODE_LABEL[mode]} at t = ${fmt(step.t, 1)} s, x ${fmt(step.position[0], 1)} y ${fmt(step.position[1], 1)}, `
    + `heading ${fmt(step.heading / DEG, 0)}°, v = [${step.velocity.map((v, k) => fmt(k === 2 ? v / DEG : v, 1)).join(', ')}]. `
    + `${p.status}: chose vx ${fmt(c[0], 1)} m/s, vy ${fmt(c[1], 1)} m/s, ω ${fmt(c[2] / DEG, 1)} °/s, J = ${fmt(sc.total, 3)} `
    + `(${terms(sc)}); `
    + `${cand.admissible ?? '?'} of ${cand.evaluated ?? '?'} candidates admissible.`;
  heat.show(p);
  renderLegend();
  app.redraw();
};

// ---- Set-up ----

function resize() {
  const r = $('map-wrap').getBoundingClientRect();
  const dpr = window.devicePixelRatio || 1;
  app.cam.width = Math.max(1, r.width);
  app.cam.height = Math.max(1, r.height);
  canvas.width = Math.round(app.cam.width * dpr);
  canvas.height = Math.round(app.cam.height * dpr);
  render(app);
  charts.draw(app.flights, app.time);
  if (heat.data) heat.draw();
}

const settings = new Settings($('vehicle-fields'), $('planner-fields'), () => {
  app.radius = settings.read().vehicle.radius ?? 1.5;
  app.redraw();
});
const selection = new SelectionPanel($('selection-body'), app);
const charts = new Charts([$('chart-vx'), $('chart-vy'), $('chart-omega')], (t) => {
  playback.pause();
  playback.set(t);
});
const heat = new HeatMap({ canvas: $('heatmap'), slider: $('vy-slice'), sliceLabel: $('vy-label'), hover: $('heat-hover'), legend: $('heat-legend') });
const playback = new Playback({ play: $('btn-play'), range: $('time-range'), label: $('time-label'), speed: $('play-speed') }, (t) => {
  app.time = t;
  charts.draw(app.flights, t);
  app.redraw();
});
const dialog = new JsonDialog({
  dialog: $('json-dialog'), text: $('json-text'), error: $('json-msg'), curl: $('curl-line'), copy: $('btn-copy'),
  download: $('btn-download'), upload: $('btn-upload'), file: $('json-file'), load: $('btn-load'), close: $('btn-close'),
}, { getRequest: () => buildRequest(exportMode()), loadRequest: (v) => loadRequest(v) });

function wire() {
  installTools(app);
  for (const b of document.querySelectorAll('#toolbar [data-tool]')) b.addEventListener('click', () => app.setTool(b.dataset.tool));
  $('btn-undo').addEventListener('click', undo);
  $('btn-redo').addEventListener('click', redo);
  $('btn-delete').addEventListener('click', () => app.deleteSelected());
  $('btn-fit').addEventListener('click', fitView);
  $('btn-fly').addEventListener('click', fly);
  $('btn-json').addEventListener('click', () => dialog.open());
  $('btn-new').addEventListener('click', () => {
    app.doc.world.obstacles = [];
    app.sel = null;
    app.commit();
  });
  $('show-predicted').addEventListener('change', () => {
    app.showPredicted = $('show-predicted').checked;
    renderLegend();
    app.redraw();
  });
  $('objective').addEventListener('change', () => settings.clearErrors());
  for (const id of ['bounds-on', 'bmin-x', 'bmin-y', 'bmax-x', 'bmax-y', 'max-time']) $(id).addEventListener('change', readMapFields);
  $('scenario-select').addEventListener('change', () => {
    const s = scenarios[Number($('scenario-select').value)];
    if (!s) return;
    loadRequest(s.request);
    $('scenario-desc').textContent = s.description || '';
    $('scenario-desc').title = s.description || '';
  });
  document.addEventListener('keydown', (ev) => {
    const inField = ev.target.closest && ev.target.closest('input, textarea, select, dialog');
    if (inField) return;
    const k = ev.key.toLowerCase();
    if (ev.ctrlKey || ev.metaKey) {
      if (k === 'z' && !ev.shiftKey) undo();
      else if (k === 'y' || (k === 'z' && ev.shiftKey)) redo();
      else return;
      ev.preventDefault();
      return;
    }
    if (ev.key === 'Delete' || ev.key === 'Backspace') app.deleteSelected();
    else if (ev.key === 'Escape') {
      if (app.draft) app.draft = null;
      else app.select(null);
      app.redraw();
    } else if (ev.key === 'Enter') closePolygon(app);
    else if (k === 'f') fitView();
    else {
      const tool = { v: 'select', h: 'pan', c: 'circle', r: 'rectangle', p: 'polygon', s: 'start', g: 'goal' }[k];
      if (!tool) return;
      app.setTool(tool);
    }
    ev.preventDefault();
  });
  new ResizeObserver(resize).observe($('map-wrap'));
  window.addEventListener('resize', resize);
}

async function loadScenarios() {
  const sel = $('scenario-select');
  const res = await api.getScenarios();
  sel.innerHTML = '';
  if (!res.ok || !Array.isArray(res.data)) {
    $('scenario-error').textContent = `Could not load the scenarios: ${res.ok ? 'the reply is not a list' : res.error.message}`;
    sel.append(new Option('(none)', ''));
    return;
  }
  scenarios = res.data;
  scenarios.forEach((s, i) => sel.append(new Option(s.name, String(i))));
  let i = scenarios.findIndex((s) => s.name === 'narrow-passage');
  if (i < 0) i = 0;
  if (scenarios[i]) {
    sel.value = String(i);
    sel.dispatchEvent(new Event('change'));
  }
}

// Test and console hook: read-only helpers to find things on the canvas.
window.hdwa = {
  app,
  toClient(p) {
    const r = canvas.getBoundingClientRect();
    const s = app.cam.toScreen(p);
    return [r.left + s[0], r.top + s[1]];
  },
  buildRequest,
};

wire();
resize();
settings.load({}, {});
app.history.reset(app.doc);
renderMapFields();
selection.render();
app.setTool('select');
fitView();
charts.draw(app.flights, 0);
heat.clear();
loadScenarios();
