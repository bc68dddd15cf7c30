// The map camera: north up, east right. Screen-right is +y (east), screen-up is +x (north).
// Screen coordinates are CSS pixels from the canvas' top-left corner.

export class Camera {
  constructor() {
    this.cx = 0; // world x (north) at the canvas centre
    this.cy = 0; // world y (east) at the canvas centre
    this.scale = 2; // pixels per metre
    this.width = 800;
    this.height = 600;
  }

  toScreen(p) {
    return [this.width / 2 + (p[1] - this.cy) * this.scale, this.height / 2 - (p[0] - this.cx) * this.scale];
  }

  toWorld(s) {
    return [this.cx - (s[1] - this.height / 2) / this.scale, this.cy + (s[0] - this.width / 2) / this.scale];
  }

  /** Move the view by a drag of (dx, dy) screen pixels. */
  panBy(dx, dy) {
    this.cx += dy / this.scale;
    this.cy -= dx / this.scale;
  }

  /** Zoom by factor keeping the world point under screen point s fixed. */
  zoomAt(s, factor) {
    const before = this.toWorld(s);
    this.scale = Math.min(400, Math.max(0.05, this.scale * factor));
    const after = this.toWorld(s);
    this.cx += before[0] - after[0];
    this.cy += before[1] - after[1];
  }

  /** Show the world box [minx, miny, maxx, maxy] with a margin in pixels. */
  fit(box, margin = 40) {
    const [minx, miny, maxx, maxy] = box;
    const w = Math.max(1, maxy - miny);
    const h = Math.max(1, maxx - minx);
    this.scale = Math.max(0.05, Math.min((this.width - 2 * margin) / w, (this.height - 2 * margin) / h));
    this.cx = (minx + maxx) / 2;
    this.cy = (miny + maxy) / 2;
  }
}

/** The nice step (1, 2 or 5 times a power of ten) of at least `min` metres. */
export function niceStep(min) {
  const p = 10 ** Math.floor(Math.log10(min));
  for (const m of [1, 2, 5, 10]) if (m * p >= min) return m * p;
  return 10 * p;
}

const label = (v) => (Math.abs(v) < 1e-9 ? '0' : String(+v.toFixed(6)));

/** Metre grid with labelled major lines, a scale bar and a north arrow. */
export function drawGrid(ctx, cam) {
  const step = niceStep(30 / cam.scale);
  const major = step * 5;
  const tl = cam.toWorld([0, 0]);
  const br = cam.toWorld([cam.width, cam.height]);
  const [xmin, xmax] = [br[0], tl[0]];
  const [ymin, ymax] = [tl[1], br[1]];
  ctx.save();
  ctx.lineWidth = 1;
  for (const [s, colour] of [[step, '#eef1f4'], [major, '#d5dbe1']]) {
    ctx.strokeStyle = colour;
    ctx.beginPath();
    for (let y = Math.ceil(ymin / s) * s; y <= ymax; y += s) {
      const sx = Math.round(cam.toScreen([0, y])[0]) + 0.5;
      ctx.moveTo(sx, 0);
      ctx.lineTo(sx, cam.height);
    }
    for (let x = Math.ceil(xmin / s) * s; x <= xmax; x += s) {
      const sy = Math.round(cam.toScreen([x, 0])[1]) + 0.5;
      ctx.moveTo(0, sy);
      ctx.lineTo(cam.width, sy);
    }
    ctx.stroke();
  }
  // Axes through the origin.
  ctx.strokeStyle = '#b7c0c9';
  ctx.beginPath();
  const o = cam.toScreen([0, 0]);
  ctx.moveTo(Math.round(o[0]) + 0.5, 0);
  ctx.lineTo(Math.round(o[0]) + 0.5, cam.height);
  ctx.moveTo(0, Math.round(o[1]) + 0.5);
  ctx.lineTo(cam.width, Math.round(o[1]) + 0.5);
  ctx.stroke();

  ctx.fillStyle = '#7a8591';
  ctx.font = '11px system-ui, sans-serif';
  ctx.textBaseline = 'top';
  ctx.textAlign = 'center';
  for (let y = Math.ceil(ymin / major) * major; y <= ymax; y += major) {
    ctx.fillText(`y ${label(y)}`, cam.toScreen([0, y])[0], cam.height - 14);
  }
  ctx.textAlign = 'left';
  ctx.textBaseline = 'middle';
  for (let x = Math.ceil(xmin / major) * major; x <= xmax; x += major) {
    const sy = cam.toScreen([x, 0])[1];
    if (sy > 10 && sy < cam.height - 24) ctx.fillText(`x ${label(x)}`, 4, sy);
  }
  ctx.restore();
  drawScaleBar(ctx, cam);
  drawNorth(ctx, cam);
}

function drawScaleBar(ctx, cam) {
  const metres = niceStep(100 / cam.scale);
  const px = metres * cam.scale;
  const x0 = 48;
  const y0 = cam.height - 30;
  ctx.save();
  ctx.fillStyle = 'rgba(255,255,255,0.85)';
  ctx.fillRect(x0 - 6, y0 - 16, px + 12, 24);
  ctx.strokeStyle = '#222';
  ctx.lineWidth = 2;
  ctx.beginPath();
  ctx.moveTo(x0, y0 - 4);
  ctx.lineTo(x0, y0);
  ctx.lineTo(x0 + px, y0);
  ctx.lineTo(x0 + px, y0 - 4);
  ctx.stroke();
  ctx.fillStyle = '#222';
  ctx.font = '11px system-ui, sans-serif';
  ctx.textAlign = 'center';
  ctx.textBaseline = 'bottom';
  ctx.fillText(`${label(metres)} m`, x0 + px / 2, y0 - 3);
  ctx.restore();
}

function drawNorth(ctx, cam) {
  const x = cam.width - 24;
  const y = 40;
  ctx.save();
  ctx.fillStyle = '#333';
  ctx.beginPath();
  ctx.moveTo(x, y - 14);
  ctx.lineTo(x + 6, y + 4);
  ctx.lineTo(x, y);
  ctx.lineTo(x - 6, y + 4);
  ctx.closePath();
  ctx.fill();
  ctx.font = 'bold 11px system-ui, sans-serif';
  ctx.textAlign = 'center';
  ctx.fillText('N', x, y + 16);
  ctx.restore();
}
