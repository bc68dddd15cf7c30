// Drawing of what a flight's range sensor had seen (seen.js) at the playback time: the sensor's
// field of view from where the vehicle is then, as a faint wedge out to its range with a few of
// its rays, and a dot for each return seen by then. A flight with thousands of returns is one
// path of squares, found by a binary search on their times, not a walk over all of them.

import { seenCount, seenOf, sensorOf } from './seen.js';
import { stateAt } from './playback.js';

// Distinct from every obstacle's (grey fill, teal scan, dark points) and from the modes' and
// vehicles' colours, so a person tells "seen" from "there".
export const SEEN_COLOUR = '#d500f9';
const MOST_RAYS = 60; // a 270-ray lidar drawn ray by ray is a solid fan: every k-th ray instead

/** The wedge of every sensed flight, under the returns (so their colour stays their own). */
export function drawSensorViews(ctx, cam, state) {
  for (const f of state.flights) {
    const sensor = sensorOf(f);
    const tr = f.reply?.trajectory;
    if (!sensor || !tr?.length) continue;
    const st = stateAt(tr, state.time);
    drawWedge(ctx, cam, st.position, st.heading, sensor, f.colour);
  }
}

/** The returns every sensed flight had seen by the playback time. */
export function drawSeen(ctx, cam, state) {
  ctx.save();
  ctx.fillStyle = SEEN_COLOUR;
  ctx.globalAlpha = state.stale ? 0.35 : 1;
  ctx.beginPath();
  const half = 1.5;
  // cam.toScreen, inlined: no array per point.
  const ox = cam.width / 2 - cam.cy * cam.scale;
  const oy = cam.height / 2 + cam.cx * cam.scale;
  for (const f of state.flights) {
    if (!f.reply?.seen) continue;
    const p = seenOf(f.reply.seen);
    const k = seenCount(f, state.time);
    for (let i = 0; i < k; i++) ctx.rect(ox + p.y[i] * cam.scale - half, oy - p.x[i] * cam.scale - half, 2 * half, 2 * half);
  }
  ctx.fill();
  ctx.restore();
}

/** The field of view: fov centred on the heading, out to range; heading clockwise from north. */
function drawWedge(ctx, cam, position, heading, { fov, range, rays }, colour) {
  const c = cam.toScreen(position);
  const R = range * cam.scale;
  // A world angle a points at screen angle a - 90° (north is up; both turn clockwise on screen).
  const from = heading - fov / 2 - Math.PI / 2;
  ctx.save();
  ctx.fillStyle = colour;
  ctx.strokeStyle = colour;
  ctx.globalAlpha = 0.07;
  ctx.beginPath();
  ctx.moveTo(c[0], c[1]);
  ctx.arc(c[0], c[1], R, from, from + fov);
  ctx.closePath();
  ctx.fill();
  // The rays as the service casts them: ray k at heading - fov/2 + fov (k + 1/2) / rays.
  const every = Math.max(1, Math.ceil(rays / MOST_RAYS));
  ctx.globalAlpha = 0.12;
  ctx.lineWidth = 1;
  ctx.beginPath();
  for (let k = 0; k < rays; k += every) {
    const a = from + (fov * (k + 0.5)) / rays;
    ctx.moveTo(c[0], c[1]);
    ctx.lineTo(c[0] + R * Math.cos(a), c[1] + R * Math.sin(a));
  }
  ctx.stroke();
  ctx.globalAlpha = 0.35;
  ctx.beginPath();
  ctx.arc(c[0], c[1], R, from, from + fov);
  ctx.stroke();
  ctx.restore();
}
