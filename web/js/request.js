// The map document and the settings as the service's requests (api/openapi.yaml), and back.
// Pure functions: the page's state in, JSON out.
//
// The map is kept in metres. Its `origin` ({ lat, lon }, optional) places it on the earth: the
// requests then carry it (the replies give latitude and longitude beside each position), and the
// map's fly-inside fence (`world.fence`, a ring of [x, y]) is sent as the service reads a fence,
// an inclusion Polygon in `world.geojson` about that origin (geojson.js).

import { clone } from './geom.js';
import { fenceFeature, localizeRequest } from './geojson.js';
import { normaliseRequest, worldOnly } from './io.js';
import { MODES } from './modes.js';
import { storedObstacle } from './sensed.js';

export const EMPTY_DOC = {
  world: { obstacles: [], bounds: { min: [-50, -150], max: [350, 150] } },
  vehicles: [{ start: { position: [0, 0], heading: 0, velocity: [10, 0, 0] }, goal: { position: [300, 0], radius: 5 }, mode: 'hybrid' }],
  max_time: 300,
};

function world(doc) {
  const w = { obstacles: clone(doc.world.obstacles) };
  if (doc.world.bounds) w.bounds = clone(doc.world.bounds);
  // A fence has an origin (the page keeps them together: geoio.js), but a fence sent without one
  // would be refused as a whole request, so the check stays here too.
  if (doc.world.fence && doc.origin) w.geojson = fenceFeature(doc.world.fence, doc.origin);
  return w;
}

/** The request's first member: the map's origin, when it has one. */
const located = (doc) => (doc.origin ? { origin: clone(doc.origin) } : {});

/** settings: { vehicle, planner } as Settings.read() gives them. */
function plannerFor(settings, objective, mode) {
  return { ...clone(settings.planner), mode, objective };
}

/** The /v1/simulate request of the first vehicle flown in `mode`. */
export function simulateRequest(doc, settings, objective, mode) {
  const v = doc.vehicles[0];
  const req = {
    ...located(doc), vehicle: clone(settings.vehicle), planner: plannerFor(settings, objective, mode), world: world(doc), start: clone(v.start), goal: clone(v.goal),
  };
  if (doc.max_time !== undefined) req.max_time = doc.max_time;
  return req;
}

/** The vehicle of a fleet: without the range sensor, which /v1/fleet refuses (its vehicles fly
 * on the true map, each told of the others' paths; a sensed map is one flight's alone). */
function fleetVehicle(settings) {
  const { sensor, ...vehicle } = clone(settings.vehicle);
  return vehicle;
}

/** The /v1/fleet request of every vehicle, each in its own mode. */
export function fleetRequest(doc, settings, objective) {
  const vehicles = doc.vehicles.map((v) => ({
    vehicle: fleetVehicle(settings), planner: plannerFor(settings, objective, v.mode), start: clone(v.start), goal: clone(v.goal),
  }));
  const req = { ...located(doc), world: world(doc), vehicles };
  if (doc.max_time !== undefined) req.max_time = doc.max_time;
  return req;
}

const vehicleOf = (start, goal, mode) => ({
  start: { position: [...start.position], heading: start.heading ?? 0, velocity: start.velocity ? [...start.velocity] : [0, 0, 0] },
  goal: { position: [...goal.position], radius: goal.radius ?? 5 },
  mode: MODES.includes(mode) ? mode : 'hybrid',
});

/** A request's obstacles as the map keeps them (a grid's cells as base64: sensed.js). */
const obstaclesOf = (w) => w.obstacles.map((o) => clone(storedObstacle(o)));

/**
 * A world without vehicles (see io.js worldOnly) as the map's world: { world }, { problem }, or
 * null when v is something else.
 */
export function fromWorld(v) {
  const w = worldOnly(v);
  if (!w || w.problem) return w;
  return { world: { obstacles: obstaclesOf(w.world), bounds: w.world.bounds ? clone(w.world.bounds) : null } };
}

/**
 * A request (a /v1/simulate or /v1/plan request, a scenario file, or a /v1/fleet request) as
 * { doc, vehicle, planner } for the page, or { problem } in words. One with an origin may give its
 * positions in latitude and longitude and its zones and fence as world.geojson (geojson.js).
 */
export function fromRequest(v) {
  const raw = v && typeof v === 'object' && v.request && typeof v.request === 'object' ? v.request : v;
  const { request: r, origin, fence, problem: where } = localizeRequest(raw);
  if (where) return { problem: `The request cannot be placed: ${where}.` };
  const out = r && typeof r === 'object' && Array.isArray(r.vehicles) ? fromFleet(r) : fromSingle(r);
  if (out.doc && origin) out.doc.origin = origin;
  if (out.doc && fence) out.doc.world.fence = fence;
  return out;
}

function fromSingle(v) {
  const { request: r, problem } = normaliseRequest(v);
  if (problem) return { problem };
  const doc = {
    world: { obstacles: obstaclesOf(r.world), bounds: r.world.bounds ? clone(r.world.bounds) : null },
    vehicles: [vehicleOf(r.start, r.goal, r.planner?.mode)],
  };
  if (r.max_time !== undefined) doc.max_time = r.max_time;
  return { doc, vehicle: r.vehicle || {}, planner: r.planner || {} };
}

function fromFleet(r) {
  const vs = r.vehicles;
  if (!vs.length) return { problem: 'The fleet has no vehicles.' };
  for (const [i, m] of vs.entries()) {
    const { problem } = normaliseRequest({ world: r.world, start: m && m.start, goal: m && m.goal });
    if (problem) return { problem: `Vehicle ${i + 1}: ${problem}` };
  }
  const doc = {
    world: { obstacles: obstaclesOf(r.world), bounds: r.world.bounds ? clone(r.world.bounds) : null },
    vehicles: vs.map((m) => vehicleOf(m.start, m.goal, m.planner?.mode)),
  };
  if (r.max_time !== undefined) doc.max_time = r.max_time;
  // One vehicle and planner panel for the fleet: the first vehicle's settings.
  return { doc, vehicle: vs[0].vehicle || {}, planner: vs[0].planner || {} };
}
