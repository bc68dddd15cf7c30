// Plane geometry in the world frame: x north, y east, metres.
// Angles (heading, rectangle rotation) are radians, 0 = north, positive clockwise,
// so the unit vector of angle a is [cos a, sin a].

import { hitSensed, isSensed, sensedBox } from './sensed.js';

export const DEG = Math.PI / 180;
export const KT = 1852 / 3600; // one knot in m/s

export const dist = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1]);
export const dirOf = (a) => [Math.cos(a), Math.sin(a)];
export const angleTo = (from, to) => Math.atan2(to[1] - from[1], to[0] - from[0]);
export const wrapAngle = (a) => Math.atan2(Math.sin(a), Math.cos(a));
export const clone = (v) => JSON.parse(JSON.stringify(v));

/** Corners of a rectangle obstacle, in order around it. */
export function rectCorners(o) {
  const [cx, cy] = o.center;
  const [L, W] = o.size;
  const c = Math.cos(o.rotation || 0);
  const s = Math.sin(o.rotation || 0);
  return [[1, 1], [-1, 1], [-1, -1], [1, -1]].map(([a, b]) => {
    const u = (a * L) / 2;
    const v = (b * W) / 2;
    return [cx + u * c - v * s, cy + u * s + v * c];
  });
}

/** A world point in a rectangle's own frame: [u along its length, v along its width]. */
export function rectLocal(o, p) {
  const dx = p[0] - o.center[0];
  const dy = p[1] - o.center[1];
  const c = Math.cos(o.rotation || 0);
  const s = Math.sin(o.rotation || 0);
  return [dx * c + dy * s, -dx * s + dy * c];
}

export function pointInPolygon(p, verts) {
  let inside = false;
  for (let i = 0, j = verts.length - 1; i < verts.length; j = i++) {
    const [xi, yi] = verts[i];
    const [xj, yj] = verts[j];
    if ((yi > p[1]) !== (yj > p[1]) && p[0] < ((xj - xi) * (p[1] - yi)) / (yj - yi) + xi) inside = !inside;
  }
  return inside;
}

export function segmentDistance(p, a, b) {
  const dx = b[0] - a[0];
  const dy = b[1] - a[1];
  const len2 = dx * dx + dy * dy;
  let t = len2 > 0 ? ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2 : 0;
  t = Math.max(0, Math.min(1, t));
  return Math.hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy);
}

/** Vertices of any obstacle's outline (a circle gives none). */
export function outline(o) {
  if (o.type === 'rectangle') return rectCorners(o);
  if (o.type === 'polygon') return o.vertices;
  return [];
}

/** Is p inside the obstacle or within tol metres of its outline? */
export function hitObstacle(o, p, tol) {
  if (isSensed(o)) return hitSensed(o, p, tol);
  if (o.type === 'circle') return dist(p, o.center) <= o.radius + tol;
  if (o.type === 'rectangle') {
    const [u, v] = rectLocal(o, p);
    return Math.abs(u) <= o.size[0] / 2 + tol && Math.abs(v) <= o.size[1] / 2 + tol;
  }
  // A polygon's holes are free space: a point in one is not in the polygon, but near its edge is.
  const holes = o.holes || [];
  if (pointInPolygon(p, o.vertices) && !holes.some((h) => pointInPolygon(p, h))) return true;
  for (const vs of [o.vertices, ...holes]) {
    for (let i = 0; i < vs.length; i++) {
      if (segmentDistance(p, vs[i], vs[(i + 1) % vs.length]) <= tol) return true;
    }
  }
  return false;
}

export function translateObstacle(o, dx, dy) {
  const shift = ([x, y]) => [x + dx, y + dy];
  if (o.type === 'polygon') {
    o.vertices = o.vertices.map(shift);
    if (o.holes) o.holes = o.holes.map((h) => h.map(shift));
  } else o.center = shift(o.center);
}

export function obstacleCenter(o) {
  if (o.type !== 'polygon') return o.center;
  const n = o.vertices.length;
  return o.vertices.reduce((s, v) => [s[0] + v[0] / n, s[1] + v[1] / n], [0, 0]);
}

/** Axis-aligned box around an obstacle: [minx, miny, maxx, maxy], or null (an empty point set). */
export function obstacleBox(o) {
  if (isSensed(o)) return sensedBox(o);
  if (o.type === 'circle') {
    const [x, y] = o.center;
    return [x - o.radius, y - o.radius, x + o.radius, y + o.radius];
  }
  const vs = outline(o);
  const xs = vs.map((v) => v[0]);
  const ys = vs.map((v) => v[1]);
  return [Math.min(...xs), Math.min(...ys), Math.max(...xs), Math.max(...ys)];
}

/** Round to a few decimals so exported maps stay readable. */
export const round = (v, d = 3) => Math.round(v * 10 ** d) / 10 ** d;
export const roundPt = (p, d = 3) => [round(p[0], d), round(p[1], d)];

/** Format a number for people: fixed decimals, no "-0". */
export function fmt(v, d = 1) {
  if (v === undefined || v === null || Number.isNaN(v)) return '–';
  if (!Number.isFinite(v)) return v > 0 ? '∞' : '−∞';
  const s = Number(v).toFixed(d);
  return /^-0(\.0*)?$/.test(s) ? s.slice(1) : s;
}

/** `fmt` without trailing zeros after the point ("2.50" -> "2.5", "30" stays "30"). */
export function fmtShort(v, d = 2) {
  const s = fmt(v, d);
  return s.includes('.') ? s.replace(/\.?0+$/, '') : s;
}
