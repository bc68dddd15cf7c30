// Flight playback: the time scrubber, play / pause and the speed-up, and the state of a
// trajectory at any time (interpolated between its steps).

import { fmt, wrapAngle } from './geom.js';

/** Index of the last trajectory step at or before time t. */
export function stepIndexAt(tr, t) {
  let lo = 0;
  let hi = tr.length - 1;
  if (t >= tr[hi].t) return hi;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (tr[mid].t <= t) lo = mid;
    else hi = mid - 1;
  }
  return lo;
}

/** { position, heading, velocity } of a trajectory at time t. */
export function stateAt(tr, t) {
  const i = stepIndexAt(tr, t);
  const a = tr[i];
  const b = tr[i + 1];
  if (!b || b.t <= a.t || t <= a.t) return a;
  const k = Math.min(1, (t - a.t) / (b.t - a.t));
  const lerp = (u, v) => u + (v - u) * k;
  return {
    t,
    position: [lerp(a.position[0], b.position[0]), lerp(a.position[1], b.position[1])],
    heading: a.heading + wrapAngle(b.heading - a.heading) * k,
    velocity: a.velocity.map((v, j) => lerp(v, b.velocity[j])),
  };
}

export class Playback {
  constructor(els, onTime) {
    this.els = els; // { play, range, label, speed }
    this.onTime = onTime;
    this.duration = 0;
    this.time = 0;
    this.playing = false;
    this.last = 0;
    els.play.addEventListener('click', () => (this.playing ? this.pause() : this.play()));
    els.range.addEventListener('input', () => {
      this.pause();
      this.set(Number(els.range.value));
    });
    this.setDuration(0);
  }

  setDuration(d) {
    this.duration = d;
    this.els.range.max = String(d || 0);
    this.els.range.step = 'any';
    this.els.range.disabled = !(d > 0);
    this.els.play.disabled = !(d > 0);
    if (this.time > d) this.set(d);
    this.showLabel();
  }

  set(t) {
    this.time = Math.max(0, Math.min(this.duration, t));
    this.els.range.value = String(this.time);
    this.showLabel();
    this.onTime(this.time);
  }

  showLabel() {
    this.els.label.textContent = `${fmt(this.time, 1)} / ${fmt(this.duration, 1)} s`;
  }

  play() {
    if (!(this.duration > 0)) return;
    if (this.time >= this.duration) this.set(0);
    this.playing = true;
    this.els.play.textContent = '❚❚ Pause';
    this.els.play.setAttribute('aria-pressed', 'true');
    this.last = performance.now();
    const tick = (now) => {
      if (!this.playing) return;
      const dt = (now - this.last) / 1000;
      this.last = now;
      this.set(this.time + dt * Number(this.els.speed.value || 1));
      if (this.time >= this.duration) this.pause();
      else requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  }

  pause() {
    this.playing = false;
    this.els.play.textContent = '▶ Play';
    this.els.play.setAttribute('aria-pressed', 'false');
  }
}
