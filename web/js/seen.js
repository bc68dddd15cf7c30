// What a flight's range sensor had seen (api/openapi.yaml: Vehicle.sensor, SimulateReply.seen):
// the returns, each with the time it was first seen, as packed arrays made once per reply, so a
// playback frame finds the returns seen by then with a binary search, not a scan of thousands.
// Pure functions of the reply; no drawing here (drawseen.js draws).

// A reply's `seen` is frozen in the store and outlives many frames: one packing per object.
const packed = new WeakMap();

/** { x, y, t: Float64Array, n } of a reply's `seen` (t non-decreasing, as the service sends it). */
export function seenOf(seen) {
  let p = packed.get(seen);
  if (p) return p;
  const n = Math.min(seen.points.length, seen.t.length);
  p = { x: new Float64Array(n), y: new Float64Array(n), t: new Float64Array(n), n };
  for (let k = 0; k < n; k++) {
    p.x[k] = seen.points[k][0];
    p.y[k] = seen.points[k][1];
    p.t[k] = seen.t[k];
  }
  packed.set(seen, p);
  return p;
}

/** How many returns were seen at or before time t: the first p.n that are, by t's order. */
export function seenBy(p, t) {
  let lo = 0;
  let hi = p.n;
  while (lo < hi) {
    const mid = (lo + hi) >> 1;
    if (p.t[mid] <= t) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

/** The flight's returns seen by playback time `time`; every one from the flight's end on (the
 * last look may be stamped after the last trajectory step), so the end shows the whole scan. */
export function seenCount(flight, time) {
  const seen = flight.reply?.seen;
  if (!seen) return 0;
  const p = seenOf(seen);
  const tr = flight.reply.trajectory;
  if (!tr?.length || time >= tr[tr.length - 1].t) return p.n;
  return seenBy(p, time);
}

/** The sensor a flight flew with ({ fov, range, rays }), or null: its request says. */
export const sensorOf = (flight) => (flight.reply?.seen && flight.request?.vehicle?.sensor) || null;

/**
 * The world the planner knew at time t of a sensed flight, for /v1/plan's "why?": the returns
 * seen by then as one point set, the moving obstacles (the planner is told of those, sensor or
 * not) and the bounds. The true map would explain a choice the planner never faced.
 */
export function knownWorld(world, seen, t) {
  const k = seenBy(seenOf(seen), t);
  const points = { type: 'points', points: seen.points.slice(0, k) };
  const w = { obstacles: [...world.obstacles.filter((o) => o.velocity), points] };
  if (world.bounds) w.bounds = world.bounds;
  return w;
}
