// End-to-end test of the browser viewer (issue 7): starts `rescuemap serve` on a
// simulated run, drives headless Chromium (Debian's /usr/bin/chromium through
// playwright-core), waits until scans are shown, cuts the viewer's push channel
// mid-run, checks the status panel against GET /api/status and the viewer's scene
// against GET /api/scans (every accepted scan exactly once, at its current pose),
// screenshots the map and checks it is not blank, opens a late second viewer, and
// checks the access token is forwarded.
//
//   node --test tests/e2e/            (scripts/test_e2e.sh builds the viewer first)
// Environment:
//   RESCUEMAP_BIN     server binary (default build/release/apps/rescuemap/rescuemap)
//   E2E_SERVE_ARGS    arguments for `rescuemap serve` besides --port/--token (default: --pace max --max-scans 8;
//                     --web-root web/dist is added unless given)
//   E2E_MIN_SCANS     scans that must be shown before the mid-run cut (default 3)
//   E2E_TIMEOUT_S     how long the run may take to finish (default 600)
//   E2E_OUT           folder for screenshots (default build/e2e)
//   E2E_DOCS_SCREENSHOT=1  also write docs/img/viewer.png
//   E2E_SERVER=mock   development only: use tests/e2e/mock_server.mjs instead of the real server
//   CHROMIUM          browser binary (default /usr/bin/chromium)

import { test, after } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { createRequire } from 'node:module';
import { existsSync, mkdirSync, mkdtempSync, rmSync, writeFileSync, copyFileSync } from 'node:fs';
import { createServer } from 'node:net';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const root = resolve(here, '../..');
// The test's npm packages are the viewer's devDependencies (one lock file, one `npm ci`).
const requireWeb = createRequire(join(root, 'web/package.json'));
const { chromium } = requireWeb('playwright-core');
const { PNG } = requireWeb('pngjs');

const BIN = process.env.RESCUEMAP_BIN ?? join(root, 'build/release/apps/rescuemap/rescuemap');
const USE_MOCK = process.env.E2E_SERVER === 'mock';
const SERVE_ARGS = (process.env.E2E_SERVE_ARGS ?? '--pace max --max-scans 8').split(/\s+/).filter(Boolean);
const MIN_SCANS = Number(process.env.E2E_MIN_SCANS ?? 3);
const TIMEOUT_MS = Number(process.env.E2E_TIMEOUT_S ?? 600) * 1000;
const OUT = resolve(process.env.E2E_OUT ?? join(root, 'build/e2e'));
const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';
const BACKGROUND = [0x10, 0x14, 0x18]; // web/src/map_view.js BACKGROUND

mkdirSync(OUT, { recursive: true });
const cleanups = [];
after(async () => {
  for (const f of cleanups.reverse()) await f().catch(() => {});
});

// ---- helpers -------------------------------------------------------------------------

function freePort() {
  return new Promise((res, rej) => {
    const s = createServer();
    s.unref();
    s.on('error', rej);
    s.listen(0, '127.0.0.1', () => {
      const { port } = s.address();
      s.close(() => res(port));
    });
  });
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

async function waitFor(what, fn, timeoutMs, intervalMs = 200) {
  const t0 = Date.now();
  let last;
  for (;;) {
    try {
      last = await fn();
      if (last) return last;
    } catch (err) {
      last = err;
    }
    if (Date.now() - t0 > timeoutMs) throw new Error(`timed out after ${timeoutMs} ms waiting for ${what} (last: ${last})`);
    await sleep(intervalMs);
  }
}

/** Starts the server; resolves once GET /api/status answers. */
async function startServer({ token = '' } = {}) {
  const port = await freePort();
  let cmd, args;
  if (USE_MOCK) {
    cmd = process.execPath;
    args = [join(here, 'mock_server.mjs'), '--port', String(port), ...(token ? ['--token', token] : [])];
  } else {
    assert.ok(existsSync(BIN), `server binary ${BIN} is missing: build it first (scripts/build.sh release)`);
    cmd = BIN;
    args = ['serve', '--port', String(port), ...SERVE_ARGS, ...(token ? ['--token', token] : [])];
    if (!SERVE_ARGS.includes('--web-root')) args.push('--web-root', join(root, 'web/dist'));
  }
  const child = spawn(cmd, args, { cwd: root, stdio: ['ignore', 'pipe', 'pipe'] });
  let log = '';
  child.stdout.on('data', (d) => { log += d; });
  child.stderr.on('data', (d) => { log += d; });
  let exited = null;
  child.on('exit', (code, sig) => { exited = { code, sig }; });
  const stop = async () => {
    if (exited) return exited;
    child.kill('SIGTERM');
    const t0 = Date.now();
    while (!exited && Date.now() - t0 < 20000) await sleep(50);
    if (!exited) child.kill('SIGKILL');
    return exited;
  };
  cleanups.push(stop);
  const base = `http://127.0.0.1:${port}/`;
  const headers = token ? { Authorization: `Bearer ${token}` } : {};
  await waitFor(`${cmd} ${args.join(' ')} to answer on ${base}`, async () => {
    if (exited) throw new Error(`server exited early (${JSON.stringify(exited)}):\n${log}`);
    const r = await fetch(`${base}api/status`, { headers });
    return r.ok;
  }, 60000);
  const api = async (path) => {
    const r = await fetch(base + path, { headers });
    assert.equal(r.status, 200, `GET ${path}`);
    return r.json();
  };
  return { base, port, api, stop, log: () => log, child };
}

async function launchBrowser() {
  assert.ok(existsSync(CHROMIUM), `${CHROMIUM} is missing: scripts/install-deps.sh --test installs Debian's chromium`);
  // launchPersistentContext = a fresh --user-data-dir of our own (Playwright refuses it in args)
  const profile = mkdtempSync(join(tmpdir(), 'rescuemap-e2e-chromium-'));
  const ctx = await chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    viewport: { width: 1280, height: 800 },
    deviceScaleFactor: 1,
    args: [
      '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
      '--disable-component-update', '--disable-sync',
      // WebGL without a GPU: Chromium's software rasteriser (SwiftShader through ANGLE)
      '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
    ],
  });
  cleanups.push(async () => {
    await ctx.close();
    rmSync(profile, { recursive: true, force: true });
  });
  return ctx;
}

async function openViewer(ctx, url) {
  const page = await ctx.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(`pageerror: ${e.message}`));
  page.on('console', (m) => {
    if (m.type() === 'error' && !/favicon/.test(m.location()?.url ?? '')) errors.push(`console: ${m.text()}`);
  });
  await page.goto(url);
  await page.waitForFunction(() => globalThis.__rescuemap !== undefined, null, { timeout: 30000 });
  return { page, errors };
}

const statValue = (page, id) => page.$eval(`#${id}`, (el) => el.dataset.value);
const debugState = (page) => page.evaluate(() => globalThis.__rescuemap.debug());

/** Pixels of a PNG that differ from the map background by more than a small tolerance. */
function foregroundPixels(png) {
  let n = 0;
  for (let i = 0; i < png.data.length; i += 4) {
    const d = Math.abs(png.data[i] - BACKGROUND[0]) + Math.abs(png.data[i + 1] - BACKGROUND[1]) + Math.abs(png.data[i + 2] - BACKGROUND[2]);
    if (d > 24) n++;
  }
  return n;
}

function differingPixels(a, b) {
  assert.equal(a.data.length, b.data.length);
  let n = 0;
  for (let i = 0; i < a.data.length; i += 4) {
    const d = Math.abs(a.data[i] - b.data[i]) + Math.abs(a.data[i + 1] - b.data[i + 1]) + Math.abs(a.data[i + 2] - b.data[i + 2]);
    if (d > 24) n++;
  }
  return n;
}

async function mapShot(page, name) {
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  const buf = await page.locator('#map').screenshot({ path: join(OUT, name) });
  return PNG.sync.read(buf);
}

/** Panel and scene agree with the server's JSON once mapping is done. */
async function checkAgainstServer(page, server) {
  const status = await server.api('api/status');
  const snap = await server.api('api/scans');
  assert.equal(status.state, 'done');
  // the status panel shows the server's numbers
  assert.equal(await statValue(page, 'stat-state'), status.state);
  assert.equal(Number(await statValue(page, 'stat-scans')), status.scans);
  assert.equal(Number(await statValue(page, 'stat-points')), status.points);
  assert.equal(Number(await statValue(page, 'stat-rejected')), status.rejected);
  const shownScansText = await page.$eval('#stat-scans', (el) => el.textContent.replace(/[^0-9]/g, ''));
  assert.equal(Number(shownScansText), status.scans, 'formatted text matches too');
  if (status.timing) {
    assert.equal(Number(await statValue(page, 'stat-mean-ms')), status.timing.mean_ms);
    assert.equal(Number(await statValue(page, 'stat-last-ms')), status.timing.last_ms);
  }
  // per-scan RMSE and inlier share table: one row per report, same figures
  const rows = await page.$$eval('#scan-table-body tr', (trs) => trs.map((tr) => ({
    id: tr.id, rmse: tr.dataset.rmse, inlier: tr.dataset.inlierRatio, cls: tr.className,
  })));
  assert.equal(rows.length, status.scan_reports.length, 'one table row per scan report');
  for (const r of status.scan_reports) {
    const row = rows.find((x) => x.id === `scan-row-${r.index}`);
    assert.ok(row, `row for scan ${r.index}`);
    assert.equal(Number(row.rmse), r.rmse, `rmse of scan ${r.index}`);
    assert.equal(Number(row.inlier), r.inlier_ratio, `inlier ratio of scan ${r.index}`);
    assert.equal(row.cls, r.accepted === false ? 'rejected' : 'accepted');
  }
  // the scene: every accepted scan exactly once, with its current pose and all its points
  const accepted = snap.scans.filter((s) => s.accepted !== false);
  const dbg = await debugState(page);
  assert.equal(dbg.scanObjects, accepted.length, 'one THREE.Points per accepted scan');
  assert.deepEqual([...dbg.objectIndices].sort((a, b) => a - b), accepted.map((s) => s.index).sort((a, b) => a - b),
    'no scan missing, none twice');
  assert.equal(dbg.registered, snap.scans.length);
  assert.equal(dbg.loadedPoints, accepted.reduce((n, s) => n + s.points, 0));
  assert.equal(dbg.loadedPoints, status.points, 'status points = points of the scans shown');
  for (const s of snap.scans) assert.deepEqual(dbg.poses[s.index], s.pose, `pose of scan ${s.index} is the current one`);
  assert.deepEqual(dbg.failedFetches, []);
  assert.equal(Number(await statValue(page, 'view-scans')), accepted.length);
  return { status, snap, dbg };
}

// ---- the tests -----------------------------------------------------------------------

test('viewer maps a simulated run live, survives a cut push channel, and matches the server', { timeout: TIMEOUT_MS + 120000 }, async (t) => {
  const ctx = await launchBrowser(); // first: it takes seconds, the run should not be over by then
  const server = await startServer();
  const { page, errors } = await openViewer(ctx, server.base);

  // N scans shown while the run goes on
  await waitFor(`${MIN_SCANS} scans shown`, async () => Number(await statValue(page, 'view-scans')) >= MIN_SCANS, TIMEOUT_MS);
  const mid = await server.api('api/status');
  // cut the push channel as a dropped network would; the viewer reconnects with since = last id
  const cut = await page.evaluate(() => globalThis.__rescuemap.cut());
  const cutMidRun = cut && mid.state === 'mapping';
  t.diagnostic(`cut the event stream after ${mid.scans} scans (${cutMidRun ? 'mid-run' : 'after the run'})`);

  await waitFor('the run to finish and every scan to be loaded', async () => {
    if ((await statValue(page, 'stat-state')) !== 'done') return false;
    const snap = await server.api('api/scans');
    const dbg = await debugState(page);
    return dbg.pendingFetches === 0 && dbg.loadedScans === snap.scans.filter((s) => s.accepted !== false).length;
  }, TIMEOUT_MS, 250);
  // let the last GET /api/status refresh land (its seq is final once the run is done)
  await waitFor('panel to show the final status', async () => {
    const st = await server.api('api/status');
    return Number(await statValue(page, 'stat-seq')) === st.seq;
  }, 15000);

  const { status, dbg } = await checkAgainstServer(page, server);
  if (cutMidRun) {
    assert.ok(dbg.syncStats.reconnects >= 1, 'the viewer reconnected after the cut');
    assert.ok(dbg.syncStats.events > 0, 'live events arrived');
  } else {
    t.diagnostic('the run finished before the viewer showed enough scans: the cut was not mid-run');
  }
  assert.ok(status.scans >= MIN_SCANS, `the run has at least ${MIN_SCANS} scans`);
  t.diagnostic(`${status.scans} scans, ${status.points} points, ${status.rejected} rejected; viewer: ${JSON.stringify(dbg.syncStats)}, ${dbg.frames} frames`);

  // the map is drawn: screenshot the map area, compare against the points hidden
  const withPoints = await mapShot(page, 'viewer-orbit.png');
  const fg = foregroundPixels(withPoints);
  const area = withPoints.width * withPoints.height;
  t.diagnostic(`orbit view: ${fg} of ${area} map pixels not background`);
  assert.ok(fg > 0.02 * area, `map area is not blank (${fg} foreground pixels)`);
  await page.click('#show-points');
  const noPoints = await mapShot(page, 'viewer-no-points.png');
  await page.click('#show-points');
  const pointPixels = differingPixels(withPoints, noPoints);
  t.diagnostic(`${pointPixels} pixels are the point cloud`);
  assert.ok(pointPixels > 0.01 * area, `the point cloud covers part of the map (${pointPixels} pixels)`);

  // top view: orthographic from above, also not blank; colour by scan changes the picture
  await page.click('#btn-top');
  const top = await mapShot(page, 'viewer-top.png');
  assert.equal((await debugState(page)).view, 'top');
  assert.ok(foregroundPixels(top) > 0.02 * area, 'top view is not blank');
  await page.selectOption('#color-mode', 'scan');
  const topByScan = await mapShot(page, 'viewer-top-by-scan.png');
  assert.ok(differingPixels(top, topByScan) > 0.005 * area, 'colour by scan recolours the points');
  await page.selectOption('#color-mode', 'height');
  // decimation through drawRange: a quarter of the points drawn, none refetched
  await page.selectOption('#decimation', '0.25');
  const dec = await debugState(page);
  assert.ok(Math.abs(dec.drawnPoints - 0.25 * dec.loadedPoints) <= dec.scanObjects, `drawn ${dec.drawnPoints} ~ 1/4 of ${dec.loadedPoints}`);
  assert.equal(dec.loadedPoints, dbg.loadedPoints);
  await page.selectOption('#decimation', 'auto');
  if (!USE_MOCK) {
    // the terrain layer: the server's traversability grid (GET /api/terrain) drawn on the ground
    await page.check('#show-terrain');
    await waitFor('the terrain legend', async () => ((await page.textContent('#terrain-legend')) ?? '').includes('free'), 60000);
    const terr = await server.api('api/terrain');
    assert.equal(terr.classes.length, terr.nx * terr.ny, 'one class per cell');
    assert.ok(terr.counts.free > 0 && terr.counts.blocked > 0, `the arena has free and blocked cells (${JSON.stringify(terr.counts)})`);
    const withTerrain = await mapShot(page, 'viewer-top-terrain.png');
    t.diagnostic(`terrain: ${terr.nx} x ${terr.ny} cells, ${JSON.stringify(terr.counts)}`);
    assert.ok(differingPixels(top, withTerrain) > 0.005 * area, 'the terrain layer is drawn');
    await page.uncheck('#show-terrain');
  }
  await page.click('#btn-orbit');

  const shot = await page.screenshot({ path: join(OUT, 'viewer.png') });
  if (process.env.E2E_DOCS_SCREENSHOT === '1') {
    mkdirSync(join(root, 'docs/img'), { recursive: true });
    writeFileSync(join(root, 'docs/img/viewer.png'), shot);
  }

  // a viewer that connects late receives the whole map
  const late = await openViewer(ctx, server.base);
  await waitFor('the late viewer to load the map', async () => {
    const d = await debugState(late.page);
    const st = await server.api('api/status');
    return d.pendingFetches === 0 && d.loadedScans === dbg.loadedScans && Number(await statValue(late.page, 'stat-seq')) === st.seq;
  }, 60000);
  await checkAgainstServer(late.page, server);

  assert.deepEqual(errors, [], 'no errors in the page');
  assert.deepEqual(late.errors, [], 'no errors in the late page');
  const exit = await server.stop();
  if (!USE_MOCK) assert.equal(exit.code, 0, `server exits cleanly on SIGTERM (${JSON.stringify(exit)}):\n${server.log().slice(-2000)}`);
});

test('the access token from the page URL is forwarded on every request, the viewer\'s files included', { timeout: 180000 }, async () => {
  const token = 'e2e0123456789abcdef';
  const ctx = await launchBrowser();
  const server = await startServer({ token });
  const r = await fetch(`${server.base}api/status`);
  assert.equal(r.status, 401, 'the API refuses requests without the token');
  const denied = await ctx.newPage();
  const resp = await denied.goto(server.base);
  assert.equal(resp.status(), 401, 'the page itself needs the token');
  const ok = await openViewer(ctx, `${server.base}?token=${token}`);
  await waitFor('scans shown with the token', async () => Number(await statValue(ok.page, 'view-scans')) >= 1, 120000);
  const conn = await ok.page.$eval('#conn', (el) => el.dataset.state);
  assert.notEqual(conn, 'unauthorized');
  assert.ok(Number(await statValue(ok.page, 'stat-scans')) >= 1, 'status figures arrive with the token');
  assert.deepEqual(ok.errors, []);
  await server.stop();
});
