import { test } from 'node:test';
import assert from 'node:assert/strict';
import { PointLoader } from '../src/loader.js';
import { Api, HttpError } from '../src/api.js';

const tick = (ms = 5) => new Promise((r) => setTimeout(r, ms));

test('each scan is fetched once, at most `concurrency` at a time', async () => {
  let active = 0, maxActive = 0;
  const calls = [];
  const got = [];
  const loader = new PointLoader({
    concurrency: 2,
    fetchPoints: async (i) => {
      calls.push(i);
      active++; maxActive = Math.max(maxActive, active);
      await tick();
      active--;
      return new Float32Array([i, 0, 0]);
    },
    onPoints: (i, xyz) => got.push([i, xyz[0]]),
  });
  for (const i of [0, 1, 2, 3, 1, 0]) loader.enqueue(i);
  while (loader.pending) await tick();
  assert.deepEqual(calls, [0, 1, 2, 3]);
  assert.deepEqual(got.sort((a, b) => a[0] - b[0]), [[0, 0], [1, 1], [2, 2], [3, 3]]);
  assert.equal(maxActive, 2);
});

test('network errors are retried, 404 is not', async () => {
  const attempts = {};
  const errors = [];
  const loader = new PointLoader({
    retryMs: 1,
    fetchPoints: async (i) => {
      attempts[i] = (attempts[i] ?? 0) + 1;
      if (i === 1 && attempts[i] < 3) throw new TypeError('network');
      if (i === 2) throw new HttpError(404, 'x');
      return new Float32Array(3);
    },
    onPoints: () => {},
    onError: (i, e) => errors.push([i, e.status]),
  });
  loader.enqueue(1);
  loader.enqueue(2);
  for (let k = 0; k < 100 && (loader.pending || errors.length < 1 || attempts[1] < 3); k++) await tick();
  assert.equal(attempts[1], 3);
  assert.equal(attempts[2], 1);
  assert.deepEqual(errors, [[2, 404]]);
  assert.deepEqual([...loader.failed], [2]);
});

test('answers to requests made before a reset are dropped', async () => {
  const got = [];
  let release;
  const loader = new PointLoader({
    fetchPoints: () => new Promise((r) => { release = () => r(new Float32Array(3)); }),
    onPoints: (i) => got.push(i),
  });
  loader.enqueue(5);
  await tick();
  loader.reset();
  release();
  await tick();
  assert.deepEqual(got, []);
  assert.equal(loader.enqueue(5), true, 'after a reset the scan can be fetched again');
});

test('the token goes in a Bearer header for fetch and in the URL for EventSource', async () => {
  const seen = [];
  const api = new Api({
    base: 'http://robot:8080/?token=abc',
    token: 'abc',
    fetch: async (url, init) => {
      seen.push([url, init.headers.Authorization]);
      return new Response(new Float32Array([1, 2, 3]).buffer, { headers: { 'X-Point-Count': '1' } });
    },
  });
  const xyz = await api.points(7, 4);
  assert.deepEqual([...xyz], [1, 2, 3]);
  assert.deepEqual(seen, [['http://robot:8080/api/scans/7/points?stride=4', 'Bearer abc']]);
  assert.equal(api.eventsUrl(12), 'http://robot:8080/api/events?since=12&token=abc');
  const bare = new Api({ base: 'http://h/', fetch: async () => new Response('no', { status: 401 }) });
  await assert.rejects(bare.status(), (e) => e instanceof HttpError && e.status === 401);
  assert.equal(bare.eventsUrl(0), 'http://h/api/events?since=0');
});
