// Drawing of the sensed obstacles (sensed.js) on the map. A grid is rasterised once, a pixel
// per cell, into an offscreen canvas and blitted scaled each frame: a 2000 x 2000 grid is one
// drawImage, not four million rectangles. Occupied cells wear the drawn obstacles' fill; unknown
// ones are hatched over a faint fill (over the full fill where the grid takes them as obstacles).
// A scan shows the sensor, its rays and a dot per return; a point set is dots.

import { cellBlocks, gridBox, gridInfo, isReturn, rayAngles, threshold, unknownBlocks } from './sensed.js';

const FILL = [70, 82, 96]; // render.js's obstacle fill, rgba(70, 82, 96, 0.75)
const OPAQUE = 191; // 0.75
const FAINT = 40;
export const SCAN_COLOUR = '#00838f';
export const POINT_COLOUR = '#2f3842';

/** highlight: null, or the colour of a selected or faulty obstacle's outline. */
export function drawSensed(ctx, cam, o, highlight) {
  if (o.type === 'occupancy_grid') drawGrid(ctx, cam, o, highlight);
  else if (o.type === 'scan') drawScan(ctx, cam, o, highlight);
  else drawPoints(ctx, cam, o, highlight);
}

// ---- Grids ----

// Rasters of recent grids, found by what they are drawn from (the store's copies of a grid
// are equal, not identical, objects), and remembered by each obstacle object for the next frame.
const rasters = [];
const byObstacle = new WeakMap();

function rasterOf(o) {
  const key = { data: o.data, width: o.width, height: o.height, threshold: threshold(o), unknown: unknownBlocks(o) };
  const same = (r) => r && Object.keys(key).every((k) => r.key[k] === key[k]);
  const found = [byObstacle.get(o), ...rasters].find(same);
  if (found) {
    byObstacle.set(o, found);
    return found;
  }
  const { cells, unknown } = gridInfo(o);
  const W = o.width; // cells along x (north): the image's rows, north row on top
  const H = o.height; // cells along y (east): the image's columns
  const image = new ImageData(H, W);
  const mask = unknown ? new ImageData(H, W) : null; // opaque where unknown: the hatch's stencil
  const px = image.data;
  for (let row = 0; row < W; row++) {
    const i = W - 1 - row;
    for (let j = 0; j < H; j++) {
      const v = cells[j * W + i];
      const blocks = cellBlocks(o, v);
      if (!blocks && v >= 0) continue;
      const q = (row * H + j) * 4;
      px[q] = FILL[0];
      px[q + 1] = FILL[1];
      px[q + 2] = FILL[2];
      px[q + 3] = blocks ? OPAQUE : FAINT;
      if (v < 0) mask.data[q + 3] = 255;
    }
  }
  const r = { key, image: canvasOf(image), mask: mask && canvasOf(mask) };
  rasters.unshift(r);
  rasters.length = Math.min(rasters.length, 3);
  byObstacle.set(o, r);
  return r;
}

function canvasOf(imageData) {
  const c = document.createElement('canvas');
  c.width = imageData.width;
  c.height = imageData.height;
  c.getContext('2d').putImageData(imageData, 0, 0);
  return c;
}

/**
 * The part of a w x h image drawn over screen box [a, c] (top-left, bottom-right) that is on the
 * canvas, widened to whole image pixels so cell edges stay where they are:
 * { sx, sy, sw, sh, dx, dy, dw, dh }, or null when none is. Zoomed far in, the whole grid would be
 * a drawImage far larger than the canvas.
 */
function onCanvas(cam, a, c, w, h) {
  const kx = w / (c[0] - a[0]);
  const ky = h / (c[1] - a[1]);
  const sx0 = Math.max(0, Math.floor(-a[0] * kx));
  const sy0 = Math.max(0, Math.floor(-a[1] * ky));
  const sx1 = Math.min(w, Math.ceil((cam.width - a[0]) * kx));
  const sy1 = Math.min(h, Math.ceil((cam.height - a[1]) * ky));
  if (sx1 <= sx0 || sy1 <= sy0) return null;
  return { sx: sx0, sy: sy0, sw: sx1 - sx0, sh: sy1 - sy0, dx: a[0] + sx0 / kx, dy: a[1] + sy0 / ky, dw: (sx1 - sx0) / kx, dh: (sy1 - sy0) / ky };
}

function drawGrid(ctx, cam, o, highlight) {
  const r = rasterOf(o);
  const [x0, y0, x1, y1] = gridBox(o);
  const a = cam.toScreen([x1, y0]); // the north-west corner: top-left on screen
  const c = cam.toScreen([x0, y1]);
  const v = onCanvas(cam, a, c, o.height, o.width);
  ctx.save();
  if (v) {
    ctx.imageSmoothingEnabled = false; // a cell is a square, not a blur
    ctx.drawImage(r.image, v.sx, v.sy, v.sw, v.sh, v.dx, v.dy, v.dw, v.dh);
    if (r.mask) hatch(ctx, r.mask, v, unknownBlocks(o));
  }
  // The grid's extent: where its free cells are free because the sensor said so.
  ctx.lineWidth = highlight ? 2.5 : 1;
  ctx.strokeStyle = highlight || 'rgba(47, 56, 66, 0.45)';
  if (!highlight) ctx.setLineDash([2, 3]);
  ctx.strokeRect(a[0], a[1], c[0] - a[0], c[1] - a[1]);
  ctx.restore();
}

let scratch = null;

/** Diagonal hatching over the mask's opaque pixels, in screen space (v: onCanvas's boxes). */
function hatch(ctx, mask, v, onObstacle) {
  const dpr = window.devicePixelRatio || 1;
  scratch = scratch || document.createElement('canvas');
  scratch.width = Math.max(1, Math.ceil(v.dw * dpr));
  scratch.height = Math.max(1, Math.ceil(v.dh * dpr));
  const s = scratch.getContext('2d');
  s.setTransform(dpr, 0, 0, dpr, 0, 0);
  s.fillStyle = s.createPattern(hatchTile(onObstacle), 'repeat');
  s.fillRect(0, 0, v.dw, v.dh);
  s.globalCompositeOperation = 'destination-in';
  s.imageSmoothingEnabled = false;
  s.drawImage(mask, v.sx, v.sy, v.sw, v.sh, 0, 0, v.dw, v.dh);
  ctx.drawImage(scratch, v.dx, v.dy, v.dw, v.dh);
}

const tiles = {};

function hatchTile(onObstacle) {
  const k = onObstacle ? 'light' : 'dark';
  if (tiles[k]) return tiles[k];
  const t = document.createElement('canvas');
  t.width = 8;
  t.height = 8;
  const c = t.getContext('2d');
  c.strokeStyle = onObstacle ? 'rgba(255, 255, 255, 0.55)' : 'rgba(47, 56, 66, 0.5)';
  c.lineWidth = 1;
  c.beginPath();
  for (const d of [-8, 0, 8]) {
    c.moveTo(d, 8);
    c.lineTo(d + 8, 0);
  }
  c.stroke();
  tiles[k] = t;
  return t;
}

// ---- Scans and point sets ----

function drawScan(ctx, cam, o, highlight) {
  const colour = highlight || SCAN_COLOUR;
  const c = cam.toScreen(o.origin);
  const hits = [];
  const misses = [];
  rayAngles(o).forEach((a, k) => {
    const r = o.ranges[k];
    const hit = isReturn(o, r);
    const d = hit ? r : o.range_max;
    (hit ? hits : misses).push(cam.toScreen([o.origin[0] + d * Math.cos(a), o.origin[1] + d * Math.sin(a)]));
  });
  ctx.save();
  ctx.strokeStyle = colour;
  ctx.lineWidth = 1;
  // The sensor's view: a ray to each return, and fainter ones to range_max where it saw nothing.
  for (const [ends, alpha] of [[misses, 0.08], [hits, 0.3]]) {
    ctx.globalAlpha = alpha;
    ctx.beginPath();
    for (const e of ends) {
      ctx.moveTo(c[0], c[1]);
      ctx.lineTo(e[0], e[1]);
    }
    ctx.stroke();
  }
  ctx.globalAlpha = 1;
  ctx.fillStyle = colour;
  ctx.beginPath();
  const dot = highlight ? 3.5 : 2.5;
  for (const e of hits) {
    ctx.moveTo(e[0] + dot, e[1]);
    ctx.arc(e[0], e[1], dot, 0, 2 * Math.PI);
  }
  ctx.fill();
  // The sensor: a ring with a tick along its heading.
  const h = o.heading ?? 0;
  ctx.lineWidth = 1.5;
  ctx.beginPath();
  ctx.arc(c[0], c[1], 4, 0, 2 * Math.PI);
  ctx.moveTo(c[0] + 4 * Math.sin(h), c[1] - 4 * Math.cos(h));
  ctx.lineTo(c[0] + 10 * Math.sin(h), c[1] - 10 * Math.cos(h));
  ctx.stroke();
  ctx.restore();
}

function drawPoints(ctx, cam, o, highlight) {
  const half = highlight ? 2.5 : 1.5;
  ctx.save();
  ctx.fillStyle = highlight || POINT_COLOUR;
  ctx.beginPath();
  for (const p of o.points) {
    const s = cam.toScreen(p);
    ctx.rect(s[0] - half, s[1] - half, 2 * half, 2 * half);
  }
  ctx.fill();
  ctx.restore();
}
