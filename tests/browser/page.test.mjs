// The web page, driven as a person would in Debian's chromium, against the real `hdwa serve`.
// Run: node --test tests/browser/   (HDWA_BIN overrides the binary, default target/debug/hdwa)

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

const shot = (name) => page.screenshot({ path: path.join(SHOTS, `${name}.png`) });

/** Client (page) coordinates of a world point [x north, y east] on the map canvas. */
const toClient = (p) => page.evaluate((q) => window.hdwa.toClient(q), p);
const doc = () => page.evaluate(() => JSON.parse(JSON.stringify(window.hdwa.app.doc)));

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

const outcomeCell = (mode) => `td[data-mode="${mode}"][data-field="outcome"]`;

describe('web page', { timeout: 600_000 }, () => {
  before(async () => {
    fs.mkdirSync(SHOTS, { recursive: true });
    base = await startServer();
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
    await page.route('**/*', (route) => {
      const url = new URL(route.request().url());
      const local = ['127.0.0.1', 'localhost', '[::1]'].includes(url.hostname) || ['data:', 'blob:'].includes(url.protocol);
      if (local) return route.continue();
      external.push(url.href);
      return route.abort();
    });
  });

  after(async () => {
    await browser?.close();
    server?.kill('SIGTERM');
  });

  it('opens with the scenario list loaded', async () => {
    await page.goto(`${base}/`);
    await page.waitForFunction(() => window.hdwa && window.hdwa.app.doc.world.obstacles.length > 0, null, { timeout: 30_000 });
    const names = await page.$$eval('#scenario-select option', (os) => os.map((o) => o.textContent));
    assert.ok(names.length >= 1, 'the scenario list is empty');
    if (names.includes('narrow-passage')) {
      assert.equal(await page.$eval('#scenario-select', (s) => s.selectedOptions[0].textContent), 'narrow-passage');
    }
    await shot('01-opened');
    // The short "aligned" map keeps the flights quick.
    if (names.includes('aligned')) {
      await page.selectOption('#scenario-select', { label: 'aligned' });
      await page.waitForFunction(() => window.hdwa.app.doc.world.obstacles.length === 3);
    }
  });

  it('draws a circle and a polygon, moves the start', async () => {
    const d0 = await doc();
    const n0 = d0.world.obstacles.length;
    const S = d0.start.position;
    const G = d0.goal.position;
    const along = (k, side) => {
      const dx = G[0] - S[0];
      const dy = G[1] - S[1];
      const L = Math.hypot(dx, dy);
      return [S[0] + dx * k - (dy / L) * side, S[1] + dy * k + (dx / L) * side];
    };

    // Circle: press at the centre, drag out the radius (eastward on screen).
    await page.click('[data-tool="circle"]');
    const c = along(0.35, 18);
    const cs = await toClient(c);
    const scale = await page.evaluate(() => window.hdwa.app.cam.scale);
    await drag(cs, [cs[0] + 6 * scale, cs[1]]);
    let d = await doc();
    assert.equal(d.world.obstacles.length, n0 + 1);
    const circle = d.world.obstacles[n0];
    assert.equal(circle.type, 'circle');
    assert.ok(Math.abs(circle.radius - 6) < 0.5, `circle radius ${circle.radius}`);
    assert.ok(Math.abs(circle.center[0] - c[0]) < 1 && Math.abs(circle.center[1] - c[1]) < 1);

    // Polygon: click four vertices, then the first one again to close it.
    await page.click('[data-tool="polygon"]');
    const p0 = along(0.7, -22);
    const verts = [[p0[0] - 6, p0[1] - 6], [p0[0] - 6, p0[1] + 6], [p0[0] + 4, p0[1] + 8], [p0[0] + 6, p0[1] - 4]];
    const vs = [];
    for (const v of verts) vs.push(await toClient(v));
    for (const v of vs) await clickAt(v);
    await clickAt(vs[0]);
    d = await doc();
    assert.equal(d.world.obstacles.length, n0 + 2);
    const poly = d.world.obstacles[n0 + 1];
    assert.equal(poly.type, 'polygon');
    assert.equal(poly.vertices.length, 4);

    // Move the start 8 m west with the select tool.
    await page.click('[data-tool="select"]');
    const s0 = await toClient(S);
    const s1 = await toClient([S[0], S[1] - 8]);
    await drag(s0, s1);
    d = await doc();
    assert.ok(Math.abs(d.start.position[1] - (S[1] - 8)) < 0.7, `start at ${d.start.position}`);
    assert.ok(Math.abs(d.start.position[0] - S[0]) < 0.7);

    // Undo and redo the move, with the keyboard.
    await page.keyboard.press('Control+z');
    d = await doc();
    assert.deepEqual(d.start.position, S);
    await page.keyboard.press('Control+y');
    d = await doc();
    assert.ok(Math.abs(d.start.position[1] - (S[1] - 8)) < 0.7);
    await shot('02-drawn');
  });

  it('flies the three modes and the hybrid one reaches the goal', async () => {
    for (const m of ['holonomic', 'nonholonomic', 'hybrid']) await page.check(`#mode-${m}`);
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
    const lengths = await page.evaluate(() => ['holonomic', 'nonholonomic', 'hybrid']
      .map((m) => window.hdwa.app.flights[m]?.reply?.trajectory?.length || 0));
    assert.ok(lengths.every((n) => n > 1), `trajectory lengths ${lengths}`);
    await page.waitForTimeout(1500); // let the playback run a little
    await shot('03-flown');
  });

  it('explains a command with the evaluation heat map', async () => {
    const pt = await page.evaluate(() => {
      const tr = window.hdwa.app.flights.hybrid.reply.trajectory;
      return tr[Math.floor(tr.length * 0.3)].position;
    });
    await page.click('[data-tool="select"]');
    await clickAt(await toClient(pt));
    await page.waitForFunction(() => /candidates admissible/.test(document.querySelector('#why-info').textContent)
      || document.querySelector('#why-error').textContent, null, { timeout: 60_000 });
    assert.equal(await page.textContent('#why-error'), '');
    const n = await page.evaluate(() => window.hdwa.app.why.reply.evaluation.length);
    assert.ok(n > 0, 'the evaluation is empty');
    // Step the lateral-speed slice with the keyboard, as a person would.
    if (!(await page.isDisabled('#vy-slice'))) {
      await page.focus('#vy-slice');
      await page.keyboard.press('ArrowRight');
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
    const pageTime = await page.evaluate(() => window.hdwa.app.flights.hybrid.reply.time);
    console.log(`exported request: ${body.outcome} in ${body.time} s (page: ${shown} in ${pageTime} s)`);
  });

  it('makes an obstacle move and shows it moving during playback', async () => {
    // The circle drawn above, selected with the select tool, gets a velocity in the panel.
    const d0 = await doc();
    const i = d0.world.obstacles.map((o) => o.type).lastIndexOf('circle');
    const circle = d0.world.obstacles[i];
    await page.click('[data-tool="select"]');
    await clickAt(await toClient(circle.center));
    await page.fill('input[data-sel="velocity-east"]', '-4');
    await page.press('input[data-sel="velocity-east"]', 'Enter');
    const moving = (await doc()).world.obstacles[i];
    assert.deepEqual(moving.velocity, [0, -4], `the obstacle: ${JSON.stringify(moving)}`);
    // Fly the hybrid mode alone: the request carries the velocity, the flight ends without a contact.
    for (const m of ['holonomic', 'nonholonomic']) await page.uncheck(`#mode-${m}`);
    await page.click('#btn-fly');
    await page.waitForFunction(() => {
      const c = document.querySelector('td[data-mode="hybrid"][data-field="outcome"]');
      return c && !/flying/.test(c.textContent);
    }, null, { timeout: FLY_TIMEOUT, polling: 250 });
    const outcome = (await page.textContent(outcomeCell('hybrid'))).trim();
    console.log('hybrid among a moving obstacle:', outcome);
    assert.ok(!['collided', 'error'].includes(outcome), `outcome ${outcome}`);
    // Scrub to t = 5 s: the canvas shows the circle 20 m west of where it started, and only a faint
    // outline where it was.
    if (await page.$eval('#btn-play', (b) => b.getAttribute('aria-pressed') === 'true')) await page.click('#btn-play');
    await page.$eval('#time-range', (r) => { r.value = '5'; r.dispatchEvent(new Event('input')); });
    const pixel = (p) => page.evaluate(([x, y]) => {
      const canvas = document.querySelector('#map');
      const r = canvas.getBoundingClientRect();
      const k = canvas.width / r.width;
      const d = canvas.getContext('2d').getImageData(Math.round((x - r.left) * k), Math.round((y - r.top) * k), 1, 1).data;
      return d[0] + d[1] + d[2];
    }, p);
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
    assert.equal((await doc()).world.obstacles[i].velocity, undefined);
    for (const m of ['holonomic', 'nonholonomic']) await page.check(`#mode-${m}`);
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
    await shot('07-error');
  });

  it('had no console error and no request off the machine', () => {
    assert.deepEqual(consoleErrors, []);
    assert.deepEqual(external, []);
  });
});
