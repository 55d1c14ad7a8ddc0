#!/usr/bin/env node
// Development stand-in for `rescuemap serve`: serves web/dist and the live map API
// (docs/viewer.md) from a synthetic run, so the viewer and its browser test can be
// worked on without the C++ server. NOT used in CI: there the test runs the real server.
//
//   node tests/e2e/mock_server.mjs [--port 0] [--scans 40] [--interval-ms 300] [--token T]
//                                  [--rays-az 360] [--rays-el 40] [--dist web/dist]
// Prints "listening on http://127.0.0.1:PORT/" once ready.
//
// The synthetic arena: a walled 16 m x 10 m yard with boxes and inner walls, scanned by
// casting rays from a robot driving a loop. Published poses carry a growing odometry
// drift; every `--correct-every` scans a `poses` event moves the earlier scans back to
// the truth, as loop closing would, so pose updates visibly move scans.

import http from 'node:http';
import { createReadStream, statSync } from 'node:fs';
import { dirname, extname, join, normalize, resolve, sep } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));

function parseArgs(argv) {
  const o = {
    port: 0, scans: 40, intervalMs: 300, token: '', raysAz: 360, raysEl: 40, correctEvery: 10,
    dist: resolve(here, '../../web/dist'), host: '127.0.0.1',
  };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const v = () => argv[++i];
    if (a === '--port') o.port = Number(v());
    else if (a === '--scans') o.scans = Number(v());
    else if (a === '--interval-ms') o.intervalMs = Number(v());
    else if (a === '--token') o.token = v();
    else if (a === '--rays-az') o.raysAz = Number(v());
    else if (a === '--rays-el') o.raysEl = Number(v());
    else if (a === '--correct-every') o.correctEvery = Number(v());
    else if (a === '--dist') o.dist = resolve(v());
    else { console.error(`mock_server: unknown argument ${a}`); process.exit(2); }
  }
  return o;
}

// ---- the arena: axis-aligned boxes [xmin, ymin, zmin, xmax, ymax, zmax] in metres ----
const W = 16, H = 10, WALL = 0.2, WALL_H = 1.8;
const BOXES = [
  [-W / 2 - WALL, -H / 2 - WALL, 0, W / 2 + WALL, -H / 2, WALL_H],   // south wall
  [-W / 2 - WALL, H / 2, 0, W / 2 + WALL, H / 2 + WALL, WALL_H],     // north wall
  [-W / 2 - WALL, -H / 2, 0, -W / 2, H / 2, WALL_H],                  // west wall
  [W / 2, -H / 2, 0, W / 2 + WALL, H / 2, WALL_H],                    // east wall
  [-2, -1.5, 0, 2, -1.3, 1.2],                                        // inner wall
  [-2, 1.3, 0, 2, 1.5, 1.2],
  [-5.5, -0.6, 0, -4.5, 0.6, 0.8],                                    // boxes
  [4.5, -0.8, 0, 5.3, 0.4, 0.5],
  [5.5, 2.5, 0, 6.5, 3.5, 1.4],
  [-6.5, -3.8, 0, -5.8, -3.1, 0.3],
  [0.6, -4, 0, 1.2, -3.4, 0.6],                                       // a ramp-ish step
];
const FLOOR_Z = 0;
const MAX_RANGE = 12;

function castRay(ox, oy, oz, dx, dy, dz) {
  let best = MAX_RANGE;
  if (dz < -1e-9) {
    const t = (FLOOR_Z - oz) / dz;
    if (t > 0 && t < best) best = t;
  }
  for (const b of BOXES) {
    let t0 = 0, t1 = best;
    const o = [ox, oy, oz], d = [dx, dy, dz];
    let hit = true;
    for (let k = 0; k < 3; k++) {
      if (Math.abs(d[k]) < 1e-12) {
        if (o[k] < b[k] || o[k] > b[k + 3]) { hit = false; break; }
      } else {
        let ta = (b[k] - o[k]) / d[k], tb = (b[k + 3] - o[k]) / d[k];
        if (ta > tb) [ta, tb] = [tb, ta];
        if (ta > t0) t0 = ta;
        if (tb < t1) t1 = tb;
        if (t0 > t1) { hit = false; break; }
      }
    }
    if (hit && t0 > 1e-6 && t0 < best) best = t0;
  }
  return best < MAX_RANGE ? best : null;
}

// Robot path: a loop around the inner walls; scanner 0.5 m above the floor.
function truePose(i, n) {
  const a = (2 * Math.PI * i) / n;
  const x = 5.2 * Math.cos(a), y = 3.0 * Math.sin(a);
  const yaw = Math.atan2(3.0 * Math.cos(a), -5.2 * Math.sin(a));
  return { x, y, z: 0.5, yaw };
}

function poseMatrix({ x, y, z, yaw }) {
  const c = Math.cos(yaw), s = Math.sin(yaw);
  return [c, -s, 0, x, s, c, 0, y, 0, 0, 1, z, 0, 0, 0, 1];
}

function drifted(p, i) {
  // odometry drift that grows with distance travelled
  return { x: p.x + 0.02 * i, y: p.y - 0.012 * i, z: p.z, yaw: p.yaw + 0.004 * i };
}

// Deterministic noise for reproducible scans.
function rng(seed) {
  let a = seed >>> 0;
  return () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = Math.imul(a ^ (a >>> 15), a | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}

function makeScan(i, opts) {
  const p = truePose(i, opts.scans);
  const rand = rng(1000 + i);
  const pts = [];
  const c = Math.cos(p.yaw), s = Math.sin(p.yaw);
  for (let e = 0; e < opts.raysEl; e++) {
    const el = (-40 + (70 * e) / (opts.raysEl - 1)) * (Math.PI / 180);
    for (let k = 0; k < opts.raysAz; k++) {
      const az = (2 * Math.PI * k) / opts.raysAz;
      // ray in the scan frame, then rotated into the map for casting
      const lx = Math.cos(el) * Math.cos(az), ly = Math.cos(el) * Math.sin(az), lz = Math.sin(el);
      const dx = c * lx - s * ly, dy = s * lx + c * ly;
      const r = castRay(p.x, p.y, p.z, dx, dy, lz);
      if (r === null) continue;
      const rr = r + (rand() - 0.5) * 0.01;
      pts.push(lx * rr, ly * rr, lz * rr);
    }
  }
  return { index: i, pose: p, xyz: new Float32Array(pts) };
}

export function startMock(opts) {
  const state = {
    seq: 0, poseVersion: 0, scans: [], events: [], done: false, rejected: 0, reports: [],
    totalMs: 0, lastMs: 0, clients: new Set(), statusDirty: false,
  };

  function push(type, data) {
    const ev = { id: ++state.seq, type, data: JSON.stringify(data) };
    state.events.push(ev);
    for (const res of state.clients) writeEvent(res, ev);
  }
  function writeEvent(res, ev) {
    res.write(`id: ${ev.id}\nevent: ${ev.type}\ndata: ${ev.data}\n\n`);
  }
  const pointsInMap = () => state.scans.filter((s) => s.accepted).reduce((n, s) => n + s.xyz.length / 3, 0);
  const shortStatus = () => ({ state: state.done ? 'done' : 'mapping', scans: state.scans.length, points: pointsInMap(), rejected: state.rejected });

  // Scans are cast up front so that serving never waits on the ray caster.
  const cast = Array.from({ length: opts.scans }, (_, i) => {
    const t0 = performance.now();
    const sc = makeScan(i, opts);
    sc.ms = performance.now() - t0;
    return sc;
  });
  let next = 0;
  const timer = setInterval(() => {
    if (next >= opts.scans) {
      clearInterval(timer);
      state.done = true;
      push('status', shortStatus());
      push('done', {});
      return;
    }
    const sc = cast[next];
    const accepted = next !== 7; // one rejected scan, as the mapper's rules would
    const ms = sc.ms;
    const published = next === 0 ? sc.pose : drifted(sc.pose, next);
    const rec = { index: next, accepted, xyz: sc.xyz, pose: poseMatrix(published), truth: poseMatrix(sc.pose) };
    state.scans.push(rec);
    if (!accepted) state.rejected++;
    state.lastMs = ms;
    state.totalMs += ms;
    state.reports.push({
      index: next, accepted, reason: accepted ? '' : 'rmse above limit', iterations: 10 + (next % 7),
      rmse: 0.01 + 0.002 * (next % 5), inlier_ratio: accepted ? 0.9 - 0.01 * (next % 4) : 0.3,
      time_ms: ms, points: sc.xyz.length / 3,
    });
    push('scan', { index: rec.index, points: rec.xyz.length / 3, accepted, pose: rec.pose });
    if (opts.correctEvery > 0 && (next + 1) % opts.correctEvery === 0) {
      state.poseVersion++;
      const poses = [];
      for (const s of state.scans) {
        s.pose = s.truth;
        poses.push({ index: s.index, pose: s.pose });
      }
      push('poses', { pose_version: state.poseVersion, poses });
    }
    state.statusDirty = true;
    next++;
  }, opts.intervalMs);

  // status events coalesced: at most four a second
  const statusTimer = setInterval(() => {
    if (state.statusDirty && !state.done) {
      state.statusDirty = false;
      push('status', shortStatus());
    }
  }, 250);
  const pingTimer = setInterval(() => {
    for (const res of state.clients) res.write(': ping\n\n');
  }, 10000);

  const MIME = { '.html': 'text/html; charset=utf-8', '.js': 'text/javascript; charset=utf-8', '.css': 'text/css; charset=utf-8', '.map': 'application/json', '.txt': 'text/plain; charset=utf-8' };

  function json(res, obj) {
    const body = JSON.stringify(obj);
    res.writeHead(200, { 'Content-Type': 'application/json', 'Cache-Control': 'no-store' });
    res.end(body);
  }

  const server = http.createServer((req, res) => {
    const url = new URL(req.url, 'http://x');
    const path = url.pathname;
    if (opts.token) { // like the real server: every path, the viewer's files too
      const auth = req.headers.authorization ?? '';
      if (auth !== `Bearer ${opts.token}` && url.searchParams.get('token') !== opts.token) {
        res.writeHead(401, { 'Content-Type': 'text/plain' });
        res.end('unauthorized\n');
        return;
      }
    }
    if (path === '/api/status') {
      return json(res, {
        ...shortStatus(), strategy: 'metascan', seq: state.seq, pose_version: state.poseVersion,
        timing: { last_ms: state.lastMs, mean_ms: state.scans.length ? state.totalMs / state.scans.length : 0, total_ms: state.totalMs },
        scan_reports: state.reports,
      });
    }
    if (path === '/api/scans') {
      return json(res, {
        seq: state.seq, pose_version: state.poseVersion,
        scans: state.scans.map((s) => ({ index: s.index, points: s.xyz.length / 3, accepted: s.accepted, pose: s.pose })),
      });
    }
    if (path === '/api/trajectory') {
      return json(res, { poses: state.scans.map((s) => ({ index: s.index, pose: s.pose })) });
    }
    const m = path.match(/^\/api\/scans\/(\d+)\/points$/);
    if (m) {
      const s = state.scans[Number(m[1])];
      if (!s) { res.writeHead(404); res.end('no such scan\n'); return; }
      const stride = Math.max(1, Number(url.searchParams.get('stride') ?? 1) | 0);
      let xyz = s.xyz;
      if (stride > 1) {
        const n = Math.ceil(xyz.length / 3 / stride);
        const out = new Float32Array(n * 3);
        for (let i = 0; i < n; i++) out.set(xyz.subarray(3 * i * stride, 3 * i * stride + 3), 3 * i);
        xyz = out;
      }
      res.writeHead(200, { 'Content-Type': 'application/octet-stream', 'X-Point-Count': String(xyz.length / 3), 'Cache-Control': 'no-store' });
      res.end(Buffer.from(xyz.buffer, xyz.byteOffset, xyz.byteLength));
      return;
    }
    if (path === '/api/events') {
      const since = Number(url.searchParams.get('since') ?? req.headers['last-event-id'] ?? 0) || 0;
      res.writeHead(200, { 'Content-Type': 'text/event-stream', 'Cache-Control': 'no-store', Connection: 'keep-alive' });
      res.write(': hello\n\n');
      for (const ev of state.events) if (ev.id > since) writeEvent(res, ev);
      state.clients.add(res);
      req.on('close', () => state.clients.delete(res));
      return;
    }
    if (path.startsWith('/api/')) { res.writeHead(404); res.end('unknown API path\n'); return; }
    // static files, no traversal
    let rel = decodeURIComponent(path);
    if (rel === '/' || rel === '') rel = '/index.html';
    const file = normalize(join(opts.dist, rel));
    if (!file.startsWith(opts.dist + sep)) { res.writeHead(400); res.end('bad path\n'); return; }
    try {
      if (!statSync(file).isFile()) throw new Error('not a file');
    } catch {
      res.writeHead(404); res.end('not found\n'); return;
    }
    res.writeHead(200, { 'Content-Type': MIME[extname(file)] ?? 'application/octet-stream' });
    createReadStream(file).pipe(res);
  });

  return new Promise((resolveListen) => {
    server.listen(opts.port, opts.host, () => {
      const close = () => {
        clearInterval(timer); clearInterval(statusTimer); clearInterval(pingTimer);
        for (const r of state.clients) r.end();
        server.close();
      };
      resolveListen({ port: server.address().port, close, state });
    });
  });
}

if (process.argv[1] && resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  const opts = parseArgs(process.argv.slice(2));
  const { port, close } = await startMock(opts);
  console.log(`listening on http://${opts.host}:${port}/${opts.token ? `?token=${opts.token}` : ''}`);
  for (const sig of ['SIGINT', 'SIGTERM']) process.on(sig, () => { close(); process.exit(0); });
}
