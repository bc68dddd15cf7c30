// The page's composition root: makes the store and the views, hands each what it needs, and
// wires the buttons and keys to the store's actions. No page state lives here; see store.js.

import * as api from './api.js';
import { createStore } from './store.js';
import { Camera } from './view.js';
import { TOOLS, closePolygon, installTools, setTool } from './tools.js';
import { render } from './render.js';
import { SENSOR, SENSOR_FIELDS, Settings, weightFields } from './settings.js';
import { SelectionPanel } from './selection.js';
import { Playback } from './playback.js';
import { Charts } from './charts.js';
import { HeatMap } from './heatmap.js';
import { JsonDialog } from './io.js';
import { MODES } from './modes.js';
import { EMPTY_DOC, fromRequest, fromWorld } from './request.js';
import { createFlights } from './flight.js';
import { installMapFields } from './mapfields.js';
import { renderClosest, renderLegend, renderResults, renderSeenCounts } from './results.js';
import { installVehicles } from './vehicles.js';
import { installGeo } from './geoio.js';
import { formatLatLon, tangentAt } from './geo.js';
import { clone, fmt, obstacleBox } from './geom.js';

const $ = (id) => document.getElementById(id);

const store = createStore({
  doc: clone(EMPTY_DOC),
  sel: null, // { kind: 'obstacle', index } | { kind: 'start' | 'goal', vehicle }
  tool: 'select',
  draft: null, // the shape being drawn
  flights: [], // [{ id, mode, vehicle? (a fleet's), colour, pending?, request?, reply?, error?, radius? }]
  closest: null, // a fleet's closest_approach: { distance, between: [i, j], t }
  stale: false, // the map changed since the flights
  time: 0, // playback time, s
  why: null, // { id, index, state, t, reply? }
  showPredicted: true,
  errorTarget: null, // the obstacle a service error named
  selError: null, // { path, message } for the selection panel
  mapError: null, // { field, message } for the bounds and time budget
  radius: 1.5, // the vehicle's footprint, m, as the settings say
});

// ---- The map ----

const canvas = $('map');
const ctx = canvas.getContext('2d');
const cam = new Camera();
let frame = 0;
const redraw = () => {
  if (frame) return;
  frame = requestAnimationFrame(() => {
    frame = 0;
    render(ctx, cam, store.get());
  });
};
store.subscribe(redraw);

function fitView() {
  const doc = store.get().doc;
  const b = doc.world.bounds;
  let box;
  if (b) box = [b.min[0], b.min[1], b.max[0], b.max[1]];
  else {
    const boxes = doc.world.obstacles.map(obstacleBox).filter(Boolean);
    if (doc.world.fence) boxes.push(obstacleBox({ type: 'polygon', vertices: doc.world.fence }));
    const pts = doc.vehicles.flatMap((v) => [v.start.position, v.goal.position]);
    boxes.push(...pts.map((p) => [p[0] - 10, p[1] - 10, p[0] + 10, p[1] + 10]));
    box = [0, 1, 2, 3].map((k) => (k < 2 ? Math.min : Math.max)(...boxes.map((x) => x[k])));
  }
  cam.fit(box);
  redraw();
}

function deleteSelected() {
  const { sel } = store.get();
  if (!sel || sel.kind !== 'obstacle') return;
  store.commit((doc) => { doc.world.obstacles.splice(sel.index, 1); }, { sel: null });
}

// ---- The views ----

const settings = new Settings($('vehicle-fields'), $('planner-fields'), () => {
  store.set({ radius: settings.read().vehicle.radius ?? 1.5 });
});
settings.addGroup(SENSOR, { tick: $('sensor-on'), body: $('sensor-fields'), err: $('sensor-error') }, SENSOR_FIELDS);
new SelectionPanel($('selection-body'), store, deleteSelected);
installMapFields(store, $('sec-map'), $);
installVehicles(store, { list: $('vehicle-list'), add: $('btn-add-vehicle'), note: $('fleet-note'), modes: $('modes') });
const playback = new Playback({ play: $('btn-play'), range: $('time-range'), label: $('time-label'), speed: $('play-speed') }, (t) => {
  store.set({ time: t });
});
const charts = new Charts([$('chart-vx'), $('chart-vy'), $('chart-omega')], (t) => {
  playback.pause();
  playback.set(t);
});
const heat = new HeatMap({ canvas: $('heatmap'), slider: $('vy-slice'), sliceLabel: $('vy-label'), hover: $('heat-hover'), legend: $('heat-legend') });
const flights = createFlights({
  store, settings, playback, heat,
  els: {
    fly: $('btn-fly'), status: $('fly-status'), error: $('fly-error'), objective: $('objective'), modeBox: (m) => $(`mode-${m}`),
    whyInfo: $('why-info'), whyError: $('why-error'), whySection: $('sec-why'),
  },
});

// The page around the map, redone where the state it shows changed (prev {} at start: all of it).
function chrome(st, prev) {
  if (st.flights !== prev.flights) renderResults($('results'), st, (id) => flights.whyAt(id));
  if (st.flights !== prev.flights || st.why !== prev.why || st.showPredicted !== prev.showPredicted || st.stale !== prev.stale
    || st.doc.world.obstacles !== prev.doc?.world.obstacles || st.doc.world.fence !== prev.doc?.world.fence) {
    renderLegend($('legend'), st);
  }
  if (st.flights !== prev.flights || st.time !== prev.time) {
    charts.draw(st.flights, st.time);
    renderSeenCounts($('legend'), st);
  }
  if (st.closest !== prev.closest) renderClosest($('closest'), $('closest-text'), st);
  if (st.tool !== prev.tool) {
    for (const b of document.querySelectorAll('#toolbar [data-tool]')) b.setAttribute('aria-pressed', String(b.dataset.tool === st.tool));
    $('hint').textContent = TOOLS[st.tool];
    canvas.style.cursor = st.tool === 'select' || st.tool === 'pan' ? 'grab' : 'crosshair';
  }
  $('btn-undo').disabled = !st.canUndo;
  $('btn-redo').disabled = !st.canRedo;
  $('btn-delete').disabled = !(st.sel && st.sel.kind === 'obstacle');
}
store.subscribe(chrome);

// ---- Loading a request (a scenario, a file) ----

/** A new world for the map (and its origin, when given), keeping the vehicles and settings, for a
 * person to place the start and goal in it. */
function replaceWorld(world, origin) {
  flights.clear();
  flights.clearErrors();
  store.commit((doc) => {
    doc.world = world;
    if (origin) doc.origin = origin;
  }, { sel: null });
  fitView();
}

/** Returns a problem in words, or null. A world alone (a sensor's map, say) replaces the map's
 * world (replaceWorld). */
function loadRequest(v) {
  const w = fromWorld(v);
  if (w) {
    if (w.problem) return w.problem;
    replaceWorld(w.world);
    return null;
  }
  const { doc, vehicle, planner, problem } = fromRequest(v);
  if (problem) return problem;
  settings.load(vehicle, planner);
  const objective = planner.objective;
  // The service's default when the request names none.
  $('objective').value = objective === 'paper' || objective === 'progress' ? objective : 'navigation';
  flights.clear();
  flights.clearErrors();
  store.replace(doc, { sel: null, stale: false, radius: settings.read().vehicle.radius ?? 1.5 });
  fitView();
  return null;
}

const exportMode = () => {
  const on = MODES.filter((m) => $(`mode-${m}`).checked);
  return on.includes('hybrid') || !on.length ? 'hybrid' : on[0];
};
const dialog = new JsonDialog({
  dialog: $('json-dialog'), text: $('json-text'), error: $('json-msg'), curl: $('curl-line'), endpoint: $('json-endpoint'), what: $('json-what'), copy: $('btn-copy'),
  download: $('btn-download'), upload: $('btn-upload'), file: $('json-file'), load: $('btn-load'), close: $('btn-close'),
}, { getRequest: () => flights.exported(exportMode()), loadRequest });

installGeo(store, {
  section: $('sec-geo'), lat: $('origin-lat'), lon: $('origin-lon'), importBtn: $('btn-geojson-import'), file: $('geojson-file'),
  exportBtn: $('btn-geojson-export'), removeFence: $('btn-fence-remove'), msg: $('geo-msg'),
}, { replaceWorld });

let scenarios = [];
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
  // s-passage: the built-in whose three flights part most (hybrid and non-holonomic up to 37 m apart at equal times, 12 % of the map).
  let i = scenarios.findIndex((s) => s.name === 's-passage');
  if (i < 0) i = 0;
  if (scenarios[i]) {
    sel.value = String(i);
    sel.dispatchEvent(new Event('change'));
  }
}

// The weight fields come from the service's list of objective terms; without it the service's
// defaults apply and the panel shows none.
async function loadWeights() {
  const res = await api.getObjectives();
  if (res.ok && Array.isArray(res.data)) settings.addWeights(weightFields(res.data));
}

// ---- Input ----

installTools(canvas, {
  store, cam, redraw,
  onWhy: (id, index) => flights.whyAt(id, index),
  onCoords: (w) => {
    const o = store.get().doc.origin;
    const at = o ? `  ${formatLatLon(...tangentAt(o).latLon(w))}` : '';
    $('coords').textContent = `x ${fmt(w[0], 1)} m (north)  y ${fmt(w[1], 1)} m (east)${at}`;
  },
});
for (const b of document.querySelectorAll('#toolbar [data-tool]')) b.addEventListener('click', () => setTool(store, b.dataset.tool));
$('btn-undo').addEventListener('click', store.undo);
$('btn-redo').addEventListener('click', store.redo);
$('btn-delete').addEventListener('click', deleteSelected);
$('btn-fit').addEventListener('click', fitView);
$('btn-fly').addEventListener('click', flights.fly);
$('btn-closest').addEventListener('click', () => {
  playback.pause();
  playback.set(store.get().closest.t);
});
$('btn-json').addEventListener('click', () => dialog.open());
$('btn-new').addEventListener('click', () => store.commit((doc) => { doc.world.obstacles = []; }, { sel: null }));
$('show-predicted').addEventListener('change', () => store.set({ showPredicted: $('show-predicted').checked }));
$('objective').addEventListener('change', () => settings.clearErrors());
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
    if (k === 'z' && !ev.shiftKey) store.undo();
    else if (k === 'y' || (k === 'z' && ev.shiftKey)) store.redo();
    else return;
    ev.preventDefault();
    return;
  }
  if (ev.key === 'Delete' || ev.key === 'Backspace') deleteSelected();
  else if (ev.key === 'Escape') store.set(store.get().draft ? { draft: null } : { sel: null });
  else if (ev.key === 'Enter') closePolygon(store);
  else if (k === 'f') fitView();
  else {
    const tool = { v: 'select', h: 'pan', c: 'circle', r: 'rectangle', p: 'polygon', s: 'start', g: 'goal' }[k];
    if (!tool) return;
    setTool(store, tool);
  }
  ev.preventDefault();
});

function resize() {
  const r = $('map-wrap').getBoundingClientRect();
  const dpr = window.devicePixelRatio || 1;
  cam.width = Math.max(1, r.width);
  cam.height = Math.max(1, r.height);
  canvas.width = Math.round(cam.width * dpr);
  canvas.height = Math.round(cam.height * dpr);
  render(ctx, cam, store.get());
  charts.draw(store.get().flights, store.get().time);
  if (heat.data) heat.draw();
}
new ResizeObserver(resize).observe($('map-wrap'));
window.addEventListener('resize', resize);

// Test hook, read-only: where a world point [x north, y east] is on the page, the one thing a
// test cannot learn from the page itself (the camera is the person's eye).
window.hdwa = {
  toClient(p) {
    const r = canvas.getBoundingClientRect();
    const s = cam.toScreen(p);
    return [r.left + s[0], r.top + s[1]];
  },
};

resize();
settings.load({}, {});
chrome(store.get(), {});
fitView();
heat.clear();
loadWeights();
loadScenarios();
