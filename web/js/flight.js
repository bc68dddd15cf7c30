// Flying and asking "why": the requests to the service, their replies into the store, and the
// service's errors shown in words next to their cause.

import * as api from './api.js';
import { DEG, fmt } from './geom.js';
import { MODES, MODE_COLOR, MODE_LABEL, vehicleColour } from './modes.js';
import { fleetRequest, simulateRequest } from './request.js';
import { fieldLabel } from './settings.js';
import { terms } from './heatmap.js';
import { stepIndexAt } from './playback.js';
import { knownWorld } from './seen.js';

/**
 * store: the page's store; settings: the settings panel; playback, heat: those views;
 * els: { fly, status, error, objective, modeBox(mode), whyInfo, whyError, whySection }.
 */
export function createFlights({ store, settings, playback, heat, els }) {
  let busy = false;
  let generation = 0; // bumped whenever the flights are cleared, so late replies of old flights are dropped
  const whyPrompt = els.whyInfo.textContent; // what the "why" panel says before any point is asked

  const request = (mode) => simulateRequest(store.get().doc, settings.read(), els.objective.value, mode);
  const isFleet = () => store.get().doc.vehicles.length > 1;

  /** What Import / export shows: { path, body } of the request Fly would send (one mode of a lone vehicle). */
  const exported = (mode) => (isFleet()
    ? { path: '/v1/fleet', body: fleetRequest(store.get().doc, settings.read(), els.objective.value) }
    : { path: '/v1/simulate', body: request(mode) });

  function clear() {
    generation += 1;
    store.set({ flights: [], stale: false, why: null, closest: null });
    heat.clear();
    els.whyError.textContent = '';
    els.whyInfo.textContent = whyPrompt;
    playback.pause();
    playback.setDuration(0);
  }

  function clearErrors() {
    els.error.textContent = '';
    settings.clearErrors();
    store.set({ selError: null, errorTarget: null, mapError: null });
  }

  function setBusy(on) {
    busy = on;
    els.fly.disabled = on;
    els.fly.textContent = on ? 'Flying…' : 'Fly';
  }

  function updateDuration() {
    const ends = store.get().flights.map((f) => f.reply?.trajectory).filter((t) => t && t.length).map((t) => t[t.length - 1].t);
    playback.setDuration(ends.length ? Math.max(...ends) : 0);
  }

  const replaceFlight = (id, patch) => store.set({ flights: store.get().flights.map((f) => (f.id === id ? { ...f, pending: false, ...patch } : f)) });

  async function fly() {
    if (busy) return;
    clearErrors();
    if (store.get().doc.world.fence && !store.get().doc.origin) {
      els.error.textContent = 'The fence is placed on the earth by the map\'s origin: set the origin (or remove the fence) to fly.';
      return;
    }
    if (isFleet()) {
      await flyFleet();
      return;
    }
    const modes = MODES.filter((m) => els.modeBox(m).checked);
    if (!modes.length) {
      els.error.textContent = 'Tick at least one mode to fly.';
      return;
    }
    clear();
    const gen = generation;
    setBusy(true);
    const t0 = performance.now();
    els.status.textContent = `simulating ${modes.join(', ')}…`;
    store.set({ flights: modes.map((mode) => ({ id: mode, mode, colour: MODE_COLOR[mode], pending: true })) });
    await Promise.all(modes.map(async (mode) => {
      const req = request(mode);
      const res = await api.simulate(req);
      if (gen !== generation) return;
      replaceFlight(mode, res.ok ? { request: req, reply: res.data, radius: store.get().radius } : { request: req, error: res.error });
      updateDuration();
    }));
    setBusy(false);
    if (gen !== generation) {
      els.status.textContent = 'the map changed: that flight was dropped';
      return;
    }
    const flights = store.get().flights;
    els.status.textContent = `done in ${fmt((performance.now() - t0) / 1000, 1)} s`;
    const failed = flights.filter((f) => f.error);
    if (failed.length) showServiceErrors(failed.map((f) => ({ what: f.mode, error: f.error })), els.error, true);
    if (flights.some((f) => f.reply)) {
      playback.set(0);
      playback.play();
    }
  }

  /** Every vehicle in one /v1/fleet request: one flight per vehicle, and their closest approach. */
  async function flyFleet() {
    clear();
    const gen = generation;
    setBusy(true);
    const t0 = performance.now();
    const doc = store.get().doc;
    const req = fleetRequest(doc, settings.read(), els.objective.value);
    // The fleet's request leaves the sensor out (request.js): say so, so a ticked lidar that did
    // not fly is not taken for one that did.
    const unsensed = settings.read().vehicle.sensor ? ' on the true map (a fleet flies without the lidar)' : '';
    els.status.textContent = `flying a fleet of ${doc.vehicles.length}${unsensed}…`;
    const row = (v, i) => ({ id: `vehicle-${i + 1}`, vehicle: i, mode: v.mode, colour: vehicleColour(i) });
    store.set({ flights: doc.vehicles.map((v, i) => ({ ...row(v, i), pending: true })) });
    const res = await api.fleet(req);
    setBusy(false);
    if (gen !== generation) {
      els.status.textContent = 'the map changed: that flight was dropped';
      return;
    }
    els.status.textContent = `done in ${fmt((performance.now() - t0) / 1000, 1)} s${unsensed}`;
    const radius = store.get().radius;
    if (!res.ok) {
      store.set({ flights: doc.vehicles.map((v, i) => ({ ...row(v, i), request: req.vehicles[i], error: res.error })) });
      showServiceErrors([{ what: 'the fleet', error: res.error }], els.error, true);
      return;
    }
    store.set({
      flights: doc.vehicles.map((v, i) => ({ ...row(v, i), request: req.vehicles[i], reply: res.data.vehicles[i], radius })),
      closest: res.data.closest_approach || null,
    });
    updateDuration();
    playback.set(0);
    playback.play();
  }

  /** Ask the planner what it weighed at step `index` of flight `id` (at the playback time without one). */
  async function whyAt(id, index) {
    const f = store.get().flights.find((x) => x.id === id);
    const tr = f?.reply?.trajectory;
    const step = tr?.[index ?? stepIndexAt(tr || [], store.get().time)];
    if (!step) return;
    const mode = f.mode;
    const state = { position: step.position, heading: step.heading, velocity: step.velocity };
    const r = f.request;
    // A sensed flight planned on what it had seen by then: ask about that map, not the true one.
    const world = f.reply.seen ? knownWorld(r.world, f.reply.seen, step.t) : r.world;
    // The flight's origin too: its world may hold the fence as GeoJSON, and the reply is located.
    const req = { ...(r.origin ? { origin: r.origin } : {}), vehicle: r.vehicle, planner: r.planner, world, state, goal: r.goal, evaluation: true };
    const why = { id, index, state, t: step.t };
    store.set({ why });
    playback.pause();
    playback.set(step.t);
    els.whyError.textContent = '';
    els.whyInfo.textContent = `Asking the ${mode} planner at t = ${fmt(step.t, 1)} s…`;
    els.whySection.scrollIntoView({ block: 'nearest' });
    const res = await api.plan(req);
    if (store.get().why !== why) return; // a newer click won
    if (!res.ok) {
      els.whyInfo.textContent = `${mode} at t = ${fmt(step.t, 1)} s:`;
      showServiceErrors([{ what: mode, error: res.error }], els.whyError, false);
      heat.clear();
      return;
    }
    const p = res.data;
    const c = p.command || [0, 0, 0];
    const sc = p.score || {};
    const cand = p.candidates || {};
    els.whyInfo.textContent = `${MODE_LABEL[mode]} at t = ${fmt(step.t, 1)} s, x ${fmt(step.position[0], 1)} y ${fmt(step.position[1], 1)}, `
      + `heading ${fmt(step.heading / DEG, 0)}°, v = [${step.velocity.map((v, k) => fmt(k === 2 ? v / DEG : v, 1)).join(', ')}]. `
      + `${p.status}: chose vx ${fmt(c[0], 1)} m/s, vy ${fmt(c[1], 1)} m/s, ω ${fmt(c[2] / DEG, 1)} °/s, J = ${fmt(sc.total, 3)} `
      + `(${terms(sc)}); `
      + `${cand.admissible ?? '?'} of ${cand.evaluated ?? '?'} candidates admissible.`;
    heat.show(p);
    store.set({ why: { ...why, reply: p } });
  }

  /** Service errors in plain words in `el`, and at the field each names. list: [{ what, error }]. */
  function showServiceErrors(list, el, named) {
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
      lines.push(`${named ? `${whats.join(', ')}: ` : ''}the service said: ${error.message}${fieldText} [${status}]`);
      markField(error.field, `${error.message}${fieldText}`);
    }
    el.textContent = lines.join('\n');
  }

  function markField(field, message) {
    if (!field) return;
    // A fleet's fields are named under vehicles.N: the vehicle's start or goal, or a setting.
    const v = /^vehicles\.(\d+)\.(.*)$/.exec(field);
    if (v && store.get().doc.vehicles[Number(v[1])]) {
      const [, n, rest] = v;
      if (rest.startsWith('start') || rest.startsWith('goal')) {
        store.set({ sel: { kind: rest.startsWith('start') ? 'start' : 'goal', vehicle: Number(n) }, selError: { path: field, message } });
      } else settings.showError(rest, message);
      return;
    }
    if (settings.showError(field, message)) return;
    if (field === 'planner.objective' || field === 'planner.mode') return;
    const m = /^world\.obstacles\.(\d+)/.exec(field);
    if (m && store.get().doc.world.obstacles[Number(m[1])]) {
      const ref = { kind: 'obstacle', index: Number(m[1]) };
      store.set({ errorTarget: ref, sel: ref, selError: { path: field, message } });
      return;
    }
    if (field.startsWith('start') || field.startsWith('goal')) {
      store.set({ sel: { kind: field.startsWith('start') ? 'start' : 'goal', vehicle: 0 }, selError: { path: field, message } });
      return;
    }
    if (field.startsWith('world.bounds') || field === 'max_time') store.set({ mapError: { field, message } });
  }

  return { fly, whyAt, clear, clearErrors, exported };
}
