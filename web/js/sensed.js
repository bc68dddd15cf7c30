// Sensed obstacles (api/openapi.yaml: OccupancyGrid, Scan, Points): what a sensor gave rather
// than what a person drew. The page keeps them as imported and sends them back unchanged (a
// grid's cells as base64), so the drawing tools leave them alone; a whole one can be deleted.
// Pure functions of the obstacle: its cells, its returns, its extent, what a click hits and a
// summary in words. No module imports here, so geom.js can ask this one.

export const SENSED = ['occupancy_grid', 'scan', 'points'];
export const isSensed = (o) => SENSED.includes(o && o.type);
export const SENSED_LABEL = { occupancy_grid: 'occupancy grid', scan: 'scan', points: 'points' };

const THRESHOLD = 65; // the service's default occupied_threshold (map_server's 0.65)

// ---- Occupancy grids ----

/** The int8 bytes of base64 text (-1 is 0xFF). Throws on text that is not base64. */
function decodeBase64(text) {
  const bin = atob(text);
  const cells = new Int8Array(bin.length);
  // An Int8Array stores 255 as -1: two's complement, as the wire means it.
  for (let k = 0; k < bin.length; k++) cells[k] = bin.charCodeAt(k);
  return cells;
}

/** Base64 of int8 values (a JSON array's or an Int8Array's). */
export function encodeBase64(values) {
  const bytes = new Uint8Array(values); // -1 becomes 255: the conversion wraps, as two's complement does
  let bin = '';
  // fromCharCode takes its arguments on the stack: a few thousand at a time.
  for (let k = 0; k < bytes.length; k += 0x2000) bin += String.fromCharCode.apply(null, bytes.subarray(k, k + 0x2000));
  return btoa(bin);
}

// A grid is decoded once per data, not per frame or pointer move: a few recent decodings are
// kept (undo steps and the store's copies hold equal text, which compares equal), and each
// obstacle object remembers its own, so a pointer move does not compare megabytes of text.
const decoded = [];
const byObstacle = new WeakMap();

/**
 * A grid's cells and counts: { cells: Int8Array (cells[j * width + i]), occupied, unknown }.
 * `unknown` counts the -1 cells whichever way `o.unknown` takes them.
 */
export function gridInfo(o) {
  const same = (d) => d && d.data === o.data && d.threshold === threshold(o);
  const mine = byObstacle.get(o);
  if (same(mine)) return mine;
  const hit = decoded.find(same);
  if (hit) {
    byObstacle.set(o, hit);
    return hit;
  }
  const cells = Array.isArray(o.data) ? Int8Array.from(o.data) : decodeBase64(o.data);
  const t = threshold(o);
  let occupied = 0;
  let unknown = 0;
  for (let k = 0; k < cells.length; k++) {
    if (cells[k] < 0) unknown += 1;
    else if (cells[k] >= t) occupied += 1;
  }
  const info = { data: o.data, threshold: t, cells, occupied, unknown };
  decoded.unshift(info);
  decoded.length = Math.min(decoded.length, 4);
  byObstacle.set(o, info);
  return info;
}

export const threshold = (o) => o.occupied_threshold ?? THRESHOLD;
export const unknownBlocks = (o) => o.unknown === 'obstacle';

/** Does a cell of this value stop the vehicle? (Unknown is any negative: the wire's -1.) */
export const cellBlocks = (o, v) => (v < 0 ? unknownBlocks(o) : v >= threshold(o));

/** The grid's extent: [minx, miny, maxx, maxy]. */
export const gridBox = (o) => [o.origin[0], o.origin[1], o.origin[0] + o.width * o.resolution, o.origin[1] + o.height * o.resolution];

/** Is any blocking cell within tol metres (a box) of p? At most 64 x 64 cells are looked at. */
function hitGrid(o, p, tol) {
  const { cells } = gridInfo(o);
  const r = o.resolution;
  const span = (v, o0, n) => [Math.max(0, Math.floor((v - tol - o0) / r)), Math.min(n - 1, Math.floor((v + tol - o0) / r))];
  const [i0, i1] = span(p[0], o.origin[0], o.width);
  const [j0, j1] = span(p[1], o.origin[1], o.height);
  const di = Math.max(1, Math.ceil((i1 - i0 + 1) / 64));
  const dj = Math.max(1, Math.ceil((j1 - j0 + 1) / 64));
  for (let j = j0; j <= j1; j += dj) {
    for (let i = i0; i <= i1; i += di) if (cellBlocks(o, cells[j * o.width + i])) return true;
  }
  return false;
}

// ---- Scans and point sets ----

/** A scan's returns as world points; a ray without one (null, or outside [range_min, range_max)) gives none. */
export function scanReturns(o) {
  const out = [];
  for (const [k, a] of rayAngles(o).entries()) {
    const r = o.ranges[k];
    if (isReturn(o, r)) out.push([o.origin[0] + r * Math.cos(a), o.origin[1] + r * Math.sin(a)]);
  }
  return out;
}

/** Each ray's world angle, measured like heading (clockwise from north). */
export const rayAngles = (o) => o.ranges.map((_, k) => (o.heading ?? 0) + o.angle_min + k * o.angle_increment);

export const isReturn = (o, r) => typeof r === 'number' && Number.isFinite(r) && r >= (o.range_min ?? 0) && r < o.range_max;

/** Box of points, a loop rather than Math.min(...): a point set may hold 100,000. */
function boxOf(pts) {
  if (!pts.length) return null;
  const b = [Infinity, Infinity, -Infinity, -Infinity];
  for (const [x, y] of pts) {
    b[0] = Math.min(b[0], x);
    b[1] = Math.min(b[1], y);
    b[2] = Math.max(b[2], x);
    b[3] = Math.max(b[3], y);
  }
  return b;
}

const near = (pts, p, tol) => pts.some((q) => Math.hypot(q[0] - p[0], q[1] - p[1]) <= tol);

// ---- Any sensed obstacle ----

/** Axis-aligned box [minx, miny, maxx, maxy], or null for an empty point set. */
export function sensedBox(o) {
  if (o.type === 'occupancy_grid') return gridBox(o);
  if (o.type === 'scan') return boxOf([o.origin, ...scanReturns(o)]);
  return boxOf(o.points);
}

/** Does p (world) hit the obstacle within tol metres? A grid only where a cell blocks, so a
 * grid under the whole map still lets a drag on its free cells pan. */
export function hitSensed(o, p, tol) {
  if (o.type === 'occupancy_grid') return hitGrid(o, p, tol);
  if (o.type === 'scan') return near([o.origin, ...scanReturns(o)], p, tol);
  return near(o.points, p, tol);
}

const num = (v) => String(+Number(v).toFixed(3));

/** The obstacle in a few words. */
export function describeSensed(o) {
  if (o.type === 'occupancy_grid') {
    const g = gridInfo(o);
    const unknown = g.unknown ? `, ${g.unknown} unknown (${unknownBlocks(o) ? 'obstacle' : 'free'})` : '';
    return `${o.width} × ${o.height} cells of ${num(o.resolution)} m: ${g.occupied} occupied${unknown}`;
  }
  if (o.type === 'scan') return `${scanReturns(o).length} returns of ${o.ranges.length} rays, range ${num(o.range_max)} m`;
  return `${o.points.length} point${o.points.length === 1 ? '' : 's'}`;
}

/**
 * What is wrong with a sensed obstacle in words (the page must be able to draw it), or null.
 * The service checks the rest.
 */
export function sensedProblem(o) {
  const point = (p) => Array.isArray(p) && p.length === 2 && p.every(Number.isFinite);
  const count = (v) => Number.isInteger(v) && v > 0;
  if (o.type === 'occupancy_grid') {
    if (!point(o.origin)) return 'its origin is not an [x, y] point';
    if (!(o.resolution > 0)) return 'its resolution is not a positive number';
    if (!count(o.width) || !count(o.height)) return 'its width and height are not positive whole numbers';
    if (typeof o.data !== 'string' && !Array.isArray(o.data)) return 'its data is neither base64 text nor a list of numbers';
    let n;
    try {
      n = gridInfo(o).cells.length;
    } catch {
      return 'its data is not base64';
    }
    if (n !== o.width * o.height) return `its data holds ${n} cells, width × height is ${o.width * o.height}`;
    return null;
  }
  if (o.type === 'scan') {
    if (!point(o.origin)) return 'its origin is not an [x, y] point';
    if (![o.angle_min, o.angle_increment, o.range_max].every(Number.isFinite)) return 'it needs angle_min, angle_increment and range_max';
    if (!Array.isArray(o.ranges)) return 'its ranges are not a list';
    return null;
  }
  if (!Array.isArray(o.points) || !o.points.every(point)) return 'its points are not a list of [x, y] points';
  return null;
}

/** The obstacle as the page keeps it: a grid's cells as base64 (as the service writes them),
 * so a large grid is one string to copy and compare, not millions of numbers. */
export function storedObstacle(o) {
  if (o.type === 'occupancy_grid' && Array.isArray(o.data)) return { ...o, data: encodeBase64(o.data) };
  return o;
}
