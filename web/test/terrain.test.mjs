import { test } from 'node:test';
import assert from 'node:assert/strict';
import { terrainTexels, TERRAIN_COLORS } from '../src/terrain.js';

test('terrain classes become texels row by row, unknown transparent', () => {
  const t = { nx: 3, ny: 2, cell_size: 0.05, x0: 0, y0: 0, classes: '012' + '300' };
  const px = terrainTexels(t);
  assert.equal(px.length, 3 * 2 * 4);
  assert.deepEqual([...px.slice(0, 4)], [0, 0, 0, 0]);
  assert.deepEqual([...px.slice(4, 8)], TERRAIN_COLORS[1]);
  assert.deepEqual([...px.slice(8, 12)], TERRAIN_COLORS[2]);
  assert.deepEqual([...px.slice(12, 16)], TERRAIN_COLORS[3]);  // cell (0, 1)
});

test('a grid that does not match its classes is refused', () => {
  assert.throws(() => terrainTexels({ nx: 3, ny: 2, cell_size: 0.05, classes: '0123' }), /6|grid/);
  assert.throws(() => terrainTexels({ nx: 1, ny: 1, cell_size: 0, classes: '1' }), /cell/);
});
