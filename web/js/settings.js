// The vehicle and planner settings panel. People see degrees and knots; the wire gets SI and
// radians. Each input keeps its exact wire value, so a default such as 0.349 rad is sent back
// unchanged unless the person edits the field.

import { DEG, KT, fmt, fmtShort } from './geom.js';

const F = (path, label, unit, factor, wire, decimals = 2) => ({ path, label, unit, factor, wire, decimals });
// A setting beyond the paper's tables: left blank (not sent) unless a person or a loaded map sets it.
const X = (path, label, unit, wire, hint) => ({ ...F(path, label, unit, 1, wire), blank: true, hint });
// One of the service's names, [wire name, what a person reads]; left at "default" it is not sent.
const C = (path, label, options, hint) => ({ path, label, unit: '', options, blank: true, hint });

// Defaults are the paper's tables (Table 1 and 2; the angles go out in radians).
export const VEHICLE_FIELDS = [
  F('vehicle.vx_max', 'Top forward speed vx max', 'm/s', 1, 30),
  F('vehicle.vx_min', 'Least forward speed vx min', 'm/s', 1, 0),
  F('vehicle.vy_max', 'Top lateral speed |vy| max', 'm/s', 1, 5),
  X('vehicle.speed_max', 'Top speed |v| max, a norm', 'm/s', null),
  F('vehicle.ax_max', 'Forward acceleration ax max', 'm/s²', 1, 4),
  F('vehicle.ay_max', 'Lateral acceleration ay max', 'm/s²', 1, 4),
  F('vehicle.omega_max', 'Top turn rate ω max', '°/s', DEG, 20 * DEG, 1),
  F('vehicle.omega_dot_max', 'Turn acceleration ω̇ max', '°/s²', DEG, 60 * DEG, 1),
  F('vehicle.bank_max', 'Largest bank angle', '°', DEG, 20 * DEG, 1),
  F('vehicle.transition_speed', 'Transition speed v_c', 'kt', KT, 15, 1),
  F('vehicle.radius', 'Footprint radius', 'm', 1, 1.5),
  X('vehicle.tau_x', 'Forward lag τx', 's', 1.0),
  X('vehicle.tau_y', 'Lateral lag τy', 's', 2.0),
  X('vehicle.tau_omega', 'Turn lag τω', 's', 0.5),
  C('vehicle.model', 'Response model', [
    ['lags', 'lags: one lag per axis'],
    ['state_space', "state space: the paper's lateral dynamics"],
  ], 'default: lags'),
];

// The vehicle's range sensor (a planar lidar at its centre, along its heading): an optional
// object of the request, sent while its tick is on (Settings.addGroup). Defaults: a 270° lidar.
export const SENSOR = 'vehicle.sensor';
export const SENSOR_FIELDS = [
  F('vehicle.sensor.fov', 'Field of view', '°', DEG, 270 * DEG, 1),
  F('vehicle.sensor.range', 'Range', 'm', 1, 30),
  F('vehicle.sensor.rays', 'Rays', '', 1, 270, 0),
];

export const PLANNER_FIELDS = [
  X('planner.speed_resolution', 'Speed resolution', 'm/s', 1, 'blank: follows the vehicle (1 m/s for the default one)'),
  { ...F('planner.turn_rate_resolution', 'Turn-rate resolution', '°/s', DEG, 1 * DEG, 1), blank: true, hint: 'blank: ω max / 20' },
  F('planner.horizon', 'Prediction horizon', 's', 1, 5),
  F('planner.dt', 'Sampling time dt', 's', 1, 0.2, 3),
  F('planner.obstacle_influence', 'Obstacle influence R max', 'm', 1, 30),
  X('planner.clearance_scale', 'Clearance scale', 'm', 4, 'blank: 8/3 of the footprint radius'),
];

const ALL = [...VEHICLE_FIELDS, ...SENSOR_FIELDS, ...PLANNER_FIELDS];
const WEIGHT = 'planner.weights.';
const weightField = (name, weight) => F(`${WEIGHT}${name}`, `Weight: ${name}`, '', 1, weight);

/**
 * The weight fields: one per term name of GET /v1/objectives (`objectives`), at its default in the
 * default objective (navigation) where it has that term: a name's default may differ between
 * objectives (distance: 1 there, 0.5 in paper and progress), and a blank field keeps each one's own.
 * The service's registry names the terms, so a new one shows here with no page edit.
 */
export function weightFields(objectives) {
  const seen = new Map();
  for (const o of objectives) for (const t of o.terms || []) if (!seen.has(t.name)) seen.set(t.name, t.weight);
  // In the registry's order, at the default objective's weight where it has the term.
  for (const t of objectives.find((o) => o.objective === 'navigation')?.terms || []) seen.set(t.name, t.weight);
  return [...seen].map(([name, weight]) => weightField(name, weight));
}

export function getPath(obj, path) {
  return path.split('.').reduce((o, k) => (o == null ? undefined : o[k]), obj);
}

function setPath(obj, path, value) {
  const keys = path.split('.');
  let o = obj;
  for (const k of keys.slice(0, -1)) o = o[k] ??= {};
  o[keys[keys.length - 1]] = value;
}

function deletePath(obj, path) {
  const keys = path.split('.');
  const o = getPath(obj, keys.slice(0, -1).join('.'));
  if (o && typeof o === 'object') delete o[keys[keys.length - 1]];
}

/** A person's name for a dotted field path of the contract, when we know one. */
export function fieldLabel(path) {
  if (!path) return '';
  const f = ALL.find((x) => x.path === path);
  if (f) return f.label;
  if (path.startsWith(WEIGHT)) return weightField(path.slice(WEIGHT.length), 0).label;
  if (path === SENSOR || path.endsWith(`.${SENSOR}`)) return 'the range sensor';
  const m = /^world\.obstacles\.(\d+)/.exec(path);
  if (m) return `obstacle #${Number(m[1]) + 1}`;
  if (path.startsWith('start')) return 'the start';
  if (path.startsWith('goal')) return 'the goal';
  if (path.startsWith('world.bounds')) return 'the map bounds';
  if (path === 'max_time') return 'the time budget';
  return '';
}

/** A select over `f.options`, led by the blank "default" entry. */
function choice(f) {
  const select = document.createElement('select');
  for (const [value, text] of [['', `(${f.hint})`], ...f.options]) {
    const o = document.createElement('option');
    o.value = value;
    o.textContent = text;
    select.append(o);
  }
  return select;
}

export class Settings {
  constructor(vehicleEl, plannerEl, onChange) {
    this.inputs = new Map();
    this.groups = new Map(); // path -> { tick, err }: optional objects (addGroup)
    this.onChange = onChange;
    this.build(vehicleEl, VEHICLE_FIELDS);
    this.plannerEl = plannerEl;
    this.build(plannerEl, PLANNER_FIELDS);
  }

  /** Add the weight fields (`weightFields`), filled from the request loaded last. */
  addWeights(fields) {
    const fresh = fields.filter((f) => !this.inputs.has(f.path));
    this.build(this.plannerEl, fresh);
    const src = this.extra || { vehicle: {}, planner: {} };
    for (const f of fresh) this.fill(this.inputs.get(f.path), src);
  }

  /**
   * An optional object of the request at `path` (the vehicle's sensor): `fields` in `body`, sent
   * while the checkbox `tick` is on and left out while it is off (its fields greyed, keeping
   * their values for the next tick). err: where an error about the object as a whole shows.
   */
  addGroup(path, { tick, body, err }, fields) {
    this.build(body, fields);
    this.groups.set(path, { tick, err });
    tick.dataset.field = path;
    tick.addEventListener('change', () => {
      this.showGroups();
      this.clearErrors();
      this.onChange?.();
    });
    this.showGroups();
  }

  showGroups() {
    for (const [path, { tick }] of this.groups) {
      for (const { f, input } of this.inputs.values()) if (f.path.startsWith(`${path}.`)) input.disabled = !tick.checked;
    }
  }

  build(parent, fields) {
    for (const f of fields) {
      const row = document.createElement('label');
      row.className = 'field';
      row.dataset.field = f.path;
      const name = document.createElement('span');
      name.className = 'field-name';
      name.textContent = f.label;
      const input = f.options ? choice(f) : document.createElement('input');
      if (!f.options) {
        input.type = 'number';
        input.step = 'any';
        // A setting with no default value (null) reads "none" when blank.
        input.placeholder = f.wire === null ? 'none' : fmtShort(f.wire / f.factor, f.decimals);
      }
      input.name = f.path;
      input.dataset.field = f.path;
      if (f.blank) {
        if (!f.options) input.placeholder += ' (default)';
        row.title = 'An extension of this service; left blank, the service uses its default.';
      }
      const unit = document.createElement('span');
      unit.className = 'unit';
      unit.textContent = f.unit;
      const hint = document.createElement('span');
      hint.className = 'hint';
      const err = document.createElement('span');
      err.className = 'field-error';
      err.setAttribute('role', 'alert');
      row.append(name, input, unit, hint, err);
      parent.append(row);
      input.addEventListener(f.options ? 'change' : 'input', () => {
        if (f.options) {
          input.dataset.wire = input.value;
          this.clearError(f.path);
          this.onChange?.();
          return;
        }
        const v = input.value.trim() === '' ? NaN : Number(input.value);
        input.dataset.wire = Number.isNaN(v) ? '' : String(v * f.factor);
        this.updateHint(f);
        this.clearError(f.path);
        this.onChange?.();
      });
      this.inputs.set(f.path, { f, input, hint, err, row });
    }
  }

  updateHint(f) {
    const { input, hint } = this.inputs.get(f.path);
    const w = input.dataset.wire === '' ? NaN : Number(input.dataset.wire);
    if (f.unit === 'kt') hint.textContent = Number.isNaN(w) ? '' : `= ${fmt(w, 1)} m/s`;
  }

  /** Fill the fields from a request's vehicle and planner; missing fields get the defaults. */
  load(vehicle = {}, planner = {}) {
    const src = { vehicle, planner };
    // Fields of the loaded map that this panel does not show are kept and sent back as they were.
    this.extra = JSON.parse(JSON.stringify(src));
    delete this.extra.planner.mode;
    for (const entry of this.inputs.values()) this.fill(entry, src);
    for (const [path, { tick }] of this.groups) tick.checked = typeof getPath(src, path) === 'object' && getPath(src, path) !== null;
    this.showGroups();
    this.clearErrors();
  }

  /** One field from a request's { vehicle, planner }, or its default. */
  fill({ f, input }, src) {
    const v = getPath(src, f.path);
    if (f.options) {
      const known = f.options.some(([name]) => name === v);
      input.value = known ? v : '';
      input.dataset.wire = input.value;
      return;
    }
    if (typeof v !== 'number' && f.blank) {
      input.dataset.wire = '';
      input.value = '';
      return;
    }
    const wire = typeof v === 'number' ? v : f.wire;
    input.dataset.wire = String(wire);
    input.value = fmtShort(wire / f.factor, f.decimals);
    this.updateHint(f);
  }

  /** { vehicle, planner } on the wire; an emptied field is left out (the service's default). */
  read() {
    const out = JSON.parse(JSON.stringify(this.extra || { vehicle: {}, planner: {} }));
    for (const { f, input } of this.inputs.values()) {
      if (input.dataset.wire === '' || input.dataset.wire === undefined) deletePath(out, f.path);
      else setPath(out, f.path, f.options ? input.dataset.wire : Number(input.dataset.wire));
    }
    for (const [path, { tick }] of this.groups) if (!tick.checked) deletePath(out, path);
    return out;
  }

  clearError(path) {
    const e = this.inputs.get(path);
    if (!e) return;
    e.err.textContent = '';
    e.row.classList.remove('invalid');
  }

  clearErrors() {
    for (const path of this.inputs.keys()) this.clearError(path);
    for (const { err } of this.groups.values()) err.textContent = '';
  }

  /** Show an error under the field named by a dotted path; false when no such field is here. */
  showError(path, message) {
    if (!path) return false;
    const group = this.groups.get(path);
    if (group) {
      group.err.textContent = message;
      group.tick.closest('details')?.setAttribute('open', '');
      group.tick.scrollIntoView({ block: 'nearest' });
      return true;
    }
    const e = this.inputs.get(path) || [...this.inputs.values()].find((x) => path.startsWith(`${x.f.path}.`));
    if (!e) return false;
    e.err.textContent = message;
    e.row.classList.add('invalid');
    e.row.closest('details')?.setAttribute('open', '');
    e.input.scrollIntoView({ block: 'nearest' });
    return true;
  }
}
