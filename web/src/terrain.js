// The traversability layer: GET /api/terrain (docs/api.md) as RGBA texels for a
// ground-plane texture. Classes are one character per cell, row by row from (x0, y0):
// '0' unknown (transparent), '1' free, '2' risky, '3' blocked.

export const TERRAIN_COLORS = {
  1: [46, 204, 113, 150],   // free: green
  2: [241, 196, 15, 170],   // risky: yellow
  3: [231, 76, 60, 190],    // blocked: red
};

/**
 * Checks the grid against the contract and returns its texels.
 * @param {{nx:number, ny:number, cell_size:number, x0:number, y0:number, classes:string}} t
 * @returns {Uint8Array} nx*ny*4 RGBA bytes, texel (i, j) at (j*nx + i)*4 (row j = y0 + j*cell)
 */
export function terrainTexels(t) {
  const { nx, ny, classes } = t;
  if (!Number.isInteger(nx) || !Number.isInteger(ny) || nx < 0 || ny < 0) throw new Error('terrain: bad grid size');
  if (typeof classes !== 'string' || classes.length !== nx * ny) {
    throw new Error(`terrain: ${classes?.length} classes for a ${nx} x ${ny} grid`);
  }
  if (!(t.cell_size > 0)) throw new Error('terrain: bad cell size');
  const out = new Uint8Array(nx * ny * 4);
  for (let k = 0; k < classes.length; k++) {
    const c = TERRAIN_COLORS[classes.charCodeAt(k) - 48];
    if (c) out.set(c, k * 4);
  }
  return out;
}
