// The vehicles list of the Fly section: add a vehicle (its start and goal beside the last one's,
// to drag where they belong), pick one (the Start and Goal tools then place its), set its mode,
// remove it. One vehicle flies the ticked modes side by side (/v1/simulate each); two or more fly
// as one fleet (/v1/fleet), each in its own mode.

import { dist, roundPt } from './geom.js';
import { MODES, vehicleColour } from './modes.js';

const MAX_FLEET = 16; // the service's max_fleet

/** A new vehicle 20 m to the right of the last one's course, flying the same way. */
function besideLast(vs) {
  const last = vs[vs.length - 1];
  const a = last.start.position;
  const b = last.goal.position;
  const L = dist(a, b);
  const right = L > 1e-6 ? [-(b[1] - a[1]) / L, (b[0] - a[0]) / L] : [0, 1];
  const shift = (p) => roundPt([p[0] + right[0] * 20, p[1] + right[1] * 20], 2);
  return {
    start: { ...last.start, position: shift(a), velocity: [...last.start.velocity] },
    goal: { ...last.goal, position: shift(b) },
    mode: last.mode,
  };
}

/** els: { list, add, note, modes } (modes: the lone vehicle's mode ticks). */
export function installVehicles(store, els) {
  els.add.addEventListener('click', () => {
    const vs = store.get().doc.vehicles;
    if (vs.length >= MAX_FLEET) return;
    store.commit((doc) => { doc.vehicles.push(besideLast(doc.vehicles)); }, { sel: { kind: 'start', vehicle: vs.length } });
  });

  function show(st) {
    const vs = st.doc.vehicles;
    const fleet = vs.length > 1;
    els.list.innerHTML = '';
    els.modes.hidden = fleet;
    els.add.disabled = vs.length >= MAX_FLEET;
    els.note.textContent = fleet
      ? 'A fleet: Fly sends one /v1/fleet request, each vehicle in its mode. Start and Goal place the picked vehicle\'s.'
      : 'One vehicle: Fly compares the ticked modes.';
    if (!fleet) return;
    vs.forEach((v, i) => {
      const n = String(i + 1);
      const row = document.createElement('div');
      row.className = 'vehicle-row';
      row.dataset.vehicle = n;
      const sw = document.createElement('i');
      sw.className = 'sw';
      sw.style.background = vehicleColour(i);
      const pick = document.createElement('button');
      pick.type = 'button';
      pick.className = 'pick';
      pick.textContent = `Vehicle ${n}`;
      pick.title = `Select vehicle ${n}'s start`;
      pick.setAttribute('aria-pressed', String(st.sel?.vehicle === i));
      pick.addEventListener('click', () => store.set({ sel: { kind: 'start', vehicle: i } }));
      const mode = document.createElement('select');
      mode.setAttribute('aria-label', `Mode of vehicle ${n}`);
      mode.dataset.vehicle = n;
      for (const m of MODES) mode.append(new Option(m, m, false, m === v.mode));
      mode.addEventListener('change', () => store.commit((doc) => { doc.vehicles[i].mode = mode.value; }));
      const remove = document.createElement('button');
      remove.type = 'button';
      remove.className = 'remove';
      remove.textContent = '✕';
      remove.title = `Remove vehicle ${n}`;
      remove.dataset.remove = n;
      remove.addEventListener('click', () => store.commit((doc) => { doc.vehicles.splice(i, 1); }));
      row.append(sw, pick, mode, remove);
      els.list.append(row);
    });
  }

  store.subscribe((st, prev) => {
    if (st.doc.vehicles !== prev.doc.vehicles || st.sel !== prev.sel) show(st);
  });
  show(store.get());
}
