// Import and export of the map as the contract's request JSON (/v1/simulate for one vehicle,
// /v1/fleet for several): a file download and upload, the clipboard, and a text box to paste into.
// A request may hold sensed obstacles (an occupancy grid, a scan, points: sensed.js) besides
// drawn shapes: they are imported, drawn and written back as they came.

import { SENSED, SENSED_LABEL, sensedProblem } from './sensed.js';

export class JsonDialog {
  /** getRequest() -> { path, body }: the request and where it goes. */
  constructor(els, { getRequest, loadRequest }) {
    this.els = els; // { dialog, text, error, curl, endpoint, what, copy, download, upload, file, load, close }
    this.getRequest = () => getRequest().body;
    this.getPath = () => getRequest().path;
    this.loadRequest = loadRequest;
    els.copy.addEventListener('click', () => this.copy());
    els.download.addEventListener('click', () => this.download());
    els.upload.addEventListener('click', () => els.file.click());
    els.file.addEventListener('change', () => this.upload());
    els.load.addEventListener('click', () => this.loadText(els.text.value));
    els.close.addEventListener('click', () => els.dialog.close());
  }

  open() {
    this.els.text.value = JSON.stringify(this.getRequest(), null, 2);
    this.els.error.textContent = '';
    const path = this.getPath();
    this.els.endpoint.textContent = path;
    this.els.what.textContent = path === '/v1/fleet' ? 'every vehicle, each in its mode; a fleet takes no range sensor' : 'mode: the hybrid one when ticked';
    this.els.curl.textContent = `curl -s -X POST ${location.origin}${path} -H 'content-type: application/json' -d @hdwa-request.json`;
    this.els.dialog.showModal();
  }

  say(text, isError) {
    this.els.error.textContent = text;
    this.els.error.className = isError ? 'error' : 'ok';
  }

  async copy() {
    const text = JSON.stringify(this.getRequest(), null, 2);
    this.els.text.value = text;
    try {
      await navigator.clipboard.writeText(text);
      this.say('Copied to the clipboard.', false);
    } catch {
      this.els.text.select();
      this.say('The browser did not allow the clipboard: the text is selected, press Ctrl+C.', true);
    }
  }

  download() {
    const text = JSON.stringify(this.getRequest(), null, 2);
    this.els.text.value = text;
    saveFile('hdwa-request.json', text, 'application/json');
    this.say('Saved as hdwa-request.json.', false);
  }

  async upload() {
    const f = this.els.file.files[0];
    if (!f) return;
    const text = await f.text();
    this.els.text.value = text;
    this.els.file.value = '';
    this.loadText(text);
  }

  loadText(text) {
    let v;
    try {
      v = JSON.parse(text);
    } catch (e) {
      this.say(`That is not JSON: ${e.message}`, true);
      return;
    }
    const problem = this.loadRequest(v);
    if (problem) this.say(problem, true);
    else {
      this.say('Loaded.', false);
      this.els.dialog.close();
    }
  }
}

/** Hands `text` to the browser as a download named `name`. */
export function saveFile(name, text, type) {
  const url = URL.createObjectURL(new Blob([`${text}\n`], { type }));
  const a = document.createElement('a');
  a.href = url;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 5000);
}

/**
 * A request for the page from any of: a /v1/simulate request, a scenario file
 * ({ name, description, request }) or a /v1/plan request (state instead of start).
 * Returns { request } or { problem }.
 */
export function normaliseRequest(v) {
  if (!v || typeof v !== 'object' || Array.isArray(v)) return { problem: 'Expected a JSON object.' };
  const r = v.request && typeof v.request === 'object' ? v.request : v;
  const start = r.start || r.state;
  if (!r.world || !Array.isArray(r.world.obstacles)) return { problem: 'The request has no world.obstacles list.' };
  if (!start || !Array.isArray(start.position)) return { problem: 'The request has no start (position, heading, velocity).' };
  if (!r.goal || !Array.isArray(r.goal.position)) return { problem: 'The request has no goal (position, radius).' };
  const problem = obstaclesProblem(r.world.obstacles);
  if (problem) return { problem };
  return { request: { ...r, start } };
}

/** What is wrong with a list of obstacles, in words, or null. */
export function obstaclesProblem(obstacles) {
  for (const [i, o] of obstacles.entries()) {
    if (!['circle', 'rectangle', 'polygon', ...SENSED].includes(o && o.type)) return `Obstacle #${i + 1} has an unknown type.`;
    const problem = SENSED.includes(o.type) && sensedProblem(o);
    if (problem) return `Obstacle #${i + 1} (${SENSED_LABEL[o.type]}): ${problem}.`;
    if (o.type === 'polygon') {
      // The map draws what it loads: rings it cannot draw are refused here, the rest (a ring too
      // short, a hole outside its outline) by the service, which names the ring.
      if (!isRing(o.vertices)) return `Obstacle #${i + 1} (polygon): its vertices are a list of [x, y].`;
      if (o.holes !== undefined && !(Array.isArray(o.holes) && o.holes.every(isRing))) {
        return `Obstacle #${i + 1} (polygon): its holes are a list of rings, each a list of [x, y].`;
      }
    }
  }
  return null;
}

const isRing = (r) => Array.isArray(r) && r.every((p) => Array.isArray(p) && p.length === 2 && p.every((x) => typeof x === 'number'));

/**
 * A world without vehicles (a sensor's map to fly in): { world: { obstacles, bounds? } },
 * { obstacles, bounds? }, a list of obstacles or one obstacle. Returns { world } (bounds null
 * when it has none: the old ones may not hold the new map), { problem }, or null when v is not
 * a world alone (a request, say).
 */
export function worldOnly(v) {
  if (!v || typeof v !== 'object') return null;
  let w = null;
  if (Array.isArray(v)) w = { obstacles: v };
  else if (typeof v.type === 'string') w = { obstacles: [v] };
  else if (!['start', 'state', 'goal', 'vehicles', 'request'].some((k) => k in v)) w = Array.isArray(v.obstacles) ? v : v.world;
  if (!w || typeof w !== 'object' || !Array.isArray(w.obstacles)) return null;
  const problem = obstaclesProblem(w.obstacles);
  return problem ? { problem } : { world: { obstacles: w.obstacles, bounds: w.bounds || null } };
}
