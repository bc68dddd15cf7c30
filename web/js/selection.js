// The selection panel: exact numbers for the selected obstacle (its velocity too, for one that
// moves), the start or the goal, with rotation and heading in degrees and a delete button. Edits
// here are undo steps too.

import { DEG, fmt, fmtShort, round } from './geom.js';

const num = (label, value, unit, onSet, extra = {}) => ({ label, value, unit, onSet, ...extra });

/** Any obstacle may move: `velocity` [north, east] m/s from t = 0; both zero makes it still again. */
function motion(o) {
  const set = (axis) => (v) => {
    const w = o.velocity ? [...o.velocity] : [0, 0];
    w[axis] = v;
    if (w[0] === 0 && w[1] === 0) delete o.velocity;
    else o.velocity = w;
  };
  return [
    num('Velocity north', o.velocity ? o.velocity[0] : 0, 'm/s', set(0), { name: 'velocity-north' }),
    num('Velocity east', o.velocity ? o.velocity[1] : 0, 'm/s', set(1), { name: 'velocity-east' }),
  ];
}

function fieldsFor(app) {
  const s = app.sel;
  const doc = app.doc;
  if (!s) return null;
  if (s.kind === 'start') {
    const st = doc.start;
    return {
      title: 'Start',
      path: 'start',
      fields: [
        num('North x', st.position[0], 'm', (v) => { st.position[0] = v; }),
        num('East y', st.position[1], 'm', (v) => { st.position[1] = v; }),
        num('Heading', st.heading / DEG, '°', (v) => { st.heading = round(v * DEG, 5); }),
        num('Initial speed vx', st.velocity[0], 'm/s', (v) => { st.velocity[0] = v; }),
      ],
    };
  }
  if (s.kind === 'goal') {
    const g = doc.goal;
    return {
      title: 'Goal',
      path: 'goal',
      fields: [
        num('North x', g.position[0], 'm', (v) => { g.position[0] = v; }),
        num('East y', g.position[1], 'm', (v) => { g.position[1] = v; }),
        num('Radius', g.radius, 'm', (v) => { g.radius = v; }),
      ],
    };
  }
  const o = doc.world.obstacles[s.index];
  if (!o) return null;
  const path = `world.obstacles.${s.index}`;
  const title = `Obstacle #${s.index + 1}: ${o.type}`;
  if (o.type === 'circle') {
    return {
      title, path, deletable: true,
      fields: [
        num('Centre north x', o.center[0], 'm', (v) => { o.center[0] = v; }),
        num('Centre east y', o.center[1], 'm', (v) => { o.center[1] = v; }),
        num('Radius', o.radius, 'm', (v) => { o.radius = v; }, { field: 'radius' }),
        ...motion(o),
      ],
    };
  }
  if (o.type === 'rectangle') {
    return {
      title, path, deletable: true,
      fields: [
        num('Centre north x', o.center[0], 'm', (v) => { o.center[0] = v; }),
        num('Centre east y', o.center[1], 'm', (v) => { o.center[1] = v; }),
        num('Length (along x)', o.size[0], 'm', (v) => { o.size[0] = v; }),
        num('Width (along y)', o.size[1], 'm', (v) => { o.size[1] = v; }),
        num('Rotation (clockwise)', (o.rotation || 0) / DEG, '°', (v) => { o.rotation = round(v * DEG, 5); }, { name: 'rotation' }),
        ...motion(o),
      ],
    };
  }
  return { title, path, deletable: true, fields: motion(o), note: `${o.vertices.length} vertices: drag them on the map.` };
}

export class SelectionPanel {
  constructor(el, app) {
    this.el = el;
    this.app = app;
    this.error = null; // { path, message } from the service
  }

  setError(err) {
    this.error = err;
    this.render();
  }

  render() {
    const app = this.app;
    const spec = fieldsFor(app);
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
        f.onSet(v);
        app.commit();
        app.redraw();
      });
      const unit = document.createElement('span');
      unit.className = 'unit';
      unit.textContent = f.unit;
      row.append(name, input, unit);
      this.el.append(row);
    }
    if (spec.note) {
      const p = document.createElement('p');
      p.className = 'muted';
      p.textContent = spec.note;
      this.el.append(p);
    }
    if (this.error && this.error.path.startsWith(spec.path)) {
      const p = document.createElement('p');
      p.className = 'error';
      p.setAttribute('role', 'alert');
      p.textContent = this.error.message;
      this.el.append(p);
    }
    if (spec.deletable) {
      const b = document.createElement('button');
      b.type = 'button';
      b.id = 'btn-delete-selected';
      b.textContent = 'Delete obstacle';
      b.addEventListener('click', () => app.deleteSelected());
      this.el.append(b);
    }
  }
}
