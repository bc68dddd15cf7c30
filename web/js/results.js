// What the flights came to, as DOM: the result table under the Fly button, a fleet's closest
// approach and the map's legend (which also says what the sensed obstacles hold: a grid's cells
// are too many to read off the map, and how many returns a flight's lidar had seen by the
// playback time). All drawn from the state alone.

import { DEG, fmt } from './geom.js';
import { MODE_LABEL } from './modes.js';
import { SENSED_LABEL, describeSensed, isSensed } from './sensed.js';
import { seenCount, seenOf, sensorOf } from './seen.js';

/** A sensor in words: "270° lidar, 30 m, 270 rays". */
const sensorText = (s) => `${fmt(s.fov / DEG, 0)}° lidar, ${fmt(s.range, 0)} m, ${s.rays} rays`;

/** A colour swatch: a mode's (styled by CSS) or a fleet vehicle's. */
function swatch(f) {
  const i = document.createElement('i');
  i.className = 'sw';
  if (f.vehicle === undefined) i.dataset.mode = f.mode;
  else i.style.background = f.colour;
  return i;
}

/** The table's rows, one per flight; onWhy(id) asks "why?" at the playback time. */
export function renderResults(table, state, onWhy) {
  const fleet = state.flights.some((f) => f.vehicle !== undefined);
  table.querySelector('thead th').textContent = fleet ? 'Vehicle' : 'Mode';
  const tbody = table.querySelector('tbody');
  tbody.innerHTML = '';
  for (const f of state.flights) {
    const tr = document.createElement('tr');
    const key = f.vehicle === undefined ? { mode: f.mode } : { vehicle: String(f.vehicle + 1) };
    Object.assign(tr.dataset, key);
    const cell = (field, text, cls) => {
      const td = document.createElement('td');
      Object.assign(td.dataset, key, { field });
      td.textContent = text;
      if (cls) td.className = cls;
      tr.append(td);
      return td;
    };
    const name = document.createElement('td');
    name.append(swatch(f), f.vehicle === undefined ? f.mode : `${f.vehicle + 1} (${f.mode})`);
    const sensor = sensorOf(f);
    if (sensor) {
      // It flew on what its lidar had seen, not on the map drawn: its numbers are of that flight.
      const tag = document.createElement('span');
      tag.className = 'tag seen';
      tag.textContent = 'lidar';
      tag.title = `Flew on the map its ${sensorText(sensor)} had seen: ${seenOf(f.reply.seen).n} returns`;
      name.append(' ', tag);
    }
    tr.append(name);
    if (f.pending) {
      cell('outcome', 'flying…');
      ['time', 'path_length', 'min_clearance'].forEach((k) => cell(k, ''));
    } else if (f.error) {
      cell('outcome', 'error', 'o-error').title = f.error.message;
      ['time', 'path_length', 'min_clearance'].forEach((k) => cell(k, ''));
    } else {
      const r = f.reply;
      cell('outcome', String(r.outcome), `o-${r.outcome}`);
      cell('time', fmt(r.time, 1));
      cell('path_length', fmt(r.path_length, 1));
      cell('min_clearance', fmt(r.min_clearance, 2));
      const st = r.stats || {};
      const pt = st.plan_time_us || {};
      tr.title = `${st.steps ?? r.trajectory?.length ?? '?'} steps; planning ${fmt(pt.median, 0)} µs median, ${fmt(pt.p99, 0)} µs p99`;
    }
    const td = document.createElement('td');
    // A fleet vehicle's "why" would need the others' announced paths, which /v1/plan cannot take.
    if (f.reply?.trajectory?.length && f.vehicle === undefined) {
      const b = document.createElement('button');
      b.type = 'button';
      b.textContent = 'why?';
      b.title = 'Show the candidates the planner scored at the playback time';
      b.dataset.why = f.mode;
      b.addEventListener('click', () => onWhy(f.id));
      td.append(b);
    }
    tr.append(td);
    tbody.append(tr);
  }
}

export function renderLegend(el, state) {
  el.innerHTML = '';
  if (state.doc.world.fence) {
    const d = document.createElement('div');
    d.dataset.fence = '';
    const sw = document.createElement('i');
    sw.className = 'sw fence';
    d.append(sw, `fence: fly inside (${state.doc.world.fence.length} vertices)`);
    el.append(d);
  }
  state.doc.world.obstacles.forEach((o, i) => {
    if (!isSensed(o)) return;
    const d = document.createElement('div');
    d.dataset.sensed = String(i);
    const sw = document.createElement('i');
    sw.className = `sw sensed ${o.type}`;
    d.append(sw, `#${i + 1} ${SENSED_LABEL[o.type]}: ${describeSensed(o)}`);
    el.append(d);
  });
  for (const f of state.flights) {
    if (!f.reply) continue;
    const d = document.createElement('div');
    const who = f.vehicle === undefined ? MODE_LABEL[f.mode] : `Vehicle ${f.vehicle + 1} (${f.mode})`;
    d.append(swatch(f), `${who}: ${f.reply.outcome}, ${fmt(f.reply.time, 1)} s`);
    el.append(d);
    const sensor = sensorOf(f);
    if (!sensor) continue;
    // Filled in by renderSeenCounts as the playback runs.
    const s = document.createElement('div');
    s.dataset.seen = f.id;
    s.title = `${who} flew on the map its ${sensorText(sensor)} had seen`;
    const sw = document.createElement('i');
    sw.className = 'sw seen';
    s.append(sw, document.createElement('span'));
    el.append(s);
  }
  if (state.why && state.why.reply && state.showPredicted) {
    const d = document.createElement('div');
    d.innerHTML = '<i class="sw dashed"></i>';
    d.append('chosen rollout (why)');
    el.append(d);
  }
  if (state.stale && state.flights.some((f) => f.reply)) {
    const d = document.createElement('div');
    d.className = 'muted';
    d.textContent = 'map changed since this flight: fly again';
    el.append(d);
  }
}

/** Each sensed flight's legend line: the returns its lidar had seen by the playback time. */
export function renderSeenCounts(el, state) {
  for (const f of state.flights) {
    const span = el.querySelector(`[data-seen="${f.id}"] span`);
    if (!span) continue;
    span.textContent = `lidar: ${seenCount(f, state.time)} of ${seenOf(f.reply.seen).n} returns seen`;
  }
}

/** A fleet's closest approach in words (el: its box, text: the span inside it). */
export function renderClosest(el, text, state) {
  const c = state.closest;
  el.hidden = !c;
  if (!c) return;
  const [a, b] = c.between;
  text.textContent = `Closest approach: ${fmt(c.distance, 2)} m between vehicles ${a + 1} and ${b + 1} at t = ${fmt(c.t, 1)} s`;
}
