// Draws the map from the state alone: grid, bounds, the fence, obstacles (the sensed ones by drawsensed.js),
// what a flight's lidar had seen by the playback time (drawseen.js), goals, starts, flown
// trajectories, the vehicles at the playback time, the "why" rollout, the shape being drawn and
// the selection's handles. A pure function of (canvas context, camera, state).

import { dirOf, fmt, rectCorners } from './geom.js';
import { drawGrid } from './view.js';
import { arrowLength, handlesFor } from './picking.js';
import { stateAt } from './playback.js';
import { startColour, goalColour } from './modes.js';
import { isSensed } from './sensed.js';
import { drawSensed } from './drawsensed.js';
import { drawSeen, drawSensorViews } from './drawseen.js';

const SELECTED = '#c2185b';
/** The fly-inside fence's outline (the legend's swatch: style.css .sw.fence). */
const FENCE = '#3949ab';

export function render(ctx, cam, state) {
  const dpr = window.devicePixelRatio || 1;
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.fillStyle = '#fbfcfd';
  ctx.fillRect(0, 0, cam.width, cam.height);
  drawGrid(ctx, cam);
  drawBounds(ctx, cam, state.doc.world.bounds);
  drawFence(ctx, cam, state.doc.world.fence);
  const { sel, errorTarget } = state;
  state.doc.world.obstacles.forEach((o, i) => {
    const selected = sel && sel.kind === 'obstacle' && sel.index === i;
    const bad = errorTarget && errorTarget.kind === 'obstacle' && errorTarget.index === i;
    if (isSensed(o)) drawSensed(ctx, cam, o, bad ? '#c00' : selected ? SELECTED : null);
    else if (o.velocity) drawMoving(ctx, cam, o, state.time || 0, selected, bad);
    else drawObstacle(ctx, cam, o, selected, bad);
  });
  drawSensorViews(ctx, cam, state);
  drawSeen(ctx, cam, state);
  const vs = state.doc.vehicles;
  const picked = (kind, v) => sel && sel.kind === kind && sel.vehicle === v;
  // A lone goal keeps its light green disc; a fleet's are tinted with their vehicle's colour.
  const fleet = vs.length > 1;
  vs.forEach((v, i) => drawGoal(ctx, cam, v.goal, picked('goal', i), goalColour(i, vs.length),
    fleet ? `${goalColour(i, vs.length)}26` : 'rgba(26, 154, 75, 0.15)', fleet ? `goal ${i + 1}` : 'goal'));
  drawTrajectories(ctx, cam, state);
  drawWhy(ctx, cam, state);
  vs.forEach((v, i) => drawStart(ctx, cam, v.start, state.radius, picked('start', i), startColour(i, vs.length), fleet ? `start ${i + 1}` : 'start'));
  drawVehicles(ctx, cam, state);
  drawClosest(ctx, cam, state);
  if (state.draft) drawDraft(ctx, cam, state.draft);
  drawHandles(ctx, cam, state);
}

function pathOf(ctx, cam, pts, close) {
  ctx.beginPath();
  subpath(ctx, cam, pts, close);
}

/** `pts` as one more piece of the current path. */
function subpath(ctx, cam, pts, close) {
  pts.forEach((p, i) => {
    const s = cam.toScreen(p);
    if (i === 0) ctx.moveTo(s[0], s[1]);
    else ctx.lineTo(s[0], s[1]);
  });
  if (close) ctx.closePath();
}

function drawBounds(ctx, cam, b) {
  if (!b) return;
  const a = cam.toScreen([b.max[0], b.min[1]]); // north-west corner: top-left on screen
  const c = cam.toScreen([b.min[0], b.max[1]]);
  ctx.save();
  ctx.fillStyle = 'rgba(40, 50, 60, 0.06)';
  ctx.beginPath();
  ctx.rect(0, 0, cam.width, cam.height);
  ctx.rect(a[0], a[1], c[0] - a[0], c[1] - a[1]);
  ctx.fill('evenodd');
  ctx.setLineDash([6, 4]);
  ctx.strokeStyle = '#8a96a3';
  ctx.strokeRect(a[0], a[1], c[0] - a[0], c[1] - a[1]);
  ctx.restore();
}

/** The fly-inside fence (a ring of [x, y]): the map outside it shaded, as outside the bounds,
 * and its outline solid, labelled. */
function drawFence(ctx, cam, ring) {
  if (!ring || ring.length < 3) return;
  ctx.save();
  ctx.beginPath();
  ctx.rect(0, 0, cam.width, cam.height);
  subpath(ctx, cam, ring, true);
  ctx.fillStyle = 'rgba(57, 73, 171, 0.07)';
  ctx.fill('evenodd');
  pathOf(ctx, cam, ring, true);
  ctx.strokeStyle = FENCE;
  ctx.lineWidth = 2;
  ctx.stroke();
  // The label at the northernmost vertex, just outside.
  const top = cam.toScreen(ring.reduce((a, p) => (p[0] > a[0] ? p : a)));
  ctx.fillStyle = FENCE;
  ctx.font = '12px system-ui, sans-serif';
  ctx.fillText('fence', top[0] + 4, top[1] - 5);
  ctx.restore();
}

/** The obstacle's outline as the current path; a polygon's holes are more rings of it, so that a
 * fill by the even-odd rule leaves them free. */
function shapePath(ctx, cam, o) {
  if (o.type === 'circle') {
    const c = cam.toScreen(o.center);
    ctx.beginPath();
    ctx.arc(c[0], c[1], Math.max(1, o.radius * cam.scale), 0, 2 * Math.PI);
  } else {
    pathOf(ctx, cam, o.type === 'rectangle' ? rectCorners(o) : o.vertices, true);
    if (o.type === 'polygon') for (const h of o.holes || []) subpath(ctx, cam, h, true);
  }
}

function drawObstacle(ctx, cam, o, selected, bad) {
  ctx.save();
  shapePath(ctx, cam, o);
  ctx.fillStyle = bad ? 'rgba(214, 40, 40, 0.55)' : 'rgba(70, 82, 96, 0.75)';
  ctx.fill('evenodd');
  ctx.lineWidth = selected || bad ? 2.5 : 1;
  ctx.strokeStyle = bad ? '#c00' : selected ? SELECTED : '#2f3842';
  ctx.stroke();
  ctx.restore();
}

/** The shape moved by `velocity` * `t` (m/s, [north, east]). */
function movedBy(o, t) {
  const [vn, ve] = o.velocity;
  const shift = (p) => [p[0] + vn * t, p[1] + ve * t];
  if (o.type === 'polygon') return { ...o, vertices: o.vertices.map(shift), ...(o.holes ? { holes: o.holes.map((h) => h.map(shift)) } : {}) };
  return { ...o, center: shift(o.center) };
}

/** A moving obstacle: an outline where it starts, the shape where it is at the playback time `t`
 * and an arrow for its velocity (the way it will go in the next 3 s). */
function drawMoving(ctx, cam, o, t, selected, bad) {
  ctx.save();
  ctx.globalAlpha = 0.35;
  ctx.setLineDash([4, 3]);
  shapePath(ctx, cam, o);
  ctx.strokeStyle = '#2f3842';
  ctx.stroke();
  ctx.restore();
  const now = movedBy(o, t);
  drawObstacle(ctx, cam, now, selected, bad);
  const from = now.type === 'polygon'
    ? now.vertices.reduce((a, p) => [a[0] + p[0] / now.vertices.length, a[1] + p[1] / now.vertices.length], [0, 0])
    : now.center;
  const to = [from[0] + 3 * o.velocity[0], from[1] + 3 * o.velocity[1]];
  const a = cam.toScreen(from);
  const b = cam.toScreen(to);
  const ang = Math.atan2(b[1] - a[1], b[0] - a[0]);
  ctx.save();
  ctx.strokeStyle = '#e65100';
  ctx.fillStyle = '#e65100';
  ctx.lineWidth = 2;
  ctx.beginPath();
  ctx.moveTo(a[0], a[1]);
  ctx.lineTo(b[0], b[1]);
  ctx.stroke();
  ctx.beginPath();
  ctx.moveTo(b[0], b[1]);
  ctx.lineTo(b[0] - 9 * Math.cos(ang - 0.4), b[1] - 9 * Math.sin(ang - 0.4));
  ctx.lineTo(b[0] - 9 * Math.cos(ang + 0.4), b[1] - 9 * Math.sin(ang + 0.4));
  ctx.closePath();
  ctx.fill();
  ctx.restore();
}

function drawGoal(ctx, cam, g, selected, colour, fill, label) {
  const c = cam.toScreen(g.position);
  const r = Math.max(4, g.radius * cam.scale);
  ctx.save();
  ctx.beginPath();
  ctx.arc(c[0], c[1], r, 0, 2 * Math.PI);
  ctx.fillStyle = fill;
  ctx.fill();
  ctx.lineWidth = selected ? 2.5 : 1.5;
  ctx.strokeStyle = selected ? SELECTED : colour;
  ctx.stroke();
  ctx.beginPath();
  ctx.moveTo(c[0] - 6, c[1]);
  ctx.lineTo(c[0] + 6, c[1]);
  ctx.moveTo(c[0], c[1] - 6);
  ctx.lineTo(c[0], c[1] + 6);
  ctx.stroke();
  ctx.fillStyle = colour;
  ctx.font = '12px system-ui, sans-serif';
  ctx.fillText(label, c[0] + r + 4, c[1] - 4);
  ctx.restore();
}

/** A vehicle symbol: its footprint to scale and a triangle pointing along the heading. */
export function drawVehicle(ctx, cam, position, heading, radius, colour) {
  const c = cam.toScreen(position);
  const f = [Math.sin(heading), -Math.cos(heading)]; // heading on screen
  const r = [-f[1], f[0]];
  ctx.save();
  ctx.beginPath();
  ctx.arc(c[0], c[1], Math.max(2, radius * cam.scale), 0, 2 * Math.PI);
  ctx.fillStyle = `${colour}33`;
  ctx.fill();
  ctx.strokeStyle = colour;
  ctx.lineWidth = 1.5;
  ctx.stroke();
  ctx.beginPath();
  ctx.moveTo(c[0] + f[0] * 11, c[1] + f[1] * 11);
  ctx.lineTo(c[0] - f[0] * 6 + r[0] * 6, c[1] - f[1] * 6 + r[1] * 6);
  ctx.lineTo(c[0] - f[0] * 3, c[1] - f[1] * 3);
  ctx.lineTo(c[0] - f[0] * 6 - r[0] * 6, c[1] - f[1] * 6 - r[1] * 6);
  ctx.closePath();
  ctx.fillStyle = colour;
  ctx.fill();
  ctx.strokeStyle = '#fff';
  ctx.lineWidth = 1;
  ctx.stroke();
  ctx.restore();
}

function drawStart(ctx, cam, st, radius, selected, colour, label) {
  const c = cam.toScreen(st.position);
  const d = dirOf(st.heading);
  const L = arrowLength(radius, cam);
  const tip = cam.toScreen([st.position[0] + d[0] * L, st.position[1] + d[1] * L]);
  ctx.save();
  ctx.strokeStyle = selected ? SELECTED : colour;
  ctx.fillStyle = ctx.strokeStyle;
  ctx.lineWidth = 2;
  ctx.beginPath();
  ctx.moveTo(c[0], c[1]);
  ctx.lineTo(tip[0], tip[1]);
  ctx.stroke();
  const f = [(tip[0] - c[0]) / Math.hypot(tip[0] - c[0], tip[1] - c[1]), (tip[1] - c[1]) / Math.hypot(tip[0] - c[0], tip[1] - c[1])];
  ctx.beginPath();
  ctx.moveTo(tip[0] + f[0] * 4, tip[1] + f[1] * 4);
  ctx.lineTo(tip[0] - f[0] * 8 - f[1] * 6, tip[1] - f[1] * 8 + f[0] * 6);
  ctx.lineTo(tip[0] - f[0] * 8 + f[1] * 6, tip[1] - f[1] * 8 - f[0] * 6);
  ctx.closePath();
  ctx.fill();
  ctx.beginPath();
  ctx.arc(c[0], c[1], Math.max(5, radius * cam.scale), 0, 2 * Math.PI);
  ctx.fillStyle = `${colour}33`;
  ctx.fill();
  ctx.stroke();
  ctx.font = '12px system-ui, sans-serif';
  ctx.fillStyle = ctx.strokeStyle;
  ctx.fillText(label, c[0] + 9, c[1] + 16);
  ctx.restore();
}

function drawTrajectories(ctx, cam, state) {
  const drawn = state.flights.filter((f) => f.reply && f.reply.trajectory && f.reply.trajectory.length);
  drawn.forEach((f, i) => {
    const tr = f.reply.trajectory;
    ctx.save();
    ctx.globalAlpha = state.stale ? 0.35 : 1;
    ctx.strokeStyle = f.colour;
    // The modes compared (drawn holonomic, non-holonomic, hybrid): each wider than those drawn
    // over it, so a mode flying the same line as a later one still shows at its sides.
    ctx.lineWidth = f.vehicle === undefined ? 2.5 + 3 * (drawn.length - 1 - i) : 2.5;
    ctx.lineJoin = 'round';
    pathOf(ctx, cam, tr.map((p) => p.position), false);
    ctx.stroke();
    // Step dots show where a click asks "why?".
    const spacing = tr.length > 1 ? cam.scale * Math.hypot(...[0, 1].map((k) => tr[tr.length - 1].position[k] - tr[0].position[k])) / tr.length : 0;
    if (spacing > 2.5 || cam.scale > 3) {
      ctx.fillStyle = f.colour;
      for (const p of tr) {
        const s = cam.toScreen(p.position);
        ctx.fillRect(s[0] - 1.5, s[1] - 1.5, 3, 3);
      }
    }
    ctx.restore();
  });
}

function drawWhy(ctx, cam, state) {
  const w = state.why;
  if (!w || !w.state) return;
  ctx.save();
  const s = cam.toScreen(w.state.position);
  ctx.strokeStyle = '#111';
  ctx.lineWidth = 2;
  ctx.beginPath();
  ctx.arc(s[0], s[1], 8, 0, 2 * Math.PI);
  ctx.stroke();
  const pr = w.reply && w.reply.predicted;
  if (pr && pr.length && state.showPredicted) {
    ctx.setLineDash([5, 4]);
    ctx.strokeStyle = '#111';
    pathOf(ctx, cam, [w.state.position, ...pr.map((p) => p.position)], false);
    ctx.stroke();
    const last = pr[pr.length - 1];
    ctx.setLineDash([]);
    drawVehicle(ctx, cam, last.position, last.heading, state.radius, '#111111');
  }
  ctx.restore();
}

function drawVehicles(ctx, cam, state) {
  for (const f of state.flights) {
    const tr = f.reply && f.reply.trajectory;
    if (!tr || tr.length === 0) continue;
    const st = stateAt(tr, state.time);
    drawVehicle(ctx, cam, st.position, st.heading, f.radius ?? state.radius, f.colour);
  }
}

/** A fleet's closest approach: where the two were at that moment, joined by a dashed line. */
function drawClosest(ctx, cam, state) {
  const c = state.closest;
  if (!c) return;
  const at = c.between.map((i) => state.flights.find((f) => f.vehicle === i)?.reply?.trajectory);
  if (!at.every((tr) => tr && tr.length)) return;
  const [a, b] = at.map((tr) => cam.toScreen(stateAt(tr, c.t).position));
  ctx.save();
  ctx.strokeStyle = '#111';
  ctx.lineWidth = 1.5;
  ctx.setLineDash([3, 3]);
  ctx.beginPath();
  ctx.moveTo(a[0], a[1]);
  ctx.lineTo(b[0], b[1]);
  ctx.stroke();
  ctx.setLineDash([]);
  for (const p of [a, b]) {
    ctx.beginPath();
    ctx.arc(p[0], p[1], 5, 0, 2 * Math.PI);
    ctx.stroke();
  }
  ctx.fillStyle = '#111';
  ctx.font = '12px system-ui, sans-serif';
  ctx.fillText(`closest ${fmt(c.distance, 2)} m at ${fmt(c.t, 1)} s`, Math.max(a[0], b[0]) + 8, (a[1] + b[1]) / 2);
  ctx.restore();
}

function drawDraft(ctx, cam, d) {
  ctx.save();
  ctx.setLineDash([5, 4]);
  ctx.strokeStyle = SELECTED;
  ctx.fillStyle = 'rgba(194, 24, 91, 0.12)';
  ctx.lineWidth = 1.5;
  if (d.type === 'shape') {
    const o = d.shape;
    if (o.type === 'circle') {
      const c = cam.toScreen(o.center);
      ctx.beginPath();
      ctx.arc(c[0], c[1], Math.max(1, o.radius * cam.scale), 0, 2 * Math.PI);
    } else pathOf(ctx, cam, rectCorners(o), true);
    ctx.fill();
    ctx.stroke();
  } else if (d.type === 'polygon') {
    pathOf(ctx, cam, d.hover ? [...d.vertices, d.hover] : d.vertices, false);
    ctx.stroke();
    ctx.setLineDash([]);
    d.vertices.forEach((v, i) => {
      const s = cam.toScreen(v);
      ctx.beginPath();
      ctx.arc(s[0], s[1], i === 0 ? 6 : 3.5, 0, 2 * Math.PI);
      ctx.fillStyle = i === 0 ? '#fff' : SELECTED;
      ctx.fill();
      ctx.stroke();
    });
  }
  ctx.restore();
}

function drawHandles(ctx, cam, state) {
  const hs = handlesFor(state, cam);
  if (!hs.length) return;
  ctx.save();
  const rot = hs.find((h) => h.id === 'rotate');
  if (rot) {
    const o = state.doc.world.obstacles[state.sel.index];
    const a = cam.toScreen(o.center);
    const b = cam.toScreen(rot.p);
    ctx.strokeStyle = SELECTED;
    ctx.beginPath();
    ctx.moveTo(a[0], a[1]);
    ctx.lineTo(b[0], b[1]);
    ctx.stroke();
  }
  for (const h of hs) {
    const s = cam.toScreen(h.p);
    ctx.fillStyle = '#fff';
    ctx.strokeStyle = SELECTED;
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    if (h.id === 'rotate' || h.id === 'heading') ctx.arc(s[0], s[1], 6, 0, 2 * Math.PI);
    else ctx.rect(s[0] - 5, s[1] - 5, 10, 10);
    ctx.fill();
    ctx.stroke();
  }
  ctx.restore();
}
