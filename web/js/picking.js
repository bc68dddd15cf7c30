// What is where on the map, from the state and the camera alone: the selection's handles and
// what a screen point hits. The drawing (render.js) and the tools (tools.js) both ask here, so
// a handle is grabbed exactly where it is drawn.

import { dirOf, dist, hitObstacle, rectCorners } from './geom.js';
import { isSensed } from './sensed.js';

const HANDLE_PX = 7;

/** Length of a start's heading arrow, in metres. */
export const arrowLength = (radius, cam) => Math.max(radius * 3, 40 / cam.scale);

/** Handles of the selected item: [{ id, i?, p: world point }]. */
export function handlesFor(state, cam) {
  const s = state.sel;
  if (!s) return [];
  if (s.kind === 'start') {
    const st = state.doc.vehicles[s.vehicle].start;
    const d = dirOf(st.heading);
    const L = arrowLength(state.radius, cam);
    return [{ id: 'heading', p: [st.position[0] + d[0] * L, st.position[1] + d[1] * L] }];
  }
  if (s.kind === 'goal') {
    const g = state.doc.vehicles[s.vehicle].goal;
    return [{ id: 'goalRadius', p: [g.position[0], g.position[1] + g.radius] }];
  }
  const o = state.doc.world.obstacles[s.index];
  if (!o || isSensed(o)) return []; // a sensed obstacle is kept as sensed: nothing to drag
  if (o.type === 'circle') return [{ id: 'radius', p: [o.center[0], o.center[1] + o.radius] }];
  if (o.type === 'polygon') {
    const holes = (o.holes || []).flatMap((h, ring) => h.map((p, i) => ({ id: 'vertex', ring, i, p })));
    return [...o.vertices.map((p, i) => ({ id: 'vertex', i, p })), ...holes];
  }
  const hs = rectCorners(o).map((p, i) => ({ id: 'corner', i, p }));
  const d = dirOf(o.rotation || 0);
  const L = o.size[0] / 2 + 24 / cam.scale;
  hs.push({ id: 'rotate', p: [o.center[0] + d[0] * L, o.center[1] + d[1] * L] });
  return hs;
}

/** The step of a flown trajectory nearest screen point s, within 6 px: { id, index } or null.
 * Only flights that can be asked "why?" (the single vehicle's modes) count. */
export function trajectoryPointAt(state, cam, s) {
  let best = null;
  let bestD = 6;
  for (const f of state.flights) {
    const tr = f.reply?.trajectory;
    if (!tr || f.vehicle !== undefined) continue;
    tr.forEach((p, index) => {
      const q = cam.toScreen(p.position);
      const d = Math.hypot(q[0] - s[0], q[1] - s[1]);
      if (d < bestD) {
        bestD = d;
        best = { id: f.id, index };
      }
    });
  }
  return best;
}

/** What is under screen point s: a handle, a start, a goal, a trajectory point or an obstacle. */
export function hitTest(state, cam, s) {
  const w = cam.toWorld(s);
  const tol = HANDLE_PX / cam.scale;
  for (const h of handlesFor(state, cam)) {
    const hp = cam.toScreen(h.p);
    if (Math.hypot(hp[0] - s[0], hp[1] - s[1]) <= HANDLE_PX + 2) return { kind: 'handle', handle: h };
  }
  const vs = state.doc.vehicles;
  for (let v = vs.length - 1; v >= 0; v--) {
    if (dist(w, vs[v].start.position) <= Math.max(state.radius, tol * 1.5)) return { kind: 'start', vehicle: v };
  }
  for (let v = vs.length - 1; v >= 0; v--) {
    if (dist(w, vs[v].goal.position) <= Math.max(vs[v].goal.radius, tol)) return { kind: 'goal', vehicle: v };
  }
  const tp = trajectoryPointAt(state, cam, s);
  if (tp) return { kind: 'trajectory', ...tp };
  const obs = state.doc.world.obstacles;
  for (let i = obs.length - 1; i >= 0; i--) {
    if (hitObstacle(obs[i], w, tol)) return { kind: 'obstacle', index: i };
  }
  return null;
}
