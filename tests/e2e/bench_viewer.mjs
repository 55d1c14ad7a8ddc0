#!/usr/bin/env node
// Viewer load benchmark (not part of the test suite): a mock run of big scans
// (default 14 scans, one rejected, x ~400 k points = ~5 M points) in headless Chromium; reports the
// time to load the map, JS heap, and the median frame time for each draw setting.
// Headless Chromium here renders with SwiftShader on the CPU, so frame times are a
// pessimistic bound (a laptop GPU is far faster); the ratios between settings and
// the fact that nothing grows per frame are what this measures.
//   node tests/e2e/bench_viewer.mjs [--scans 14] [--rays-az 3000] [--rays-el 170] [--frames 7]
import { createRequire } from 'node:module';
import { mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { startMock } from './mock_server.mjs';

const root = resolve(dirname(fileURLToPath(import.meta.url)), '../..');
const { chromium } = createRequire(join(root, 'web/package.json'))('playwright-core');
const arg = (name, def) => {
  const i = process.argv.indexOf(`--${name}`);
  return i > 0 ? Number(process.argv[i + 1]) : def;
};
const opts = {
  port: 0, host: '127.0.0.1', scans: arg('scans', 14), intervalMs: 1, token: '', raysAz: arg('rays-az', 3000),
  raysEl: arg('rays-el', 170), correctEvery: 0, dist: join(root, 'web/dist'),
};
const frames = arg('frames', 7);

const t0 = Date.now();
const mock = await startMock(opts);
console.log(`mock: ${opts.scans} scans cast in ${Date.now() - t0} ms`);
const profile = mkdtempSync(join(tmpdir(), 'rescuemap-bench-chromium-'));
const ctx = await chromium.launchPersistentContext(profile, {
  executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium', headless: true, viewport: { width: 1280, height: 800 },
  args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--enable-precise-memory-info'],
});
try {
  const page = await ctx.newPage();
  const tl = Date.now();
  await page.goto(`http://127.0.0.1:${mock.port}/`);
  await page.waitForFunction((n) => globalThis.__rescuemap?.debug().loadedScans === n, opts.scans - (opts.scans > 7 ? 1 : 0), { timeout: 600000, polling: 250 });
  const loadMs = Date.now() - tl;
  const r = await page.evaluate(async (nFrames) => {
    const v = globalThis.__rescuemap.view;
    const gl = v.renderer.getContext();
    const px = new Uint8Array(4);
    const out = { points: v.totalLoaded, scans: v.scanGroup.children.length, heapMB: performance.memory ? performance.memory.usedJSHeapSize / 2 ** 20 : null, settings: {} };
    for (const mode of ['1', 'auto', '0.25', '0.1']) {
      v.setDecimation(mode);
      const times = [];
      for (let i = 0; i < nFrames; i++) {
        v.orbit.rotateLeft(0.01); // a moving camera, as while the user orbits
        v.orbit.update();
        const t = performance.now();
        v.renderer.render(v.scene, v.camera);
        gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px); // wait until the frame is really drawn
        times.push(performance.now() - t);
      }
      times.sort((a, b) => a - b);
      out.settings[mode] = { drawn: v.drawnPoints(), medianMs: times[Math.floor(times.length / 2)] };
    }
    v.setDecimation('auto');
    return out;
  }, frames);
  console.log(`viewer: ${r.scans} scans, ${r.points} points loaded in ${loadMs} ms; JS heap ${r.heapMB?.toFixed(0)} MiB`);
  for (const [mode, x] of Object.entries(r.settings)) {
    console.log(`  draw=${mode.padEnd(5)} ${String(x.drawn).padStart(8)} points  median frame ${x.medianMs.toFixed(1)} ms (SwiftShader, CPU)`);
  }
} finally {
  await ctx.close();
  rmSync(profile, { recursive: true, force: true });
  mock.close();
}
