// Client of the live map HTTP API (docs/viewer.md, pinned with `rescuemap serve`).
// Every request carries the access token from the page URL: fetch() sends it as a
// Bearer header, EventSource (which cannot set headers) as the `token` query parameter.

export class HttpError extends Error {
  constructor(status, url) {
    super(`HTTP ${status} for ${url}`);
    this.status = status;
    this.url = url;
  }
}

export class Api {
  /**
   * @param {object} opts
   * @param {string} [opts.base]   URL the API paths are resolved against (the page URL by default)
   * @param {string|null} [opts.token]  access token, or null when the server has none
   * @param {typeof fetch} [opts.fetch]  injectable for tests
   */
  constructor({ base, token = null, fetch: fetchImpl } = {}) {
    this.base = base ?? globalThis.location?.href ?? 'http://127.0.0.1/';
    this.token = token || null;
    this.fetchImpl = fetchImpl ?? globalThis.fetch.bind(globalThis);
  }

  /** Absolute URL of an API path such as "api/status"; `query` values are appended. */
  url(path, query = {}, withToken = false) {
    const u = new URL(path, this.base);
    for (const [k, v] of Object.entries(query)) {
      if (v !== undefined && v !== null) u.searchParams.set(k, String(v));
    }
    if (withToken && this.token) u.searchParams.set('token', this.token);
    return u.toString();
  }

  async get(path, query, init = {}) {
    const url = this.url(path, query);
    const headers = { ...(init.headers ?? {}) };
    if (this.token) headers.Authorization = `Bearer ${this.token}`;
    const res = await this.fetchImpl(url, { ...init, headers, cache: 'no-store' });
    if (!res.ok) throw new HttpError(res.status, url);
    return res;
  }

  async json(path, query, init) {
    return (await this.get(path, query, init)).json();
  }

  status(init) { return this.json('api/status', undefined, init); }
  scans(init) { return this.json('api/scans', undefined, init); }
  trajectory(init) { return this.json('api/trajectory', undefined, init); }
  terrain(init) { return this.json('api/terrain', undefined, init); }

  /**
   * One scan's points in its own frame: little-endian float32 x y z triplets.
   * @returns {Promise<Float32Array>}
   */
  async points(index, stride = 1, init) {
    const res = await this.get(`api/scans/${index}/points`, stride > 1 ? { stride } : {}, init);
    const buf = await res.arrayBuffer();
    return decodePoints(buf, res.headers.get('X-Point-Count'), index);
  }

  /** URL for EventSource; replays every event with id > since. */
  eventsUrl(since) {
    return this.url('api/events', { since }, true);
  }
}

/**
 * Checks the binary buffer against the API contract (n*12 bytes, X-Point-Count = n)
 * and views it as float32 triplets. The wire format is little-endian; every browser
 * platform we target is little-endian too, so the view needs no byte swapping, but
 * we refuse to run on a big-endian host instead of drawing garbage.
 */
export function decodePoints(buf, countHeader, index) {
  if (!LITTLE_ENDIAN) throw new Error('big-endian hosts are not supported');
  if (buf.byteLength % 12 !== 0) {
    throw new Error(`scan ${index}: ${buf.byteLength} bytes is not a multiple of 12 (x y z float32)`);
  }
  const n = buf.byteLength / 12;
  if (countHeader !== null && countHeader !== undefined && Number(countHeader) !== n) {
    throw new Error(`scan ${index}: X-Point-Count ${countHeader} but body holds ${n} points`);
  }
  return new Float32Array(buf);
}

const LITTLE_ENDIAN = new Uint8Array(new Uint32Array([1]).buffer)[0] === 1;
