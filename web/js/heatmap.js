// The "why" heat map: every candidate command of one planning step (/v1/plan with evaluation),
// its objective total J over turn rate (x axis) and forward speed (y axis), one lateral-speed
// slice at a time. Inadmissible candidates are grey; the chosen command is ringed.

import { DEG, fmt } from './geom.js';

const VIRIDIS = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
const key = (v) => Math.round(v * 1e6) / 1e6;

function ramp(u) {
  const x = Math.max(0, Math.min(1, u)) * (VIRIDIS.length - 1);
  const i = Math.min(VIRIDIS.length - 2, Math.floor(x));
  const k = x - i;
  const c = VIRIDIS[i].map((a, j) => Math.round(a + (VIRIDIS[i + 1][j] - a) * k));
  return `rgb(${c[0]},${c[1]},${c[2]})`;
}

export class HeatMap {
  constructor(els) {
    this.els = els; // { canvas, slider, sliceLabel, hover, legend }
    this.pad = { l: 44, r: 10, t: 10, b: 34 };
    this.data = null;
    els.slider.addEventListener('input', () => this.draw());
    els.canvas.addEventListener('pointermove', (ev) => this.hover(ev));
    els.canvas.addEventListener('pointerleave', () => { this.els.hover.textContent = ''; });
  }

  clear() {
    this.data = null;
    this.els.slider.disabled = true;
    this.els.sliceLabel.textContent = '';
    this.els.hover.textContent = '';
    this.draw();
  }

  show(reply) {
    const ev = (reply.evaluation || []).filter((c) => Array.isArray(c.command));
    const uniq = (k) => [...new Set(ev.map((c) => key(c.command[k])))].sort((a, b) => a - b);
    const vxs = uniq(0);
    const vys = uniq(1);
    const oms = uniq(2);
    const totals = ev.filter((c) => c.admissible && Number.isFinite(c.total)).map((c) => c.total);
    const cmd = reply.command || [0, 0, 0];
    this.data = {
      ev, vxs, vys, oms, cmd,
      lo: totals.length ? Math.min(...totals) : 0,
      hi: totals.length ? Math.max(...totals) : 1,
      cells: bestPerCommand(ev),
    };
    let best = 0;
    vys.forEach((v, i) => { if (Math.abs(v - cmd[1]) < Math.abs(vys[best] - cmd[1])) best = i; });
    const s = this.els.slider;
    s.min = '0';
    s.max = String(Math.max(0, vys.length - 1));
    s.step = '1';
    s.value = String(best);
    s.disabled = vys.length < 2;
    this.draw();
  }

  sliceVy() {
    const d = this.data;
    return d && d.vys.length ? d.vys[Number(this.els.slider.value) || 0] : 0;
  }

  geometry() {
    const c = this.els.canvas;
    const w = c.clientWidth;
    const h = c.clientHeight;
    const { l, r, t, b } = this.pad;
    const d = this.data;
    return { w, h, pw: w - l - r, ph: h - t - b, nx: d ? d.oms.length : 1, ny: d ? d.vxs.length : 1 };
  }

  draw() {
    const c = this.els.canvas;
    const dpr = window.devicePixelRatio || 1;
    const { w, h, pw, ph, nx, ny } = this.geometry();
    c.width = Math.round(w * dpr);
    c.height = Math.round(h * dpr);
    const ctx = c.getContext('2d');
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, w, h);
    ctx.font = '11px system-ui, sans-serif';
    const d = this.data;
    if (!d || !d.ev.length) {
      ctx.fillStyle = '#888';
      ctx.fillText(d ? 'The reply had no evaluation.' : 'Click a point of a flown trajectory.', 10, h / 2);
      this.els.legend.textContent = '';
      return;
    }
    const { l, t } = this.pad;
    const vy = this.sliceVy();
    this.els.sliceLabel.textContent = `vy = ${fmt(vy, 2)} m/s`;
    const cw = pw / nx;
    const ch = ph / ny;
    ctx.fillStyle = '#f3f4f6';
    ctx.fillRect(l, t, pw, ph);
    d.vxs.forEach((vx, j) => {
      d.oms.forEach((om, i) => {
        const cand = d.cells.get(`${vx}|${vy}|${om}`);
        if (!cand) return;
        const ok = cand.admissible && Number.isFinite(cand.total);
        ctx.fillStyle = ok ? ramp((cand.total - d.lo) / (d.hi - d.lo || 1)) : '#c4c7cc';
        const x0 = Math.round(l + i * cw);
        const y0 = Math.round(t + (ny - 1 - j) * ch);
        ctx.fillRect(x0, y0, Math.round(l + (i + 1) * cw) - x0, Math.round(t + (ny - j) * ch) - y0);
      });
    });
    // The chosen command.
    const [cvx, cvy, com] = d.cmd;
    const ci = nearestIndex(d.oms, com);
    const cj = nearestIndex(d.vxs, cvx);
    const inSlice = Math.abs(cvy - vy) < 1e-6 || nearestIndex(d.vys, cvy) === d.vys.indexOf(vy);
    if (inSlice) {
      const x = l + (ci + 0.5) * cw;
      const y = t + (ny - 1 - cj + 0.5) * ch;
      ctx.lineWidth = 2;
      ctx.strokeStyle = '#fff';
      ctx.beginPath();
      ctx.arc(x, y, Math.max(5, Math.min(cw, ch) * 0.8), 0, 2 * Math.PI);
      ctx.stroke();
      ctx.strokeStyle = '#e0115f';
      ctx.beginPath();
      ctx.arc(x, y, Math.max(7, Math.min(cw, ch) * 0.8) + 2, 0, 2 * Math.PI);
      ctx.stroke();
    }
    // Axes.
    ctx.fillStyle = '#333';
    ctx.textAlign = 'center';
    ctx.textBaseline = 'top';
    for (const i of ticks(nx)) ctx.fillText(fmt(d.oms[i] / DEG, 0), l + (i + 0.5) * cw, t + ph + 3);
    ctx.fillText('turn rate ω (°/s)', l + pw / 2, t + ph + 18);
    ctx.textAlign = 'right';
    ctx.textBaseline = 'middle';
    for (const j of ticks(ny)) ctx.fillText(fmt(d.vxs[j], 0), l - 4, t + (ny - 1 - j + 0.5) * ch);
    ctx.save();
    ctx.translate(10, t + ph / 2);
    ctx.rotate(-Math.PI / 2);
    ctx.textAlign = 'center';
    ctx.fillText('forward speed vx (m/s)', 0, 0);
    ctx.restore();
    this.els.legend.innerHTML = '';
    const bar = document.createElement('span');
    bar.className = 'ramp';
    bar.style.background = `linear-gradient(to right, ${[0, 0.25, 0.5, 0.75, 1].map(ramp).join(',')})`;
    const grey = document.createElement('span');
    grey.className = 'swatch';
    this.els.legend.append(`J ${fmt(d.lo, 2)} `, bar, ` ${fmt(d.hi, 2)}   `, grey, ' inadmissible',
      inSlice ? '' : `  (chosen command is in the vy = ${fmt(cvy, 2)} slice)`);
  }

  hover(ev) {
    const d = this.data;
    if (!d) return;
    const r = this.els.canvas.getBoundingClientRect();
    const { pw, ph, nx, ny } = this.geometry();
    const i = Math.floor(((ev.clientX - r.left - this.pad.l) / pw) * nx);
    const j = ny - 1 - Math.floor(((ev.clientY - r.top - this.pad.t) / ph) * ny);
    if (i < 0 || i >= nx || j < 0 || j >= ny) {
      this.els.hover.textContent = '';
      return;
    }
    const c = d.cells.get(`${d.vxs[j]}|${this.sliceVy()}|${d.oms[i]}`);
    if (!c) {
      this.els.hover.textContent = 'no candidate here';
      return;
    }
    this.els.hover.textContent = `vx ${fmt(c.command[0], 1)} m/s, vy ${fmt(c.command[1], 1)} m/s, ω ${fmt(c.command[2] / DEG, 1)} °/s: `
      + `J ${fmt(c.total, 3)} (${terms(c)})`
      + `${c.admissible ? '' : ', inadmissible'}`
      + `${c.deferred ? (c.command.every(x => x === 0) ? ', deferred: holding still at rest where nothing moves' : ', deferred: a side-step that would not arrive sooner') : ''}`;
  }
}

/**
 * One cell per command: a command is scored twice under the default objective (held for the horizon,
 * and straightening out after a hold, `straightened`), and the cell shows the better of the two,
 * admissible first.
 */
function bestPerCommand(ev) {
  const rank = (c) => (c.admissible && Number.isFinite(c.total) ? c.total : -Infinity);
  const cells = new Map();
  for (const c of ev) {
    const k = `${key(c.command[0])}|${key(c.command[1])}|${key(c.command[2])}`;
    const had = cells.get(k);
    if (!had || rank(c) > rank(had)) cells.set(k, c);
  }
  return cells;
}

/** "heading 0.91, velocity 0.40, ..." for every objective term of a candidate or score. */
export function terms(c) {
  return Object.keys(c).filter((k) => !['command', 'admissible', 'total'].includes(k) && typeof c[k] === 'number')
    .map((k) => `${k} ${fmt(c[k], 2)}`).join(', ');
}

function nearestIndex(arr, v) {
  let best = 0;
  arr.forEach((a, i) => { if (Math.abs(a - v) < Math.abs(arr[best] - v)) best = i; });
  return best;
}

function ticks(n) {
  const step = Math.max(1, Math.ceil(n / 7));
  const out = [];
  for (let i = 0; i < n; i += step) out.push(i);
  if (out[out.length - 1] !== n - 1) out.push(n - 1);
  return out;
}
