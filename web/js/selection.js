// The selection panel: exact numbers for the selected obstacle (its velocity too, for one that
// moves), the start or the goal, with rotation and heading in degrees and a delete button. Edits
// here are undo steps too. A sensed obstacle (grid, scan, points) has no numbers to edit: the
// panel says what it holds and offers the delete.

import { DEG, fmtShort, obstacleCenter, round } from './geom.js';
import { formatLatLon, tangentAt } from './geo.js';
import { SENSED_LABEL, describeSensed, isSensed } from './sensed.js';

const num = (label, value, unit, set, extra = {}) => ({ label, value, unit, set, ...extra });

/** Any obstacle may move: `velocity` [north, east] m/s from t = 0; both zero makes it still again. */
function motion(o, at) {
  const set = (axis) => (doc, v) => {
    const ob = at(doc);
    const w = ob.velocity ? [...ob.velocity] : [0, 0];
    w[axis] = v;
    if (w[0] === 0 && w[1] === 0) delete ob.velocity;
    else ob.velocity = w;
  };
  return [
    num('Velocity north', o.velocity ? o.velocity[0] : 0, 'm/s', set(0), { name: 'velocity-north' }),
    num('Velocity east', o.velocity ? o.velocity[1] : 0, 'm/s', set(1), { name: 'velocity-east' }),
  ];
}

/** What the panel shows for the selection: { title, path, fields: [{ label, value, unit, set(doc, v) }],
 * at (the point whose latitude and longitude it gives when the map has an origin) }. */
function fieldsFor(state) {
  const spec = specFor(state);
  const s = state.sel;
  if (!spec || !s) return spec;
  const o = s.kind === 'obstacle' && state.doc.world.obstacles[s.index];
  if (o && !isSensed(o)) spec.at = obstacleCenter(o);
  else if (!o) spec.at = state.doc.vehicles[s.vehicle][s.kind].position;
  return spec;
}

function specFor(state) {
  const s = state.sel;
  const doc = state.doc;
  if (!s) return null;
  const fleet = doc.vehicles.length > 1;
  if (s.kind === 'start' || s.kind === 'goal') {
    const i = s.vehicle;
    const v = doc.vehicles[i];
    if (!v) return null;
    const path = fleet ? `vehicles.${i}.${s.kind}` : s.kind;
    const title = `${s.kind === 'start' ? 'Start' : 'Goal'}${fleet ? ` of vehicle ${i + 1}` : ''}`;
    if (s.kind === 'start') {
      const st = v.start;
      return {
        title,
        path,
        fields: [
          num('North x', st.position[0], 'm', (d, x) => { d.vehicles[i].start.position[0] = x; }),
          num('East y', st.position[1], 'm', (d, x) => { d.vehicles[i].start.position[1] = x; }),
          num('Heading', st.heading / DEG, '°', (d, x) => { d.vehicles[i].start.heading = round(x * DEG, 5); }),
          num('Initial speed vx', st.velocity[0], 'm/s', (d, x) => { d.vehicles[i].start.velocity[0] = x; }),
        ],
      };
    }
    const g = v.goal;
    return {
      title,
      path,
      fields: [
        num('North x', g.position[0], 'm', (d, x) => { d.vehicles[i].goal.position[0] = x; }),
        num('East y', g.position[1], 'm', (d, x) => { d.vehicles[i].goal.position[1] = x; }),
        num('Radius', g.radius, 'm', (d, x) => { d.vehicles[i].goal.radius = x; }),
      ],
    };
  }
  const o = doc.world.obstacles[s.index];
  if (!o) return null;
  const at = (d) => d.world.obstacles[s.index];
  const path = `world.obstacles.${s.index}`;
  if (isSensed(o)) {
    return {
      title: `Obstacle #${s.index + 1}: ${SENSED_LABEL[o.type]}`, path, deletable: true, fields: [],
      note: `${describeSensed(o)}. Sensed: flown and exported as imported; the tools do not edit it.`,
    };
  }
  const title = `Obstacle #${s.index + 1}: ${o.type}`;
  if (o.type === 'circle') {
    return {
      title, path, deletable: true,
      fields: [
        num('Centre north x', o.center[0], 'm', (d, v) => { at(d).center[0] = v; }),
        num('Centre east y', o.center[1], 'm', (d, v) => { at(d).center[1] = v; }),
        num('Radius', o.radius, 'm', (d, v) => { at(d).radius = v; }, { field: 'radius' }),
        ...motion(o, at),
      ],
    };
  }
  if (o.type === 'rectangle') {
    return {
      title, path, deletable: true,
      fields: [
        num('Centre north x', o.center[0], 'm', (d, v) => { at(d).center[0] = v; }),
        num('Centre east y', o.center[1], 'm', (d, v) => { at(d).center[1] = v; }),
        num('Length (along x)', o.size[0], 'm', (d, v) => { at(d).size[0] = v; }),
        num('Width (along y)', o.size[1], 'm', (d, v) => { at(d).size[1] = v; }),
        num('Rotation (clockwise)', (o.rotation || 0) / DEG, '°', (d, v) => { at(d).rotation = round(v * DEG, 5); }, { name: 'rotation' }),
        ...motion(o, at),
      ],
    };
  }
  const holes = o.holes?.length ? `, ${o.holes.length} hole${o.holes.length > 1 ? 's' : ''} of ${o.holes.map((h) => h.length).join(', ')} vertices (free space)` : '';
  return { title, path, deletable: true, fields: motion(o, at), note: `${o.vertices.length} vertices${holes}: drag them on the map.` };
}

export class SelectionPanel {
  /** Shows the store's selection in `el`; onDelete removes the selected obstacle. */
  constructor(el, store, onDelete) {
    this.el = el;
    this.store = store;
    this.onDelete = onDelete;
    store.subscribe((st, prev) => {
      if (st.doc !== prev.doc || st.sel !== prev.sel || st.selError !== prev.selError) this.render();
    });
    this.render();
  }

  render() {
    const state = this.store.get();
    const spec = fieldsFor(state);
    this.el.innerHTML = '';
    if (!spec) {
      const p = document.createElement('p');
      p.className = 'muted';
      p.textContent = 'Nothing selected. Pick a tool on the left, or click an item of the map.';
      this.el.append(p);
      return;
    }
    const h = document.createElement('h3');
    h.textContent = spec.title;
    this.el.append(h);
    for (const f of spec.fields) {
      const row = document.createElement('label');
      row.className = 'field';
      const name = document.createElement('span');
      name.className = 'field-name';
      name.textContent = f.label;
      const input = document.createElement('input');
      input.type = 'number';
      input.step = 'any';
      input.value = fmtShort(f.value, 2);
      input.dataset.sel = f.name || f.label;
      input.addEventListener('change', () => {
        const v = Number(input.value);
        if (input.value.trim() === '' || !Number.isFinite(v)) return;
        this.store.commit((doc) => f.set(doc, v));
      });
      const unit = document.createElement('span');
      unit.className = 'unit';
      unit.textContent = f.unit;
      row.append(name, input, unit);
      this.el.append(row);
    }
    // Where it is on the earth, when the map has an origin (for a polygon, its vertices' mean).
    if (spec.at && state.doc.origin) {
      const p = document.createElement('p');
      p.className = 'small mono';
      p.dataset.latlon = '';
      p.textContent = `at ${formatLatLon(...tangentAt(state.doc.origin).latLon(spec.at))}`;
      this.el.append(p);
    }
    if (spec.note) {
      const p = document.createElement('p');
      p.className = 'muted';
      p.textContent = spec.note;
      this.el.append(p);
    }
    const err = state.selError;
    if (err && err.path.startsWith(spec.path)) {
      const p = document.createElement('p');
      p.className = 'error';
      p.setAttribute('role', 'alert');
      p.textContent = err.message;
      this.el.append(p);
    }
    if (spec.deletable) {
      const b = document.createElement('button');
      b.type = 'button';
      b.id = 'btn-delete-selected';
      b.textContent = 'Delete obstacle';
      b.addEventListener('click', () => this.onDelete());
      this.el.append(b);
    }
  }
}
