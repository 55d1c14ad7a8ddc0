// Decimation without reallocation: each scan's points are put into a pseudo-random
// order once, when they arrive, so that any prefix of the buffer is a uniform random
// subsample of the scan. Showing a fraction f of the map is then just
// geometry.setDrawRange(0, ceil(f * n)) — no refetch, no new buffers, no per-frame work.
// (Scanners deliver points scan line by scan line, so an unshuffled prefix would be
// one contiguous slab of the scan, not a thinned-out copy of all of it.)

/** Small fast PRNG (mulberry32); a fixed seed per scan keeps the order reproducible. */
export function mulberry32(seed) {
  let a = seed >>> 0;
  return function next() {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}

/** Fisher-Yates shuffle of xyz triplets in place. */
export function shuffleTriplets(xyz, seed) {
  const rand = mulberry32(seed);
  const n = Math.floor(xyz.length / 3);
  for (let i = n - 1; i > 0; i--) {
    const j = Math.floor(rand() * (i + 1));
    const a = 3 * i;
    const b = 3 * j;
    const x = xyz[a], y = xyz[a + 1], z = xyz[a + 2];
    xyz[a] = xyz[b]; xyz[a + 1] = xyz[b + 1]; xyz[a + 2] = xyz[b + 2];
    xyz[b] = x; xyz[b + 1] = y; xyz[b + 2] = z;
  }
  return xyz;
}

/** Number of points to draw of a scan with n points when showing fraction f (0 < f <= 1). */
export function drawCount(n, f) {
  if (f >= 1) return n;
  return Math.min(n, Math.ceil(n * f));
}

/**
 * Fraction of every scan to draw: a fixed one, or 'auto' that keeps the total under
 * a point budget (what keeps 5 million points fluid on a laptop GPU).
 */
export function drawFraction(mode, totalPoints, budget) {
  if (mode === 'auto') return totalPoints <= budget ? 1 : budget / totalPoints;
  const f = Number(mode);
  return f > 0 && f <= 1 ? f : 1;
}

/** Axis-aligned bounds of xyz triplets (in the scan's own frame), ignoring non-finite points. */
export function tripletBounds(xyz) {
  const min = [Infinity, Infinity, Infinity];
  const max = [-Infinity, -Infinity, -Infinity];
  for (let i = 0; i + 2 < xyz.length; i += 3) {
    const x = xyz[i], y = xyz[i + 1], z = xyz[i + 2];
    if (!(Number.isFinite(x) && Number.isFinite(y) && Number.isFinite(z))) continue;
    if (x < min[0]) min[0] = x; if (x > max[0]) max[0] = x;
    if (y < min[1]) min[1] = y; if (y > max[1]) max[1] = y;
    if (z < min[2]) min[2] = z; if (z > max[2]) max[2] = z;
  }
  return { min, max, empty: min[0] > max[0] };
}
