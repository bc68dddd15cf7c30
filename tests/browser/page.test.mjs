// The web page, driven as a person would in Debian's chromium, against the real `hdwa serve`.
// Run: node --test tests/browser/   (HDWA_BIN overrides the binary, default target/debug/hdwa)
// The binary embeds web/ when it is built: one built before a page edit serves the old page, and
// the run stops at the start saying so. HDWA_WEB_DIR=web serves the page's own files from that
// folder instead (the service's /v1/ routes still from the binary), to try a page edit before a
// rebuild.

import { after, before, describe, it } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const BIN = path.resolve(ROOT, process.env.HDWA_BIN || 'target/debug/hdwa');
const SHOTS = path.join(ROOT, 'artifacts', 'screenshots');
const FLY_TIMEOUT = 240_000;
const WEB_DIR = process.env.HDWA_WEB_DIR ? path.resolve(ROOT, process.env.HDWA_WEB_DIR) : null;
const PAGE_TYPES = { '.html': 'text/html; charset=utf-8', '.js': 'text/javascript; charset=utf-8', '.css': 'text/css; charset=utf-8' };

let server;
let serverLog = '';
let base;
let browser;
let page;
const consoleErrors = [];
// Chromium logs every 4xx reply as a console error ("Failed to load resource"). Only the step
// that provokes an error on purpose may see those, and only from the service's own API.
let expectHttpError = false;
const expectedHttpErrors = [];
const external = [];

function startServer() {
  return new Promise((resolve, reject) => {
    if (!fs.existsSync(BIN)) {
      reject(new Error(`no server binary at ${BIN}: run cargo build first (or set HDWA_BIN)`));
      return;
    }
    server = spawn(BIN, ['serve', '--http', '127.0.0.1:0', '--no-zenoh'], { stdio: ['ignore', 'pipe', 'pipe'] });
    const timer = setTimeout(() => reject(new Error(`the server did not say "listening on" within 60 s:\n${serverLog}`)), 60_000);
    let buf = '';
    server.stdout.on('data', (d) => {
      buf += d;
      serverLog += d;
      const m = /listening on (http:\/\/[^\s]+)/.exec(buf);
      if (m) {
        clearTimeout(timer);
        resolve(m[1].replace(/\/$/, ''));
      }
    });
    server.stderr.on('data', (d) => { serverLog += d; });
    server.on('exit', (code, sig) => {
      clearTimeout(timer);
      reject(new Error(`the server exited (${code ?? sig}) before it was ready:\n${serverLog}`));
    });
  });
}

/** The page's own files under web/ (index.html, style.css, js/*.js), relative to it. */
function pageFiles() {
  const web = path.join(ROOT, 'web');
  const out = [];
  const walk = (dir) => {
    for (const e of fs.readdirSync(dir, { withFileTypes: true })) {
      const p = path.join(dir, e.name);
      if (e.isDirectory()) walk(p);
      else if (PAGE_TYPES[path.extname(e.name)]) out.push(path.relative(web, p).split(path.sep).join('/'));
    }
  };
  walk(web);
  return out;
}

/** Stops the run when the binary serves a page other than web/'s: its tests would test that one. */
async function checkServedPage() {
  const stale = [];
  for (const f of pageFiles()) {
    const res = await fetch(`${base}/${f}`);
    const served = res.ok ? await res.text() : null;
    if (served !== fs.readFileSync(path.join(ROOT, 'web', f), 'utf8')) stale.push(f);
  }
  if (stale.length) {
    throw new Error(`${BIN} serves a page other than web/ (${stale.join(', ')}): it was built before the page changed. `
      + 'Rebuild it (cargo build --bin hdwa), or set HDWA_WEB_DIR=web to serve the page from the work tree.');
  }
}

/** A page file from WEB_DIR, for the route below. */
function fromWebDir(route, url) {
  const rel = decodeURIComponent(url.pathname).replace(/^\/+/, '') || 'index.html';
  const file = path.resolve(WEB_DIR, rel);
  if (!file.startsWith(WEB_DIR + path.sep) || !fs.existsSync(file)) return route.fulfill({ status: 404, body: `no ${rel} in ${WEB_DIR}` });
  return route.fulfill({ status: 200, contentType: PAGE_TYPES[path.extname(file)] || 'application/octet-stream', body: fs.readFileSync(file) });
}

/** Every request of a test's page: the page's files from WEB_DIR when set, nothing off the machine. */
function pageRoute(route) {
  const url = new URL(route.request().url());
  const local = ['127.0.0.1', 'localhost', '[::1]'].includes(url.hostname) || ['data:', 'blob:'].includes(url.protocol);
  if (local && WEB_DIR && url.origin === base && !url.pathname.startsWith('/v1/')) return fromWebDir(route, url);
  if (local) return route.continue();
  external.push(url.href);
  return route.abort();
}

const shot = (name, p = page) => p.screenshot({ path: path.join(SHOTS, `${name}.png`) });

/** Client (page) coordinates of a world point [x north, y east] on the map canvas: the page's
 * one test hook, because where the map puts a point is the camera's business (a person sees it). */
const toClient = (p) => page.evaluate((q) => window.hdwa.toClient(q), p);

/** The map as a person can read it: the request JSON of the Import / export dialog. */
async function exported() {
  await page.click('#btn-json');
  const text = await page.inputValue('#json-text');
  await page.click('#btn-close');
  return JSON.parse(text);
}

/** The selection panel: its title and its numbers by field name. */
const selection = () => page.$eval('#selection-body', (el) => ({
  title: el.querySelector('h3')?.textContent ?? '',
  note: el.querySelector('p.muted')?.textContent ?? '',
  values: Object.fromEntries([...el.querySelectorAll('input')].map((i) => [i.dataset.sel, Number(i.value)])),
}));

/** Resolves after the page's next two animation frames: any redraw already asked for has run. The
 * page draws the map in an animation frame, so a canvas read right after a change may still see the
 * frame before it (a CI run read a moving circle where the playback had been before a scrub); the
 * canvas readers below wait for it. */
const nextFrame = () => page.evaluate(() => new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done))));

/** How many pixels of the map canvas are within `tol` (per channel) of colour `hex`. */
const pixelsOf = async (hex, tol = 8) => {
  await nextFrame();
  return page.evaluate(([h, t]) => {
    const want = [1, 3, 5].map((k) => parseInt(h.slice(k, k + 2), 16));
    const c = document.querySelector('#map');
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (Math.abs(d[i] - want[0]) <= t && Math.abs(d[i + 1] - want[1]) <= t && Math.abs(d[i + 2] - want[2]) <= t) n += 1;
    }
    return n;
  }, [hex, tol]);
};

/** The brightness (r + g + b) of the map canvas at client point p. */
const pixel = async (p) => {
  await nextFrame();
  return page.evaluate(([x, y]) => {
    const canvas = document.querySelector('#map');
    const r = canvas.getBoundingClientRect();
    const k = canvas.width / r.width;
    const d = canvas.getContext('2d').getImageData(Math.round((x - r.left) * k), Math.round((y - r.top) * k), 1, 1).data;
    return d[0] + d[1] + d[2];
  }, p);
};

/** The playback time the page shows, s ("12.3 / 40.0 s"). */
const shownTime = async () => Number((await page.textContent('#time-label')).split('/')[0]);

async function pause() {
  if (await page.$eval('#btn-play', (b) => b.getAttribute('aria-pressed') === 'true')) await page.click('#btn-play');
}

/** Scrub the playback to t, as dragging the slider does. */
const scrub = (t) => page.$eval('#time-range', (r, v) => { r.value = String(v); r.dispatchEvent(new Event('input')); }, t);

async function drag(from, to, steps = 10) {
  await page.mouse.move(from[0], from[1]);
  await page.mouse.down();
  await page.mouse.move(to[0], to[1], { steps });
  await page.mouse.up();
}

async function clickAt(p) {
  await page.mouse.move(p[0], p[1]);
  await page.mouse.down();
  await page.mouse.up();
}

/** The colour [r, g, b] of the map canvas at client point p. */
const rgbAt = async (p) => {
  await nextFrame();
  return page.evaluate(([x, y]) => {
    const canvas = document.querySelector('#map');
    const r = canvas.getBoundingClientRect();
    const k = canvas.width / r.width;
    return [...canvas.getContext('2d').getImageData(Math.round((x - r.left) * k), Math.round((y - r.top) * k), 1, 1).data.slice(0, 3)];
  }, p);
};

/** The mean brightness (r + g + b) of the map canvas over a square of 2 half + 1 CSS pixels at client point p. */
const meanBrightness = async (p, half) => {
  await nextFrame();
  return page.evaluate(([x, y, h]) => {
    const canvas = document.querySelector('#map');
    const r = canvas.getBoundingClientRect();
    const k = canvas.width / r.width;
    const n = Math.round((2 * h + 1) * k);
    const d = canvas.getContext('2d').getImageData(Math.round((x - h - r.left) * k), Math.round((y - h - r.top) * k), n, n).data;
    let sum = 0;
    for (let i = 0; i < d.length; i += 4) sum += d[i] + d[i + 1] + d[i + 2];
    return sum / (d.length / 4);
  }, [p[0], p[1], half]);
};

/** Load a request or world through the Import / export dialog's upload, as a person picks a file. */
async function upload(name, value) {
  await page.click('#btn-json');
  const [chooser] = await Promise.all([page.waitForEvent('filechooser'), page.click('#btn-upload')]);
  await chooser.setFiles({ name, mimeType: 'application/json', buffer: Buffer.from(JSON.stringify(value)) });
  await page.waitForFunction(() => document.querySelector('#json-msg').textContent.length > 0, null, { timeout: 60_000 });
  assert.equal(await page.textContent('#json-msg'), 'Loaded.');
  assert.equal(await page.$eval('#json-dialog', (d) => d.open), false, 'the dialog stayed open');
}

/** Wait until every row of the results table has an outcome. */
const flown = (n) => page.waitForFunction((k) => {
  const cells = [...document.querySelectorAll('td[data-field="outcome"]')];
  return cells.length === k && cells.every((c) => !/flying/.test(c.textContent));
}, n, { timeout: FLY_TIMEOUT, polling: 250 });

/** Wait until the hybrid row of the results table has an outcome. */
const hybridFlown = (timeout = 30_000) => page.waitForFunction(() => {
  const c = document.querySelector('td[data-mode="hybrid"][data-field="outcome"]');
  return c && !/flying/.test(c.textContent);
}, null, { timeout, polling: 250 });

const base64 = (cells) => Buffer.from(cells.buffer, cells.byteOffset, cells.byteLength).toString('base64');

/**
 * A sensed world: an occupancy grid (1 m cells from [40, -60], 40 along x by 120 along y) with a
 * wall at x 60..62 m broken by a 12 m gap at y -6..6 m, a strip at x 50..51 m below the occupied
 * threshold and a block of unknown cells; a scan from [40, 0] looking north that sees the wall on
 * both sides of the gap and nothing through it (its outer rays reach range_max: no return); and
 * three points. The map's bounds are the grid's sides.
 */
function sensedWorld() {
  const W = 40;
  const H = 120;
  const cells = new Int8Array(W * H);
  for (let j = 0; j < H; j++) {
    cells[j * W + 10] = 50;
    if (Math.abs(-60 + j + 0.5) > 6) {
      cells[j * W + 20] = 100;
      cells[j * W + 21] = 100;
    }
  }
  for (let i = 30; i < 36; i++) for (let j = 0; j < 10; j++) cells[j * W + i] = -1;
  const grid = {
    type: 'occupancy_grid', origin: [40, -60], resolution: 1, width: W, height: H, data: base64(cells), occupied_threshold: 65, unknown: 'free',
  };
  const ranges = [];
  for (let k = 0; k < 37; k++) {
    const a = -0.9 + k * 0.05;
    ranges.push(Math.abs(20 * Math.tan(a)) < 6 ? null : Math.min(Number((20 / Math.cos(a)).toFixed(3)), 30));
  }
  const scan = { type: 'scan', origin: [40, 0], heading: 0, angle_min: -0.9, angle_increment: 0.05, ranges, range_min: 0, range_max: 30 };
  const points = { type: 'points', points: [[100, 30], [100.5, 30], [101, 30]] };
  // The bounds meet the grid's sides: the gap is the only way north.
  return { grid, scan, points, cells, world: { obstacles: [grid, scan, points], bounds: { min: [-20, -60], max: [150, 60] } } };
}

/** Where a trajectory's steps are on the page: client pixels [x, y], and t. */
const onScreen = async (trajectory) => {
  const xy = await page.evaluate((ps) => ps.map((p) => window.hdwa.toClient(p)), trajectory.map((p) => p.position));
  return trajectory.map((p, k) => ({ t: p.t, xy: xy[k] }));
};

/** Where a flight is at time t (between two steps, on the line between them; after its end, at its end). */
function screenAt(steps, t) {
  if (t >= steps[steps.length - 1].t) return steps[steps.length - 1].xy;
  let k = 1;
  while (k < steps.length - 1 && steps[k].t < t) k += 1;
  const [a, b] = [steps[k - 1], steps[k]];
  const u = b.t > a.t ? Math.min(1, Math.max(0, (t - a.t) / (b.t - a.t))) : 0;
  return [0, 1].map((i) => a.xy[i] + u * (b.xy[i] - a.xy[i]));
}

/** The largest distance, in pixels, between two flights at the same time. */
function apartAtEqualTimes(a, b) {
  let most = 0;
  for (const t of [...a, ...b].map((p) => p.t)) {
    const [p, q] = [screenAt(a, t), screenAt(b, t)];
    most = Math.max(most, Math.hypot(p[0] - q[0], p[1] - q[1]));
  }
  return most;
}

/** The largest distance, in pixels, from a step of one drawn line to the other line (either way). */
function apartAsDrawn(a, b) {
  const toLine = (p, line) => {
    let d = Infinity;
    for (let k = 1; k < line.length; k++) {
      const [u, v] = [line[k - 1].xy, line[k].xy];
      const [dx, dy] = [v[0] - u[0], v[1] - u[1]];
      const L = dx * dx + dy * dy;
      const s = L ? Math.min(1, Math.max(0, ((p[0] - u[0]) * dx + (p[1] - u[1]) * dy) / L)) : 0;
      d = Math.min(d, Math.hypot(p[0] - u[0] - s * dx, p[1] - u[1] - s * dy));
    }
    return d;
  };
  const one = (x, y) => Math.max(...x.map((p) => toLine(p.xy, y)));
  return Math.max(one(a, b), one(b, a));
}

/** The origin of the GeoJSON test's map (Zurich, the service's pymap3d reference point). */
const GEO_ORIGIN = { lat: 47.397742, lon: 8.545594 };

/**
 * [longitude, latitude] of a local point [x north, y east] (m) about GEO_ORIGIN, by the WGS84 radii
 * of curvature there: first order, good to a centimetre over a few hundred metres, and apart from
 * the page's exact conversion (web/js/geo.js), which it checks.
 */
function lonLatNear([x, y]) {
  const e2 = (1 / 298.257223563) * (2 - 1 / 298.257223563);
  const phi = (GEO_ORIGIN.lat * Math.PI) / 180;
  const w = 1 - e2 * Math.sin(phi) ** 2;
  const M = (6378137 * (1 - e2)) / w ** 1.5;
  const N = 6378137 / Math.sqrt(w);
  return [GEO_ORIGIN.lon + ((y / (N * Math.cos(phi))) * 180) / Math.PI, GEO_ORIGIN.lat + ((x / M) * 180) / Math.PI];
}

/** Twice the signed area of a ring of [lon, lat] (or any [east, north]): positive counterclockwise. */
const turning = (r) => r.reduce((sum, p, i) => sum + p[0] * r[(i + 1) % r.length][1] - r[(i + 1) % r.length][0] * p[1], 0);

/** A ring of local points as a closed GeoJSON ring of [lon, lat], turned as RFC 7946 has it
 * (an outline counterclockwise, a hole clockwise). */
function geoRing(local, outline) {
  let r = local.map(lonLatNear);
  if (outline ? turning(r) < 0 : turning(r) > 0) r = [r[0], ...r.slice(1).reverse()];
  return [...r, [...r[0]]];
}

/** Is p inside the ring (a list of [a, b], not closed or closed)? */
function inside(p, ring) {
  let yes = false;
  for (let i = 0, j = ring.length - 1; i < ring.length; j = i++) {
    const [a, b] = [ring[i], ring[j]];
    if ((a[1] > p[1]) !== (b[1] > p[1]) && p[0] < ((b[0] - a[0]) * (p[1] - a[1])) / (b[1] - a[1]) + a[0]) yes = !yes;
  }
  return yes;
}

const MODE_COLOR = { holonomic: '#1f6fd1', nonholonomic: '#e07b00', hybrid: '#1a9a4b' };
const SEEN_COLOUR = '#d500f9'; // the page's colour of a lidar's returns (web/js/drawseen.js)
const outcomeCell = (mode) => `td[data-mode="${mode}"][data-field="outcome"]`;
const near = (a, b, tol) => Math.abs(a - b) <= tol;

describe('web page', { timeout: 600_000 }, () => {
  before(async () => {
    fs.mkdirSync(SHOTS, { recursive: true });
    base = await startServer();
    if (!WEB_DIR) await checkServedPage();
    browser = await chromium.launch({
      executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
      args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
        '--disable-background-networking', '--disable-component-update', '--disable-sync'],
    });
    const context = await browser.newContext({ viewport: { width: 1440, height: 900 }, acceptDownloads: true });
    page = await context.newPage();
    page.on('console', (m) => {
      if (m.type() !== 'error') return;
      const text = `${m.text()} @ ${m.location().url}`;
      if (expectHttpError && /^Failed to load resource: the server responded with a status of 4\d\d/.test(m.text())
        && new URL(m.location().url).pathname.startsWith('/v1/')) expectedHttpErrors.push(text);
      else consoleErrors.push(text);
    });
    page.on('pageerror', (e) => consoleErrors.push(`pageerror: ${e.message}`));
    await page.route('**/*', pageRoute);
  });

  after(async () => {
    await browser?.close();
    server?.kill('SIGTERM');
  });

  it('opens with the scenario list loaded', async () => {
    await page.goto(`${base}/`);
    // A scenario is loaded when its description shows.
    await page.waitForFunction(() => document.querySelector('#scenario-desc').textContent.length > 0, null, { timeout: 30_000 });
    const names = await page.$$eval('#scenario-select option', (os) => os.map((o) => o.textContent));
    assert.ok(names.length >= 1, 'the scenario list is empty');
    if (names.includes('s-passage')) {
      assert.equal(await page.$eval('#scenario-select', (s) => s.selectedOptions[0].textContent), 's-passage');
    }
    assert.ok((await exported()).world.obstacles.length > 0, 'the opening scenario has no obstacles');
    await shot('01-opened');
  });

  it('opens on a map where the three modes fly three distinct, visible lines', async () => {
    try {
      const world = (await exported()).world;
      for (const m of ['holonomic', 'nonholonomic', 'hybrid']) await page.check(`#mode-${m}`);
      const before = {};
      for (const m of Object.keys(MODE_COLOR)) before[m] = await pixelsOf(MODE_COLOR[m]);
      const replies = [];
      const onResponse = (r) => { if (r.url().endsWith('/v1/simulate')) replies.push(r); };
      page.on('response', onResponse);
      await page.click('#btn-fly');
      await flown(3);
      page.off('response', onResponse);
      assert.equal(replies.length, 3);
      const steps = {};
      for (const r of replies) {
        assert.equal(r.status(), 200, await r.text());
        steps[JSON.parse(r.request().postData()).planner.mode] = await onScreen((await r.json()).trajectory);
      }
      await pause();
      await scrub(Math.max(...Object.values(steps).map((s) => s[s.length - 1].t)));
      // The map's size on the page (its bounds, else the span of the flights), in pixels.
      const corners = world.bounds ? [await toClient(world.bounds.min), await toClient(world.bounds.max)] : Object.values(steps).flat().map((p) => p.xy);
      const size = Math.max(...[0, 1].map((i) => Math.max(...corners.map((c) => c[i])) - Math.min(...corners.map((c) => c[i]))));
      const pairs = [['hybrid', 'nonholonomic'], ['hybrid', 'holonomic'], ['nonholonomic', 'holonomic']];
      const apart = Object.fromEntries(pairs.map(([a, b]) => [`${a}-${b}`, {
        equalTimes: Number(apartAtEqualTimes(steps[a], steps[b]).toFixed(1)), drawn: Number(apartAsDrawn(steps[a], steps[b]).toFixed(1)),
      }]));
      const shown = {};
      for (const m of Object.keys(MODE_COLOR)) shown[m] = (await pixelsOf(MODE_COLOR[m])) - before[m];
      console.log(`opening flights, map ${size.toFixed(0)} px: pixels apart`, apart, 'pixels of each colour drawn', shown);
      // At the same moment the three are well apart (over 2 % of the map), and their lines too
      // somewhere (more than a line's width): none is hidden under another.
      for (const [pair, d] of Object.entries(apart)) {
        assert.ok(d.equalTimes > 0.02 * size, `${pair}: at most ${d.equalTimes} px apart at equal times on a map of ${size.toFixed(0)} px`);
        assert.ok(d.drawn > 4, `${pair}: the drawn lines are at most ${d.drawn} px apart`);
      }
      // Each line shows in its colour along most of its length (a line hidden under another does not).
      for (const [m, n] of Object.entries(shown)) {
        const length = steps[m].reduce((sum, p, k) => (k ? sum + Math.hypot(p.xy[0] - steps[m][k - 1].xy[0], p.xy[1] - steps[m][k - 1].xy[1]) : 0), 0);
        assert.ok(n > length, `${m}: ${n} pixels of its colour for a line ${length.toFixed(0)} px long`);
      }
      await shot('14-opening-flown');
    } finally {
      // The short "aligned" map keeps the flights below quick.
      const names = await page.$$eval('#scenario-select option', (os) => os.map((o) => o.textContent));
      if (names.includes('aligned')) {
        const desc = await page.textContent('#scenario-desc');
        await page.selectOption('#scenario-select', { label: 'aligned' });
        await page.waitForFunction((d) => document.querySelector('#scenario-desc').textContent !== d, desc);
        assert.equal((await exported()).world.obstacles.length, 3);
      }
    }
  });

  it('shows a weight field for every term the service lists, and a new term with no page edit', async () => {
    const listed = await (await fetch(`${base}/v1/objectives`)).json();
    const want = [...new Set(listed.flatMap((o) => o.terms.map((t) => `planner.weights.${t.name}`)))];
    const shown = () => page.$$eval('input[data-field^="planner.weights."]', (is) => is.map((i) => i.dataset.field));
    await page.waitForFunction((n) => document.querySelectorAll('input[data-field^="planner.weights."]').length === n, want.length);
    assert.deepEqual(await shown(), want);
    // The same page against a service whose registry has one more term.
    const other = await page.context().newPage();
    await other.route('**/v1/objectives', (route) => route.fulfill({ json: [...listed, { objective: 'navigation', terms: [{ name: 'probe', weight: 0.5 }] }] }));
    await other.goto(`${base}/`);
    await other.waitForSelector('input[data-field="planner.weights.probe"]');
    assert.equal(await other.inputValue('input[data-field="planner.weights.probe"]'), '0.5');
    await other.close();
  });

  it('fits the objective list\'s text, long term names too, at 1280 x 800 and at 900 x 800', async () => {
    const listed = await (await fetch(`${base}/v1/objectives`)).json();
    const long = [
      { name: 'clearance_discounted_by_what_the_vehicle_can_still_escape', weight: 0.25 },
      { name: 'a term whose name is a whole phrase with spaces in it', weight: 0.125 },
    ];
    const other = await page.context().newPage();
    await other.route('**/*', pageRoute);
    await other.route('**/v1/objectives', (route) => route.fulfill({ json: [...listed, { objective: 'navigation', terms: long }] }));
    try {
      await other.setViewportSize({ width: 1280, height: 800 });
      await other.goto(`${base}/`);
      await other.waitForSelector(`input[data-field="planner.weights.${long[0].name}"]`);
      for (const [width, height] of [[1280, 800], [900, 800]]) {
        await other.setViewportSize({ width, height });
        await other.evaluate(() => new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done))));
        const cut = await other.evaluate(() => {
          const out = [];
          const name = (e) => `${e.tagName.toLowerCase()}${e.id ? `#${e.id}` : ''}${e.className ? `.${e.className}` : ''} "${(e.textContent || e.value || '').trim().slice(0, 50)}"`;
          const panel = document.querySelector('#panel');
          const right = panel.getBoundingClientRect().right;
          const rows = [...document.querySelectorAll('label.field[data-field^="planner.weights."]')];
          const boxes = [panel, document.querySelector('#sec-planner'), document.querySelector('#planner-fields')];
          for (const e of [...boxes, ...rows, ...rows.flatMap((r) => [...r.children])]) {
            if (e.clientWidth > 0 && e.scrollWidth > e.clientWidth) out.push(`${name(e)} is ${e.scrollWidth} px wide in ${e.clientWidth}`);
            if (e.getBoundingClientRect().right > right + 0.5) out.push(`${name(e)} ends past the panel's edge`);
          }
          // The objective's choice: its text fits inside the select, beside its arrow.
          const sel = document.querySelector('#objective');
          const ctx = document.createElement('canvas').getContext('2d');
          const cs = getComputedStyle(sel);
          ctx.font = cs.font;
          const text = ctx.measureText(sel.selectedOptions[0].textContent).width;
          const room = sel.clientWidth - parseFloat(cs.paddingLeft) - parseFloat(cs.paddingRight) - 20;
          if (text > room) out.push(`the objective's choice "${sel.selectedOptions[0].textContent}" is ${Math.ceil(text)} px wide in ${Math.floor(room)}`);
          return { out, shown: rows.map((r) => r.querySelector('.field-name').textContent) };
        });
        assert.deepEqual(cut.out, [], `at ${width} x ${height}`);
        for (const t of [...listed.flatMap((o) => o.terms), ...long]) assert.ok(cut.shown.includes(`Weight: ${t.name}`), `no row for ${t.name}`);
        await other.$eval(`label[data-field="planner.weights.${long[0].name}"]`, (e) => e.scrollIntoView({ block: 'center' }));
        await shot(`15-objective-list-${width}`, other);
      }
    } finally {
      await other.close();
    }
  });

  it('draws a circle and a polygon, moves the start', async () => {
    const d0 = await exported();
    const n0 = d0.world.obstacles.length;
    const S = d0.start.position;
    const G = d0.goal.position;
    const along = (k, side) => {
      const dx = G[0] - S[0];
      const dy = G[1] - S[1];
      const L = Math.hypot(dx, dy);
      return [S[0] + dx * k - (dy / L) * side, S[1] + dy * k + (dx / L) * side];
    };

    // Circle: press at the centre, drag out the radius (6 m east).
    await page.click('[data-tool="circle"]');
    const c = along(0.35, 18);
    await drag(await toClient(c), await toClient([c[0], c[1] + 6]));
    let sel = await selection();
    assert.equal(sel.title, `Obstacle #${n0 + 1}: circle`);
    assert.ok(near(sel.values.Radius, 6, 0.5), `circle radius ${sel.values.Radius}`);
    assert.ok(near(sel.values['Centre north x'], c[0], 1) && near(sel.values['Centre east y'], c[1], 1), JSON.stringify(sel.values));
    let d = await exported();
    assert.equal(d.world.obstacles.length, n0 + 1);
    assert.equal(d.world.obstacles[n0].type, 'circle');
    assert.ok(near(d.world.obstacles[n0].radius, sel.values.Radius, 0.01));

    // Polygon: click four vertices, then the first one again to close it.
    await page.click('[data-tool="polygon"]');
    const p0 = along(0.7, -22);
    const verts = [[p0[0] - 6, p0[1] - 6], [p0[0] - 6, p0[1] + 6], [p0[0] + 4, p0[1] + 8], [p0[0] + 6, p0[1] - 4]];
    const vs = [];
    for (const v of verts) vs.push(await toClient(v));
    for (const v of vs) await clickAt(v);
    await clickAt(vs[0]);
    sel = await selection();
    assert.equal(sel.title, `Obstacle #${n0 + 2}: polygon`);
    assert.match(sel.note, /^4 vertices/);
    d = await exported();
    assert.equal(d.world.obstacles.length, n0 + 2);
    const poly = d.world.obstacles[n0 + 1];
    assert.equal(poly.type, 'polygon');
    assert.equal(poly.vertices.length, 4);

    // Move the start 8 m west with the select tool.
    await page.click('[data-tool="select"]');
    await drag(await toClient(S), await toClient([S[0], S[1] - 8]));
    sel = await selection();
    assert.equal(sel.title, 'Start');
    assert.ok(near(sel.values['East y'], S[1] - 8, 0.7) && near(sel.values['North x'], S[0], 0.7), JSON.stringify(sel.values));
    d = await exported();
    assert.ok(near(d.start.position[1], S[1] - 8, 0.7), `start at ${d.start.position}`);
    assert.ok(near(d.start.position[0], S[0], 0.7));

    // Undo and redo the move, with the keyboard: the panel follows.
    await page.keyboard.press('Control+z');
    assert.deepEqual([(await selection()).values['North x'], (await selection()).values['East y']], S);
    assert.equal(await page.isDisabled('#btn-redo'), false, 'nothing to redo after an undo');
    d = await exported();
    assert.deepEqual(d.start.position, S);
    await page.keyboard.press('Control+y');
    assert.ok(near((await selection()).values['East y'], S[1] - 8, 0.7));
    d = await exported();
    assert.ok(near(d.start.position[1], S[1] - 8, 0.7));
    await shot('02-drawn');
  });

  it('flies the three modes and the hybrid one reaches the goal', async () => {
    for (const m of ['holonomic', 'nonholonomic', 'hybrid']) await page.check(`#mode-${m}`);
    const before = await pixelsOf(MODE_COLOR.hybrid);
    await page.click('#btn-fly');
    await page.waitForFunction(() => {
      const cells = [...document.querySelectorAll('td[data-field="outcome"]')];
      return cells.length === 3 && cells.every((c) => !/flying/.test(c.textContent));
    }, null, { timeout: FLY_TIMEOUT, polling: 250 });
    const outcomes = {};
    for (const m of ['holonomic', 'nonholonomic', 'hybrid']) outcomes[m] = (await page.textContent(outcomeCell(m))).trim();
    console.log('page outcomes:', outcomes);
    const errors = await page.textContent('#fly-error');
    assert.equal(outcomes.hybrid, 'reached', `hybrid outcome ${outcomes.hybrid}; page says: ${errors}`);
    // Each row's tooltip counts the flown steps.
    const steps = await page.$$eval('#results tbody tr', (rows) => rows.map((r) => Number((/^(\d+) steps/.exec(r.title) || [])[1] || 0)));
    assert.ok(steps.length === 3 && steps.every((n) => n > 1), `trajectory lengths ${steps}`);
    await page.waitForTimeout(1500); // let the playback run a little
    assert.ok(await shownTime() > 0, 'the playback did not start');
    const after = await pixelsOf(MODE_COLOR.hybrid);
    assert.ok(after > before + 100, `hybrid-coloured pixels ${before} -> ${after}: no hybrid path drawn`);
    await shot('03-flown');
  });

  it('explains a command with the evaluation heat map', async () => {
    // "why?" in the table asks at the playback time: pause a third of the way in.
    await pause();
    const duration = Number((await page.textContent('#time-label')).split('/')[1].replace('s', ''));
    await scrub(duration * 0.3);
    const asked = page.waitForResponse((r) => r.url().endsWith('/v1/plan'));
    await page.click('button[data-why="hybrid"]');
    assert.equal((await asked).status(), 200);
    await page.waitForFunction(() => /candidates admissible/.test(document.querySelector('#why-info').textContent)
      || document.querySelector('#why-error').textContent, null, { timeout: 60_000 });
    assert.equal(await page.textContent('#why-error'), '');
    let info = await page.textContent('#why-info');
    const evaluated = Number(/of (\d+) candidates admissible/.exec(info)[1]);
    assert.ok(evaluated > 0, `the evaluation is empty: ${info}`);
    // The heat map is painted: some cell in the colour ramp (neither white, grey nor black).
    const painted = await page.$eval('#heatmap', (c) => {
      const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      for (let i = 0; i < d.length; i += 4) if (d[i + 3] > 0 && Math.max(d[i], d[i + 1], d[i + 2]) - Math.min(d[i], d[i + 1], d[i + 2]) > 60) n += 1;
      return n;
    });
    assert.ok(painted > 100, `heat map cells painted: ${painted}`);

    // Then click that point of the flown path on the map: the planner is asked there again.
    const [, x, y] = /x (-?[\d.]+) y (-?[\d.]+)/.exec(info).map(Number);
    await page.click('[data-tool="select"]');
    const again = page.waitForResponse((r) => r.url().endsWith('/v1/plan'));
    const at = await toClient([x, y]);
    await clickAt(at);
    assert.equal((await again).status(), 200);
    await page.waitForFunction(() => /candidates admissible/.test(document.querySelector('#why-info').textContent), null, { timeout: 60_000 });
    info = await page.textContent('#why-info');
    const [, x2, y2] = /x (-?[\d.]+) y (-?[\d.]+)/.exec(info).map(Number);
    const at2 = await toClient([x2, y2]);
    assert.ok(Math.hypot(at2[0] - at[0], at2[1] - at[1]) <= 7, `asked at ${x2}, ${y2} after a click at ${x}, ${y}`);
    // Step the lateral-speed slice with the keyboard, as a person would: the slice shown changes.
    if (!(await page.isDisabled('#vy-slice'))) {
      const label = await page.textContent('#vy-label');
      const atEnd = await page.$eval('#vy-slice', (r) => Number(r.value) >= Number(r.max));
      await page.focus('#vy-slice');
      await page.keyboard.press(atEnd ? 'ArrowLeft' : 'ArrowRight');
      assert.notEqual(await page.textContent('#vy-label'), label);
    }
    await shot('04-why');
  });

  it('exports the map, and the export flies over HTTP with the same outcome', async () => {
    await page.click('#btn-json');
    const [download] = await Promise.all([page.waitForEvent('download'), page.click('#btn-download')]);
    const text = fs.readFileSync(await download.path(), 'utf8');
    await shot('05-export');
    await page.click('#btn-close');
    const req = JSON.parse(text);
    assert.equal(req.world.obstacles.filter((o) => o.type === 'polygon').length >= 1, true);
    req.planner = { ...(req.planner || {}), mode: 'hybrid' };
    const res = await fetch(`${base}/v1/simulate`, {
      method: 'POST', headers: { 'content-type': 'application/json' }, body: JSON.stringify(req),
    });
    const body = await res.json();
    assert.equal(res.status, 200, JSON.stringify(body));
    const shown = (await page.textContent(outcomeCell('hybrid'))).trim();
    assert.equal(body.outcome, shown);
    const shownTimeCell = (await page.textContent('td[data-mode="hybrid"][data-field="time"]')).trim();
    assert.equal(body.time.toFixed(1), shownTimeCell, 'the page and the exported request flew for different times');
    console.log(`exported request: ${body.outcome} in ${body.time} s (page: ${shown} in ${shownTimeCell} s)`);
  });

  it('makes an obstacle move and shows it moving during playback', async () => {
    // The circle drawn above, selected with the select tool, gets a velocity in the panel.
    const d0 = await exported();
    const i = d0.world.obstacles.map((o) => o.type).lastIndexOf('circle');
    const circle = d0.world.obstacles[i];
    await page.click('[data-tool="select"]');
    await clickAt(await toClient(circle.center));
    assert.equal((await selection()).title, `Obstacle #${i + 1}: circle`);
    await page.fill('input[data-sel="velocity-east"]', '-4');
    await page.press('input[data-sel="velocity-east"]', 'Enter');
    const moving = (await exported()).world.obstacles[i];
    assert.deepEqual(moving.velocity, [0, -4], `the obstacle: ${JSON.stringify(moving)}`);
    // The old flights no longer match the map, and the legend says so.
    assert.match(await page.textContent('#legend'), /map changed since this flight/);
    // Fly the hybrid mode alone: the request carries the velocity, the flight ends without a contact.
    for (const m of ['holonomic', 'nonholonomic']) await page.uncheck(`#mode-${m}`);
    const flown = page.waitForRequest((r) => r.url().endsWith('/v1/simulate'));
    await page.click('#btn-fly');
    assert.deepEqual(JSON.parse((await flown).postData()).world.obstacles[i].velocity, [0, -4]);
    await hybridFlown(FLY_TIMEOUT);
    const outcome = (await page.textContent(outcomeCell('hybrid'))).trim();
    console.log('hybrid among a moving obstacle:', outcome);
    assert.ok(!['collided', 'error'].includes(outcome), `outcome ${outcome}`);
    assert.equal(await page.$$eval('#results tbody tr', (rs) => rs.length), 1);
    // Scrub to t = 5 s: the canvas shows the circle 20 m west of where it started, and only a faint
    // outline where it was.
    await pause();
    await scrub(5);
    assert.equal(await shownTime(), 5);
    // The median brightness of five points within 2 m of a centre (a flown path may cross one).
    const around = async (c) => {
      const v = [];
      for (const [dn, de] of [[0, 0], [2, 0], [-2, 0], [0, 2], [0, -2]]) v.push(await pixel(await toClient([c[0] + dn, c[1] + de])));
      return v.sort((a, b) => a - b)[2];
    };
    const now = await around([circle.center[0], circle.center[1] - 20]);
    const then = await around(circle.center);
    assert.ok(now < 450 && then > 600, `the circle's fill: ${now} where it is at 5 s, ${then} where it started`);
    await shot('06-moving');
    // Still again (both components zero), and the three modes back, for the steps below.
    await page.fill('input[data-sel="velocity-east"]', '0');
    await page.press('input[data-sel="velocity-east"]', 'Enter');
    assert.equal((await exported()).world.obstacles[i].velocity, undefined);
    for (const m of ['holonomic', 'nonholonomic']) await page.check(`#mode-${m}`);
  });

  it('flies two vehicles head-on as one fleet and shows their closest approach', async () => {
    await page.click('#btn-new'); // no obstacles: just the two vehicles
    let d = await exported();
    assert.equal(d.world.obstacles.length, 0);
    const S = d.start.position;
    const G = d.goal.position;
    assert.equal(await page.isVisible('#modes'), true, 'a lone vehicle has no mode ticks');

    // A second vehicle appears beside the first; drag its start onto the first one's goal, turn it
    // round, and drag its goal onto the first one's start: head-on.
    await page.click('#btn-add-vehicle');
    let sel = await selection();
    assert.equal(sel.title, 'Start of vehicle 2');
    assert.equal(await page.isVisible('#modes'), false, 'the mode ticks are for a lone vehicle');
    await page.click('[data-tool="select"]');
    await drag(await toClient([sel.values['North x'], sel.values['East y']]), await toClient(G));
    sel = await selection();
    assert.equal(sel.title, 'Start of vehicle 2');
    assert.ok(near(sel.values['North x'], G[0], 0.7) && near(sel.values['East y'], G[1], 0.7), JSON.stringify(sel.values));
    await page.fill('input[data-sel="Heading"]', '180');
    await page.press('input[data-sel="Heading"]', 'Enter');
    d = await exported();
    assert.equal(await page.textContent('#json-endpoint'), '/v1/fleet');
    assert.equal(d.vehicles.length, 2);
    await drag(await toClient(d.vehicles[1].goal.position), await toClient(S));
    assert.equal((await selection()).title, 'Goal of vehicle 2');
    await page.selectOption('select[data-vehicle="2"]', 'nonholonomic');
    d = await exported();
    const [one, two] = d.vehicles;
    assert.ok(Math.hypot(two.start.position[0] - G[0], two.start.position[1] - G[1]) < 1, `start 2 at ${two.start.position}`);
    assert.ok(near(Math.abs(two.start.heading), Math.PI, 1e-3), `heading 2 ${two.start.heading}`);
    assert.ok(Math.hypot(two.goal.position[0] - S[0], two.goal.position[1] - S[1]) < 1, `goal 2 at ${two.goal.position}`);
    assert.deepEqual([one.planner.mode, two.planner.mode], ['hybrid', 'nonholonomic']);

    // Fly: one /v1/fleet request and no /v1/simulate.
    const colours = ['#1f6fd1', '#d81b60']; // the page's first two vehicle colours
    const before = [await pixelsOf(colours[0]), await pixelsOf(colours[1])];
    const simulated = [];
    const onRequest = (r) => { if (r.url().endsWith('/v1/simulate')) simulated.push(r.url()); };
    page.on('request', onRequest);
    const replied = page.waitForResponse((r) => r.url().endsWith('/v1/fleet'), { timeout: FLY_TIMEOUT });
    await page.click('#btn-fly');
    const res = await replied;
    assert.equal(res.status(), 200, await res.text());
    const reply = await res.json();
    await page.waitForFunction(() => [1, 2].every((n) => {
      const c = document.querySelector(`td[data-vehicle="${n}"][data-field="outcome"]`);
      return c && !/flying/.test(c.textContent);
    }), null, { timeout: 30_000, polling: 250 });
    page.off('request', onRequest);
    assert.deepEqual(simulated, []);
    const outcomes = [];
    for (const n of [1, 2]) outcomes.push((await page.textContent(`td[data-vehicle="${n}"][data-field="outcome"]`)).trim());
    console.log('fleet outcomes:', outcomes, 'closest approach:', reply.closest_approach);
    assert.deepEqual(outcomes, reply.vehicles.map((v) => v.outcome));
    assert.ok(outcomes.every((o) => !['collided', 'struck', 'error'].includes(o)), `outcomes ${outcomes}`);
    assert.equal(await page.$$eval('#results button[data-why]', (bs) => bs.length), 0, 'a fleet vehicle offers "why?"');

    // Both trajectories are drawn, each in its vehicle's colour.
    await pause();
    const after = [await pixelsOf(colours[0]), await pixelsOf(colours[1])];
    assert.ok(after[0] > before[0] + 100 && after[1] > before[1] + 100, `vehicle pixels ${before} -> ${after}`);

    // The closest approach, in words, and a jump to its moment.
    assert.equal(await page.isVisible('#closest'), true);
    const text = await page.textContent('#closest-text');
    const m = /Closest approach: (-?[\d.]+) m between vehicles (\d+) and (\d+) at t = ([\d.]+) s/.exec(text);
    assert.ok(m, `the closest approach reads: ${text}`);
    const [, distance, a, b, t] = m;
    assert.ok(Number(distance) > 0, `closest approach ${distance} m`);
    assert.deepEqual([a, b].map(Number).sort(), [1, 2]);
    assert.equal(Number(t), Number(reply.closest_approach.t.toFixed(1)));
    await scrub(0);
    assert.equal(await shownTime(), 0);
    await page.click('#btn-closest');
    assert.equal(await shownTime(), Number(t), 'the jump did not move the playback to the closest approach');
    assert.ok(Number(t) > 0);
    await shot('07-fleet');

    // Back to a lone vehicle for the steps below: the page flies the ticked modes again.
    await page.click('[data-remove="2"]');
    assert.equal(await page.isVisible('#modes'), true);
    d = await exported();
    assert.equal(await page.textContent('#json-endpoint'), '/v1/simulate');
    assert.deepEqual(d.start.position, S);
  });

  it('flies the state-space response model when the vehicle panel picks it', async () => {
    await page.selectOption('select[data-field="vehicle.model"]', 'state_space');
    assert.equal((await exported()).vehicle.model, 'state_space');
    for (const m of ['holonomic', 'nonholonomic']) await page.uncheck(`#mode-${m}`);
    await page.check('#mode-hybrid');
    const flown = page.waitForRequest((r) => r.url().endsWith('/v1/simulate'));
    const replied = page.waitForResponse((r) => r.url().endsWith('/v1/simulate'), { timeout: FLY_TIMEOUT });
    await page.click('#btn-fly');
    assert.equal(JSON.parse((await flown).postData()).vehicle.model, 'state_space');
    const res = await replied;
    assert.equal(res.status(), 200, await res.text());
    const reply = await res.json();
    await hybridFlown();
    const outcome = (await page.textContent(outcomeCell('hybrid'))).trim();
    console.log('hybrid, state-space model:', outcome, 'in', reply.time, 's');
    assert.equal(outcome, reply.outcome);
    assert.ok(!['collided', 'error'].includes(outcome), `outcome ${outcome}`);
    // The explanation asked for an earlier flight is gone with it.
    assert.match(await page.textContent('#why-info'), /^Click a point of a flown trajectory/);
    // Back to the default: the blank choice leaves the field out, and the service flies the lags.
    await page.selectOption('select[data-field="vehicle.model"]', '');
    assert.equal((await exported()).vehicle.model, undefined);
  });

  it('holds a norm speed limit typed in the vehicle panel', async () => {
    const field = 'input[data-field="vehicle.speed_max"]';
    assert.equal(await page.getAttribute(field, 'placeholder'), 'none (default)');
    // Above the start's speed: a state given faster than the norm only slows down to it.
    const v = (await exported()).start.velocity ?? [0, 0, 0];
    const limit = Math.max(8, Math.ceil(Math.hypot(v[0], v[1])) + 2);
    await page.fill(field, String(limit));
    assert.equal((await exported()).vehicle.speed_max, limit);
    for (const m of ['holonomic', 'nonholonomic']) await page.uncheck(`#mode-${m}`);
    await page.check('#mode-hybrid');
    const flown = page.waitForRequest((r) => r.url().endsWith('/v1/simulate'));
    const replied = page.waitForResponse((r) => r.url().endsWith('/v1/simulate'), { timeout: FLY_TIMEOUT });
    await page.click('#btn-fly');
    assert.equal(JSON.parse((await flown).postData()).vehicle.speed_max, limit);
    const res = await replied;
    assert.equal(res.status(), 200, await res.text());
    const reply = await res.json();
    await hybridFlown();
    console.log(`hybrid, speed_max ${limit} m/s:`, reply.outcome, 'top speed', reply.stats.max_speed);
    assert.ok(!['collided', 'error'].includes(reply.outcome), `outcome ${reply.outcome}`);
    assert.ok(reply.stats.max_speed <= limit, `flew ${reply.stats.max_speed} m/s`);
    await page.fill(field, '');
    assert.equal((await exported()).vehicle.speed_max, undefined);
  });

  it('flies with a lidar on the vehicle and plays back what it had seen', async () => {
    // The narrow passage, from the repository's scenario file, uploaded as a person would.
    const scenario = JSON.parse(fs.readFileSync(path.join(ROOT, 'web', 'scenarios', 'narrow-passage.json'), 'utf8'));
    await upload('narrow-passage.json', scenario);
    const tick = '#sensor-on';
    const field = (name) => `input[data-field="vehicle.sensor.${name}"]`;
    const fieldValues = async () => {
      const out = {};
      for (const k of ['fov', 'range', 'rays']) out[k] = await page.inputValue(field(k));
      return out;
    };
    assert.equal(await page.isChecked(tick), false, 'a scenario without a sensor loaded with the lidar ticked');
    assert.equal(await page.isDisabled(field('range')), true, 'the sensor fields are live with the sensor off');
    assert.equal((await exported()).vehicle?.sensor, undefined);

    // Tick it: the defaults, a 270° lidar of 30 m and 270 rays, the fov sent in radians.
    await page.check(tick);
    assert.deepEqual(await fieldValues(), { fov: '270', range: '30', rays: '270' });
    assert.deepEqual((await exported()).vehicle.sensor, { fov: (270 * Math.PI) / 180, range: 30, rays: 270 });
    // Far enough to see the passage's posts before they are close (30 m at up to 30 m/s is not).
    await page.fill(field('range'), '80');
    const sensor = { fov: (270 * Math.PI) / 180, range: 80, rays: 270 };
    assert.deepEqual((await exported()).vehicle.sensor, sensor);
    // A flight on what the sensor sees rebuilds its maps every cycle, so the service caps its
    // cycles (max_time / dt): a minute is four times what this one takes.
    // (The field sits in a closed panel: set it as the panel would.)
    await page.$eval('#max-time', (el) => { el.value = '60'; el.dispatchEvent(new Event('change')); });
    assert.equal((await exported()).max_time, 60);

    // Fly the hybrid mode alone: the request carries the sensor, the reply what it saw.
    await page.check('#mode-hybrid');
    for (const m of ['holonomic', 'nonholonomic']) await page.uncheck(`#mode-${m}`);
    const flownReq = page.waitForRequest((r) => r.url().endsWith('/v1/simulate'));
    const replied = page.waitForResponse((r) => r.url().endsWith('/v1/simulate'), { timeout: FLY_TIMEOUT });
    await page.click('#btn-fly');
    assert.deepEqual(JSON.parse((await flownReq).postData()).vehicle.sensor, sensor);
    assert.equal(JSON.parse((await flownReq).postData()).max_time, 60);
    const res = await replied;
    assert.equal(res.status(), 200, await res.text());
    const reply = await res.json();
    await flown(1);
    const { seen } = reply;
    const N = seen?.points?.length ?? 0;
    console.log('lidar flight:', reply.outcome, 'in', reply.time, 's;', N, 'returns, first at', seen?.t?.[0], 's');
    assert.ok(N > 100, `the reply has ${N} seen points`);
    assert.equal(seen.t.length, N);
    assert.ok(seen.t.every((t, k) => k === 0 || t >= seen.t[k - 1]), 'seen.t is not in time order');
    assert.equal((await page.textContent(outcomeCell('hybrid'))).trim(), reply.outcome);
    assert.ok(!['collided', 'error'].includes(reply.outcome), `outcome ${reply.outcome}`);
    // The table and the legend say it flew on what its lidar saw.
    assert.equal(await page.textContent('#results tr[data-mode="hybrid"] .tag.seen'), 'lidar');
    const readout = () => page.textContent('#legend [data-seen="hybrid"]');
    const count = async () => {
      const m = /^lidar: (\d+) of (\d+) returns seen$/.exec(await readout());
      assert.ok(m, `the legend reads: ${await readout()}`);
      return [Number(m[1]), Number(m[2])];
    };

    // Scrubbed: at the end every return shows; before the first was seen, none; in between, those
    // seen by then, fewer on the canvas too. The times scrubbed to lie between two returns' times.
    await pause();
    const duration = reply.trajectory[reply.trajectory.length - 1].t;
    await scrub(duration);
    assert.deepEqual(await count(), [N, N]);
    const atEnd = await pixelsOf(SEEN_COLOUR, 6);
    await shot('11-lidar-end');
    if (seen.t[0] > 0) {
      await scrub(seen.t[0] / 2);
      assert.deepEqual(await count(), [0, N]);
      assert.equal(await pixelsOf(SEEN_COLOUR, 6), 0, 'returns drawn before any was seen');
    }
    let k = Math.floor(N / 3);
    while (k < N && seen.t[k] === seen.t[k - 1]) k += 1;
    assert.ok(k < N && seen.t[k] < duration, `no time between the returns' times to scrub to (k ${k} of ${N})`);
    const early = (seen.t[k - 1] + seen.t[k]) / 2;
    await scrub(early);
    assert.deepEqual(await count(), [k, N]);
    const atEarly = await pixelsOf(SEEN_COLOUR, 6);
    console.log(`seen-coloured pixels: ${atEarly} at ${early.toFixed(2)} s (${k} returns), ${atEnd} at the end (${N})`);
    assert.ok(atEarly > 0 && atEarly < atEnd, `seen-coloured pixels ${atEarly} at ${early} s, ${atEnd} at the end`);
    await shot('12-lidar-early');

    // "why?" asks about the map the planner had then: the returns seen by that step, and the bounds.
    const asked = page.waitForRequest((r) => r.url().endsWith('/v1/plan'));
    const answered = page.waitForResponse((r) => r.url().endsWith('/v1/plan'));
    await page.click('button[data-why="hybrid"]');
    const why = JSON.parse((await asked).postData());
    assert.equal((await answered).status(), 200);
    assert.deepEqual(why.world.obstacles.map((o) => o.type), ['points']);
    const known = why.world.obstacles[0].points.length;
    assert.ok(known > 0 && known <= k, `the "why" map holds ${known} returns, ${k} were seen by ${early} s`);
    assert.deepEqual(why.world.obstacles[0].points, seen.points.slice(0, known));
    assert.deepEqual(why.world.bounds, scenario.request.world.bounds);
    await page.waitForFunction(() => /candidates admissible/.test(document.querySelector('#why-info').textContent), null, { timeout: 60_000 });

    // A request with a sensor imports with it ticked, and exports it unchanged.
    const request = { ...(await exported()), vehicle: { ...scenario.request.vehicle, sensor: { fov: 2 * Math.PI, range: 45.5, rays: 720 } } };
    await upload('lidar-request.json', request);
    assert.equal(await page.isChecked(tick), true);
    assert.deepEqual(await fieldValues(), { fov: '360', range: '45.5', rays: '720' });
    assert.deepEqual((await exported()).vehicle.sensor, request.vehicle.sensor);
    await page.$eval('#sensor', (e) => e.scrollIntoView({ block: 'center' }));
    await shot('13-lidar-settings');

    // A fleet flies without it: /v1/fleet refuses a sensor.
    await page.click('#btn-add-vehicle');
    const fleet = await exported();
    assert.equal(await page.textContent('#json-endpoint'), '/v1/fleet');
    assert.deepEqual(fleet.vehicles.map((v) => v.vehicle.sensor), [undefined, undefined]);
    await page.click('[data-remove="2"]');
    assert.deepEqual((await exported()).vehicle.sensor, request.vehicle.sensor);

    // Off again for the steps below: the request has no sensor.
    await page.uncheck(tick);
    assert.equal((await exported()).vehicle.sensor, undefined);
  });

  it('imports a sensed world, shows its grid, scan and points, and flies through the grid\'s gap', async () => {
    const { grid, scan, points, cells, world } = sensedWorld();
    const legend = (i) => page.textContent(`#legend [data-sensed="${i}"]`);
    const occupied = cells.filter((v) => v >= 65).length;
    const unknown = cells.filter((v) => v < 0).length;
    const returns = scan.ranges.filter((r) => r !== null && r < scan.range_max).length;
    const gridText = `#1 occupancy grid: 40 × 120 cells of 1 m: ${occupied} occupied, ${unknown} unknown (free)`;

    // Pasted: the grid alone, its cells a JSON list. It replaces the map; the page keeps the cells as base64.
    await page.click('#btn-json');
    await page.fill('#json-text', JSON.stringify({ ...grid, data: [...cells] }));
    await page.click('#btn-load');
    assert.equal(await page.textContent('#json-msg'), 'Loaded.');
    assert.deepEqual((await exported()).world, { obstacles: [grid] });
    assert.equal(await legend(0), gridText);

    // Uploaded: the whole world, grid, scan and points. Export writes them back as they came.
    await upload('sensed-world.json', { world });
    assert.deepEqual((await exported()).world, world);
    assert.equal(await legend(0), gridText);
    assert.equal(await legend(1), `#2 scan: ${returns} returns of ${scan.ranges.length} rays, range 30 m`);
    assert.equal(await legend(2), '#3 points: 3 points');

    // Place the start south-west of the wall, aimed north, and the goal beyond it: the straight
    // line between them meets the wall 40 m west of the gap.
    const S = [0, -40];
    const G = [120, -40];
    await page.click('[data-tool="start"]');
    await drag(await toClient(S), await toClient([S[0] + 20, S[1]]));
    await page.click('[data-tool="goal"]');
    await clickAt(await toClient(G));
    await page.click('#btn-fit');
    let d = await exported();
    assert.ok(Math.hypot(d.start.position[0] - S[0], d.start.position[1] - S[1]) < 1 && near(d.start.heading, 0, 0.05), JSON.stringify(d.start));
    assert.ok(Math.hypot(d.goal.position[0] - G[0], d.goal.position[1] - G[1]) < 1, JSON.stringify(d.goal));

    // What the map shows: the wall's cells dark, the gap and the strip under the threshold blank,
    // the unknown block in between (faint and hatched), a dot in the scan's colour at a return.
    const wall = [await pixel(await toClient([61, 40])), await pixel(await toClient([61, -40]))];
    const gap = await pixel(await toClient([61, 2.5])); // off y = 0, the axis line
    const strip = await pixel(await toClient([50.5, 30]));
    const unknownShade = await meanBrightness(await toClient([73, -55]), 4);
    const free = await meanBrightness(await toClient([45, -55]), 4);
    console.log('sensed map brightness:', { wall, gap, strip, unknownShade, free });
    assert.ok(wall.every((b) => b < 450), `wall cells ${wall}`);
    assert.ok(gap > 600 && strip > 600, `the gap ${gap}, the strip below the threshold ${strip}`);
    assert.ok(unknownShade < free - 30 && unknownShade > Math.max(...wall) + 100, `unknown ${unknownShade}, free ${free}, wall ${wall}`);
    const k = 34; // a ray 0.8 rad east of north: its return is on the wall's face, 20.6 m east
    const a = scan.angle_min + k * scan.angle_increment;
    const ret = [scan.origin[0] + scan.ranges[k] * Math.cos(a), scan.origin[1] + scan.ranges[k] * Math.sin(a)];
    const dot = await rgbAt(await toClient(ret));
    assert.ok(dot.every((c, i) => near(c, [0x00, 0x83, 0x8f][i], 12)), `the scan return at ${ret} is drawn ${dot}`);
    assert.ok(await pixelsOf('#00838f', 6) > 5 * returns, 'too few scan-coloured pixels');
    assert.ok(await pixel(await toClient(points.points[1])) < 300, 'the points are not drawn');

    // Fly the three modes: each request carries the sensed obstacles unchanged.
    for (const m of ['holonomic', 'nonholonomic', 'hybrid']) await page.check(`#mode-${m}`);
    const replies = [];
    const onResponse = (r) => { if (r.url().endsWith('/v1/simulate')) replies.push(r); };
    page.on('response', onResponse);
    await page.click('#btn-fly');
    await flown(3);
    page.off('response', onResponse);
    assert.equal(replies.length, 3);
    const outcomes = {};
    for (const r of replies) {
      const req = JSON.parse(r.request().postData());
      assert.deepEqual(req.world, world, `the ${req.planner.mode} request changed the world`);
      assert.equal(r.status(), 200, await r.text());
      const body = await r.json();
      outcomes[req.planner.mode] = body.outcome;
      assert.equal((await page.textContent(outcomeCell(req.planner.mode))).trim(), body.outcome);
      if (body.outcome !== 'reached') continue;
      // Where it crossed the wall's rows, it was in the gap.
      const across = body.trajectory.filter((p) => p.position[0] >= 59 && p.position[0] <= 63);
      assert.ok(across.length > 0 && across.every((p) => Math.abs(p.position[1]) < 6),
        `${req.planner.mode} crossed x 59..63 at y ${across.map((p) => p.position[1].toFixed(1))}`);
    }
    console.log('sensed world outcomes:', outcomes);
    assert.equal(outcomes.hybrid, 'reached', `hybrid: ${outcomes.hybrid}; page says: ${await page.textContent('#fly-error')}`);
    assert.ok(Object.values(outcomes).every((o) => !['collided', 'error'].includes(o)), JSON.stringify(outcomes));
    await pause();
    await shot('09-sensed');

    // The scan is selected by a click on a return, deleted whole, and the deletion undone.
    await page.click('[data-tool="select"]');
    await clickAt(await toClient(ret));
    const sel = await selection();
    assert.equal(sel.title, 'Obstacle #2: scan');
    assert.match(sel.note, new RegExp(`^${returns} returns of 37 rays`));
    await page.click('#btn-delete-selected');
    assert.deepEqual((await exported()).world.obstacles.map((o) => o.type), ['occupancy_grid', 'points']);
    await page.keyboard.press('Control+z');
    assert.deepEqual((await exported()).world, world);
  });

  it('draws a 2000 x 2000 occupancy grid and redraws it as the view zooms', async () => {
    const N = 2000; // 10 cm cells: 200 m square, a checkerboard of 10 m blocks
    const cells = new Int8Array(N * N);
    for (let j = 0; j < N; j++) for (let i = 0; i < N; i++) if ((Math.floor(i / 100) + Math.floor(j / 100)) % 2 === 0) cells[j * N + i] = 100;
    const grid = { type: 'occupancy_grid', origin: [0, -100], resolution: 0.1, width: N, height: N, data: base64(cells) };
    await upload('large-grid.json', { world: { obstacles: [grid] } });
    assert.equal(await page.textContent('#legend [data-sensed="0"]'), `#1 occupancy grid: 2000 × 2000 cells of 0.1 m: ${N * N / 2} occupied`);
    // Blocks (4, 14) and (5, 15) are occupied, (5, 14) and (4, 15) free.
    const shades = [];
    for (const p of [[45, 45], [55, 55], [55, 45], [45, 55]]) shades.push(await pixel(await toClient(p)));
    assert.ok(shades[0] < 450 && shades[1] < 450 && shades[2] > 600 && shades[3] > 600, `block shades ${shades}`);
    // Zoom in and out with the wheel (as many steps each way): every redraw shows the same blocks.
    await page.evaluate(async () => {
      const c = document.querySelector('#map');
      const r = c.getBoundingClientRect();
      for (let k = 0; k < 12; k++) {
        c.dispatchEvent(new WheelEvent('wheel', {
          deltaY: k % 2 ? 300 : -300, clientX: r.left + r.width / 2, clientY: r.top + r.height / 2, bubbles: true, cancelable: true,
        }));
        await new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done)));
      }
    });
    const again = [];
    for (const p of [[45, 45], [55, 55], [55, 45], [45, 55]]) again.push(await pixel(await toClient(p)));
    assert.ok(again[0] < 450 && again[1] < 450 && again[2] > 600 && again[3] > 600, `block shades after zooming ${again}`);
    await shot('10-large-grid');
    // An empty map for the steps below (and no 5 MB world in their requests).
    await page.click('#btn-new');
    assert.equal((await exported()).world.obstacles.length, 0);
  });

  it('imports GeoJSON zones and a fence about an origin, flies inside the fence, and exports them back', async () => {
    // The page's conversion is the service's (web/js/geo.js mirrors src/geo.rs): pymap3d's points.
    const ref = await page.evaluate(async () => {
      const { Tangent } = await import('./js/geo.js');
      return [[[47.397742, 8.545594, 488], [47.4, 8.6, 520]], [[-33.8568, 151.2153, 40], [-34.2, 150.9, 0]]]
        .map(([o, p]) => new Tangent({ lat: o[0], lon: o[1], alt: o[2] }).ned(...p));
    });
    const pymap3d = [[252.4972, 4107.2531, -30.6751], [-38113.0590, -29060.3315, 220.4174]];
    ref.forEach((got, k) => assert.ok(got.every((v, i) => near(v, pymap3d[k][i], 1e-3)), `geo.js NED ${got} against ${pymap3d[k]}`));

    // The map in local metres: a zone with a hole west of the line from the start to the goal, a
    // circular zone on it, and a six-sided fence around them all. Each ring is turned as RFC 7946
    // has it in longitude and latitude (outlines counterclockwise, holes clockwise), so that the
    // export, which turns them so, gives them back position for position.
    const S = [0, 0];
    const G = [220, 0];
    const zone = [[60, -60], [60, -15], [120, -15], [120, -60]];
    const hole = [[75, -48], [105, -48], [105, -27], [75, -27]];
    const circle = { center: [150, 4], radius: 10 };
    const fence = [[-40, -70], [-40, 70], [120, 90], [260, 70], [260, -70], [120, -90]];
    for (const [r, outline] of [[zone, true], [hole, false], [fence, true]]) {
      assert.equal(turning(r.map(([x, y]) => [y, x])) > 0, outline, `the test's ring ${JSON.stringify(r)} is turned the wrong way`);
    }
    const doc = {
      type: 'FeatureCollection',
      features: [
        { type: 'Feature', properties: { name: 'hangar' }, geometry: { type: 'Polygon', coordinates: [geoRing(zone, true), geoRing(hole, false)] } },
        { type: 'Feature', properties: { radius: circle.radius }, geometry: { type: 'Point', coordinates: lonLatNear(circle.center) } },
        { type: 'Feature', properties: { kind: 'inclusion' }, geometry: { type: 'Polygon', coordinates: [geoRing(fence, true)] } },
      ],
    };
    const file = (name, value) => ({ name, mimeType: 'application/geo+json', buffer: Buffer.from(typeof value === 'string' ? value : JSON.stringify(value)) });
    const message = async (pattern) => {
      await page.waitForFunction((src) => new RegExp(src).test(document.querySelector('#geo-msg').textContent), pattern.source, { timeout: 30_000 });
      return page.textContent('#geo-msg');
    };

    // The origin, typed as a person would: half of it waits for the other half.
    await page.fill('#origin-lat', String(GEO_ORIGIN.lat));
    await page.press('#origin-lat', 'Enter');
    assert.match(await page.textContent('#geo-msg'), /Give the longitude too/);
    assert.equal((await exported()).origin, undefined);
    await page.fill('#origin-lon', String(GEO_ORIGIN.lon));
    await page.press('#origin-lon', 'Enter');
    assert.deepEqual((await exported()).origin, GEO_ORIGIN);

    // A file that is not JSON, and one whose ring is not closed: said in words, the map unchanged.
    const before = (await exported()).world;
    await page.setInputFiles('#geojson-file', file('broken.geojson', '{"type": "Feature",'));
    assert.match(await message(/not JSON/), /^broken\.geojson is not JSON/);
    const open = structuredClone(doc);
    open.features[0].geometry.coordinates[0].pop();
    await page.setInputFiles('#geojson-file', file('open.geojson', open));
    const refused = await message(/not a map of zones/);
    assert.match(refused, /features\.0\.geometry\.coordinates\.0: a linear ring ends on its first position/);
    assert.equal(await page.getAttribute('#geo-msg', 'class'), 'small error');
    assert.deepEqual((await exported()).world, before);

    // The document itself: two zones and the fence, in metres about the origin.
    await page.setInputFiles('#geojson-file', file('zones.geojson', doc));
    assert.equal(await message(/Imported/), 'Imported zones.geojson: 1 polygon zone (1 hole), 1 circular zone and a fence.');
    let req = await exported();
    assert.deepEqual(req.origin, GEO_ORIGIN);
    assert.equal(req.world.bounds, undefined, 'the old bounds stayed: the fence bounds the map now');
    const [poly, disc] = req.world.obstacles;
    assert.equal(req.world.obstacles.length, 2);
    const close = (got, want, what) => assert.ok(got.length === want.length && got.every((p, k) => Math.hypot(p[0] - want[k][0], p[1] - want[k][1]) < 0.05),
      `${what}: ${JSON.stringify(got)} against ${JSON.stringify(want)}`);
    assert.equal(poly.type, 'polygon');
    close(poly.vertices, zone, 'the zone');
    assert.equal(poly.holes.length, 1);
    close(poly.holes[0], hole, 'the hole');
    assert.equal(disc.type, 'circle');
    close([disc.center], [circle.center], 'the circle');
    assert.equal(disc.radius, circle.radius);
    // The fence goes as the service reads one: an inclusion Polygon in world.geojson.
    assert.equal(req.world.geojson.type, 'Feature');
    assert.deepEqual(req.world.geojson.properties, { kind: 'inclusion' });
    const sentFence = req.world.geojson.geometry.coordinates[0];
    assert.equal(sentFence.length, fence.length + 1);
    sentFence.forEach((p, k) => assert.ok(p.every((v, i) => near(v, doc.features[2].geometry.coordinates[0][k][i], 1e-7)), `fence position ${k}: ${p}`));
    assert.match(await page.textContent('#legend [data-fence]'), /^fence: fly inside \(6 vertices\)/);

    // The start north of the fence's south side aimed north, the goal near its north side; a
    // longer time budget than the lidar flight's (the field sits in a closed panel).
    await page.click('[data-tool="start"]');
    await drag(await toClient(S), await toClient([S[0] + 20, S[1]]));
    await page.click('[data-tool="goal"]');
    await clickAt(await toClient(G));
    await page.click('#btn-fit');
    await page.$eval('#max-time', (el) => { el.value = '120'; el.dispatchEvent(new Event('change')); });
    req = await exported();
    assert.ok(Math.hypot(req.start.position[0] - S[0], req.start.position[1] - S[1]) < 1 && near(req.start.heading, 0, 0.05), JSON.stringify(req.start));
    assert.ok(Math.hypot(req.goal.position[0] - G[0], req.goal.position[1] - G[1]) < 1, JSON.stringify(req.goal));

    // Drawn: the zone dark, its hole free, the circle dark, the fence's outline in its colour and
    // the map outside it shaded. The cursor's readout gives latitude and longitude.
    const solid = [66, -40]; // in the zone, 12 m or more from its vertices (their handles once selected)
    const inHole = [90.5, -37.3];
    const shades = { solid: await pixel(await toClient(solid)), hole: await pixel(await toClient(inHole)), circle: await pixel(await toClient([150.4, 4.3])) };
    const outsideFence = await meanBrightness(await toClient([0, -84]), 3);
    const insideFence = await meanBrightness(await toClient([0, -55]), 3);
    console.log('geojson map brightness:', shades, { outsideFence, insideFence });
    assert.ok(shades.solid < 450 && shades.circle < 450, `zone ${shades.solid}, circle ${shades.circle}`);
    assert.ok(shades.hole > 600, `the hole is drawn ${shades.hole}: not free`);
    assert.ok(outsideFence < insideFence - 10, `outside the fence ${outsideFence}, inside ${insideFence}`);
    assert.ok(await pixelsOf('#3949ab', 10) > 300, 'the fence is not drawn');
    await page.mouse.move(...(await toClient(inHole)));
    assert.match(await page.textContent('#coords'), /° N, \d+\.\d{6}° E$/);
    await page.$eval('#sec-geo', (e) => e.scrollIntoView({ block: 'center' }));
    await shot('16-geojson');

    // A click in the hole selects nothing (it is free space); on the zone, the zone, and a drag
    // moves its hole with it. Undone, it is back where it was imported.
    await page.click('[data-tool="select"]');
    await clickAt(await toClient(inHole));
    assert.equal((await selection()).title, '');
    await clickAt(await toClient(solid));
    const sel = await selection();
    assert.equal(sel.title, 'Obstacle #1: polygon');
    assert.match(sel.note, /^4 vertices, 1 hole of 4 vertices \(free space\)/);
    assert.match(await page.textContent('#selection-body [data-latlon]'), /^at 47\.39\d+° N, 8\.54\d+° E$/);
    await drag(await toClient(solid), await toClient([solid[0] + 10, solid[1] - 5]));
    const moved = (await exported()).world.obstacles[0];
    const shift = [moved.vertices[0][0] - poly.vertices[0][0], moved.vertices[0][1] - poly.vertices[0][1]];
    assert.ok(Math.hypot(shift[0] - 10, shift[1] + 5) < 1, `moved by ${shift}`);
    const by = (a, b) => a.every((p, k) => near(p[0] - b[k][0], shift[0], 0.02) && near(p[1] - b[k][1], shift[1], 0.02));
    assert.ok(by(moved.vertices, poly.vertices) && by(moved.holes[0], poly.holes[0]), `the hole did not move with the outline: ${JSON.stringify(moved)}`);
    await page.keyboard.press('Control+z');
    assert.deepEqual((await exported()).world.obstacles[0], poly);

    // Fly the hybrid mode: the request carries the origin and the fence; the reply is located, and
    // the flight reaches the goal without leaving the fence.
    await page.check('#mode-hybrid');
    for (const m of ['holonomic', 'nonholonomic']) await page.uncheck(`#mode-${m}`);
    const asked = page.waitForRequest((r) => r.url().endsWith('/v1/simulate'));
    const replied = page.waitForResponse((r) => r.url().endsWith('/v1/simulate'), { timeout: FLY_TIMEOUT });
    await page.click('#btn-fly');
    const sent = JSON.parse((await asked).postData());
    assert.deepEqual(sent.origin, GEO_ORIGIN);
    assert.deepEqual(sent.world.geojson, req.world.geojson);
    assert.deepEqual(sent.world.obstacles, req.world.obstacles);
    const res = await replied;
    assert.equal(res.status(), 200, await res.text());
    const reply = await res.json();
    await flown(1);
    console.log('geojson flight:', reply.outcome, 'in', reply.time, 's, clearance', reply.min_clearance);
    assert.equal(reply.outcome, 'reached', `page says: ${await page.textContent('#fly-error')}`);
    assert.equal((await page.textContent(outcomeCell('hybrid'))).trim(), 'reached');
    const tr = reply.trajectory;
    assert.ok(tr.every((p) => typeof p.lat === 'number' && typeof p.lon === 'number'), 'a trajectory point without lat and lon');
    const fenceLonLat = doc.features[2].geometry.coordinates[0];
    const out = tr.filter((p) => !inside([p.lon, p.lat], fenceLonLat) || !inside(p.position, fence));
    assert.deepEqual(out.map((p) => p.position), [], 'trajectory points outside the fence');
    assert.ok(tr.every((p) => !inside(p.position, zone) || inside(p.position, hole)) && tr.every((p) => Math.hypot(p.position[0] - circle.center[0], p.position[1] - circle.center[1]) > circle.radius),
      'the flight crossed a zone');
    // The page's inverse conversion is the service's too: its lat/lon of the reply's positions.
    const located = await page.evaluate(async ([o, ps]) => {
      const { Tangent } = await import('./js/geo.js');
      const t = new Tangent(o);
      return ps.map((p) => t.latLon(p));
    }, [GEO_ORIGIN, tr.map((p) => p.position)]);
    const worst = Math.max(...tr.map((p, k) => Math.max(Math.abs(located[k][0] - p.lat), Math.abs(located[k][1] - p.lon))));
    assert.ok(worst < 1e-9, `geo.js and the service part by ${worst} degrees`);
    await pause();
    await shot('17-geojson-flown');

    // Exported: the same three features, rings closed, within 1e-7 degrees of the imported ones.
    const [download] = await Promise.all([page.waitForEvent('download'), page.click('#btn-geojson-export')]);
    assert.equal(download.suggestedFilename(), 'hdwa-map.geojson');
    const back = JSON.parse(fs.readFileSync(await download.path(), 'utf8'));
    assert.match(await message(/Saved/), /^Saved 3 features as hdwa-map\.geojson\.$/);
    assert.equal(back.type, 'FeatureCollection');
    assert.equal(back.features.length, doc.features.length);
    const positionsNear = (got, want, what) => {
      assert.equal(got.length, want.length, `${what}: ${got.length} positions, imported ${want.length}`);
      got.forEach((p, k) => assert.ok(p.length === 2 && p.every((v, i) => Math.abs(v - want[k][i]) <= 1e-7), `${what} position ${k}: ${p} against ${want[k]}`));
    };
    back.features.forEach((f, i) => {
      const want = doc.features[i].geometry;
      assert.equal(f.type, 'Feature');
      assert.equal(f.geometry.type, want.type, `feature ${i}`);
      if (want.type === 'Point') {
        positionsNear([f.geometry.coordinates], [want.coordinates], `feature ${i}`);
        assert.equal(f.properties.radius, circle.radius);
        return;
      }
      assert.equal(f.geometry.coordinates.length, want.coordinates.length, `feature ${i}: rings`);
      f.geometry.coordinates.forEach((r, k) => {
        assert.deepEqual(r[r.length - 1], r[0], `feature ${i} ring ${k} is not closed`);
        positionsNear(r, want.coordinates[k], `feature ${i} ring ${k}`);
      });
    });
    assert.equal(back.features[2].properties.kind, 'inclusion');
    assert.notEqual(back.features[0].properties.kind, 'inclusion');

    // Without an origin the document gives one, its first position. The origin cannot go while
    // the fence is there: remove the fence, then the origin.
    await page.fill('#origin-lat', '');
    await page.fill('#origin-lon', '');
    await page.press('#origin-lon', 'Enter');
    assert.match(await message(/remove the fence before the origin/), /^The fence is placed on the earth by the origin/);
    assert.deepEqual((await exported()).origin, GEO_ORIGIN);
    await page.click('#btn-fence-remove');
    assert.equal((await exported()).world.geojson, undefined);
    await page.fill('#origin-lat', '');
    await page.fill('#origin-lon', '');
    await page.press('#origin-lon', 'Enter');
    assert.equal((await exported()).origin, undefined);
    await page.click('#btn-geojson-export');
    assert.match(await message(/Set the origin first/), /GeoJSON is in longitude and latitude/);
    await page.setInputFiles('#geojson-file', file('zones.geojson', doc));
    assert.match(await message(/Imported/), /^No origin was set: the document's first position, .* is the origin now\. Imported zones\.geojson/);
    const first = doc.features[0].geometry.coordinates[0][0];
    assert.deepEqual((await exported()).origin, { lat: first[1], lon: first[0] });
    assert.deepEqual([Number(await page.inputValue('#origin-lat')), Number(await page.inputValue('#origin-lon'))], [first[1], first[0]]);
    // The zone's first vertex is the origin now.
    const again = (await exported()).world.obstacles[0].vertices[0];
    assert.ok(Math.hypot(...again) < 1e-3, `the zone's first vertex at ${again}`);
    // And a request in latitude and longitude loads into metres (the dialog reads it as the service does).
    await upload('located.json', {
      origin: GEO_ORIGIN,
      start: { position: { lat: GEO_ORIGIN.lat, lon: GEO_ORIGIN.lon }, heading: 0, velocity: [10, 0, 0] },
      goal: { position: [220, 0], radius: 5 },
      world: { obstacles: [], geojson: doc },
    });
    req = await exported();
    assert.ok(Math.hypot(...req.start.position) < 1e-3, `start at ${req.start.position}`);
    assert.equal(req.world.obstacles.length, 2);
    assert.deepEqual(req.world.geojson, sent.world.geojson);
  });

  it('shows a service error next to the field at fault', async () => {
    await page.fill('input[data-field="planner.dt"]', '0');
    expectHttpError = true;
    await page.click('#btn-fly');
    await page.waitForFunction(() => document.querySelector('#fly-error').textContent.length > 0, null, { timeout: 60_000 });
    const msg = await page.textContent('#fly-error');
    console.log('error shown:', msg);
    assert.match(msg, /planner\.dt/);
    const fieldMsg = await page.textContent('label[data-field="planner.dt"] .field-error');
    assert.ok(fieldMsg.length > 0, 'no error under the dt field');
    assert.equal(await page.isDisabled('#btn-fly'), false, 'the Fly button stayed disabled');
    expectHttpError = false;
    await page.$eval('label[data-field="planner.dt"]', (e) => e.scrollIntoView());
    await shot('08-error');
  });

  it('had no console error and no request off the machine', () => {
    assert.deepEqual(consoleErrors, []);
    assert.deepEqual(external, []);
  });
});
