// Small time charts of the flown body velocity: forward speed vx, lateral speed vy and turn
// rate omega (shown in deg/s), one line per flight in its colour, with the playback time as a cursor.

import { DEG, fmt } from './geom.js';
import { niceStep } from './view.js';

const SERIES = [
  { k: 0, title: 'forward speed vx', unit: 'm/s', f: 1 },
  { k: 1, title: 'lateral speed vy', unit: 'm/s', f: 1 },
  { k: 2, title: 'turn rate ω', unit: '°/s', f: 1 / DEG },
];

export class Charts {
  constructor(canvases, onPickTime) {
    this.canvases = canvases;
    canvases.forEach((c) => {
      c.addEventListener('pointerdown', (ev) => {
        if (!this.duration) return;
        const r = c.getBoundingClientRect();
        const x = ev.clientX - r.left;
        onPickTime(((x - this.pad.l) / (r.width - this.pad.l - this.pad.r)) * this.duration);
      });
    });
    this.pad = { l: 38, r: 8, t: 16, b: 16 };
    this.duration = 0;
  }

  /** flights: [{ colour, reply: { trajectory } }]; time: the playback time, s. */
  draw(flights, time) {
    const trs = flights.filter((f) => f.reply?.trajectory?.length).map((f) => [f.colour, f.reply.trajectory]);
    this.duration = Math.max(0, ...trs.map(([, tr]) => tr[tr.length - 1].t));
    SERIES.forEach((s, i) => this.drawOne(this.canvases[i], s, trs, time));
  }

  drawOne(canvas, s, trs, time) {
    const dpr = window.devicePixelRatio || 1;
    const w = canvas.clientWidth;
    const h = canvas.clientHeight;
    if (canvas.width !== Math.round(w * dpr) || canvas.height !== Math.round(h * dpr)) {
      canvas.width = Math.round(w * dpr);
      canvas.height = Math.round(h * dpr);
    }
    const ctx = canvas.getContext('2d');
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, w, h);
    const { l, r, t, b } = this.pad;
    ctx.font = '11px system-ui, sans-serif';
    ctx.fillStyle = '#333';
    ctx.textAlign = 'left';
    ctx.textBaseline = 'top';
    ctx.fillText(`${s.title} (${s.unit})`, l, 2);
    if (!trs.length) {
      ctx.fillStyle = '#999';
      ctx.fillText('Fly to see it', l, h / 2 - 6);
      return;
    }
    let lo = 0;
    let hi = 0;
    for (const [, tr] of trs) {
      for (const p of tr) {
        const v = p.velocity[s.k] * s.f;
        if (v < lo) lo = v;
        if (v > hi) hi = v;
      }
    }
    if (hi - lo < 1e-6) hi = lo + 1;
    const span = hi - lo;
    lo -= span * 0.05;
    hi += span * 0.05;
    const T = this.duration || 1;
    const X = (tt) => l + (tt / T) * (w - l - r);
    const Y = (v) => t + (1 - (v - lo) / (hi - lo)) * (h - t - b);
    // Axes and ticks.
    ctx.strokeStyle = '#dde2e7';
    ctx.fillStyle = '#777';
    ctx.textAlign = 'right';
    ctx.textBaseline = 'middle';
    const step = niceStep((hi - lo) / 3);
    ctx.beginPath();
    for (let v = Math.ceil(lo / step) * step; v <= hi; v += step) {
      ctx.moveTo(l, Math.round(Y(v)) + 0.5);
      ctx.lineTo(w - r, Math.round(Y(v)) + 0.5);
      ctx.fillText(fmt(v, step < 1 ? 1 : 0), l - 3, Y(v));
    }
    ctx.stroke();
    ctx.textAlign = 'center';
    ctx.textBaseline = 'top';
    const ts = niceStep(T / 5);
    for (let tt = 0; tt <= T; tt += ts) ctx.fillText(`${fmt(tt, ts < 1 ? 1 : 0)}`, X(tt), h - b + 2);
    for (const [colour, tr] of trs) {
      ctx.strokeStyle = colour;
      ctx.lineWidth = 1.5;
      ctx.beginPath();
      tr.forEach((p, i) => {
        const x = X(p.t);
        const y = Y(p.velocity[s.k] * s.f);
        if (i === 0) ctx.moveTo(x, y);
        else ctx.lineTo(x, y);
      });
      ctx.stroke();
    }
    ctx.strokeStyle = '#111';
    ctx.lineWidth = 1;
    ctx.beginPath();
    ctx.moveTo(X(time) + 0.5, t);
    ctx.lineTo(X(time) + 0.5, h - b);
    ctx.stroke();
  }
}
