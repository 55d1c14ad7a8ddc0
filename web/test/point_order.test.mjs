import { test } from 'node:test';
import assert from 'node:assert/strict';
import { drawCount, drawFraction, mulberry32, shuffleTriplets, tripletBounds } from '../src/point_order.js';
import { decodePoints } from '../src/api.js';

test('shuffle keeps every triplet intact (a permutation) and is reproducible', () => {
  const n = 5000;
  const xyz = new Float32Array(3 * n);
  for (let i = 0; i < n; i++) xyz.set([i, i + 0.25, i + 0.5], 3 * i);
  const a = shuffleTriplets(xyz.slice(), 42);
  const b = shuffleTriplets(xyz.slice(), 42);
  const c = shuffleTriplets(xyz.slice(), 43);
  assert.deepEqual(a, b);
  assert.notDeepEqual(a, c);
  const seen = new Set();
  for (let i = 0; i < n; i++) {
    assert.equal(a[3 * i + 1], a[3 * i] + 0.25);
    assert.equal(a[3 * i + 2], a[3 * i] + 0.5);
    seen.add(a[3 * i]);
  }
  assert.equal(seen.size, n);
  let moved = 0;
  for (let i = 0; i < n; i++) if (a[3 * i] !== i) moved++;
  assert.ok(moved > 0.99 * n, `${moved} of ${n} moved`);
});

test('any prefix of the shuffled buffer is a uniform subsample (scan-line order gone)', () => {
  const n = 20000;
  const xyz = new Float32Array(3 * n);
  for (let i = 0; i < n; i++) xyz[3 * i] = i / n; // sorted, like consecutive scan lines
  shuffleTriplets(xyz, 7);
  for (const f of [0.01, 0.1, 0.25]) {
    const k = drawCount(n, f);
    const bins = new Array(10).fill(0);
    for (let i = 0; i < k; i++) bins[Math.min(9, Math.floor(xyz[3 * i] * 10))]++;
    for (const c of bins) assert.ok(Math.abs(c - k / 10) < 0.35 * (k / 10) + 10, `fraction ${f}: bins ${bins}`);
  }
});

test('draw counts and fractions', () => {
  assert.equal(drawCount(10, 1), 10);
  assert.equal(drawCount(10, 0.25), 3);
  assert.equal(drawCount(0, 0.5), 0);
  assert.equal(drawFraction('auto', 1_000_000, 2_000_000), 1);
  assert.equal(drawFraction('auto', 5_000_000, 2_000_000), 0.4);
  assert.equal(drawFraction('0.1', 5, 2), 0.1);
  assert.equal(drawFraction('7', 5, 2), 1);
  assert.equal(drawFraction('nonsense', 5, 2), 1);
});

test('bounds skip non-finite points', () => {
  const b = tripletBounds(new Float32Array([1, 2, 3, NaN, 0, 0, -1, 5, Infinity, -2, 4, 0]));
  assert.deepEqual(b.min, [-2, 2, 0]);
  assert.deepEqual(b.max, [1, 4, 3]);
  assert.equal(tripletBounds(new Float32Array()).empty, true);
});

test('mulberry32 stays in [0, 1)', () => {
  const r = mulberry32(1);
  for (let i = 0; i < 1000; i++) {
    const v = r();
    assert.ok(v >= 0 && v < 1);
  }
});

test('point buffers are checked against the API contract', () => {
  const buf = new Float32Array([1, 2, 3, 4, 5, 6]).buffer;
  assert.deepEqual([...decodePoints(buf, '2', 0)], [1, 2, 3, 4, 5, 6]);
  assert.deepEqual([...decodePoints(buf, null, 0)], [1, 2, 3, 4, 5, 6]);
  assert.throws(() => decodePoints(buf, '3', 4), /scan 4: X-Point-Count 3 but body holds 2 points/);
  assert.throws(() => decodePoints(new ArrayBuffer(13), null, 5), /scan 5: 13 bytes is not a multiple of 12/);
});
