// Keeps a client's copy of the live map in step with the server, following the
// client protocol of the API: GET /api/scans (a consistent snapshot up to event S),
// then EventSource('/api/events?since=S'); after an error, reconnect with since = the
// last event id seen. Event ids are strictly increasing, so an id <= the last one
// applied is a replay we already have and is dropped: nothing missing, nothing twice.
//
// The sync does no drawing and no point fetching itself; it reports to handlers:
//   onScan(scan)            a scan is in the map for the first time {index, points, accepted, pose}
//   onPoses(poses, version) scans' poses changed [{index, pose}]
//   onStatus(status)        coalesced status figures from the `status` event
//   onDone()                mapping finished
//   onReset()               the server restarted (its event ids went back): forget everything
//   onConnection(state, detail)  'connecting' | 'live' | 'reconnecting' | 'done' | 'unauthorized' | 'stopped'

import { HttpError } from './api.js';

const EVENT_TYPES = ['scan', 'poses', 'status', 'done'];

export class LiveSync {
  /**
   * @param {object} opts
   * @param {import('./api.js').Api} opts.api
   * @param {object} opts.handlers
   * @param {Function} [opts.EventSourceImpl]  window.EventSource by default (injectable for tests)
   * @param {number[]} [opts.backoffMs]        reconnect delays, the last one repeats
   * @param {Function} [opts.setTimeout]
   */
  constructor({ api, handlers = {}, EventSourceImpl, backoffMs = [200, 500, 1000, 2000, 4000], setTimeout: st } = {}) {
    this.api = api;
    this.h = handlers;
    this.EventSourceImpl = EventSourceImpl ?? globalThis.EventSource;
    this.backoffMs = backoffMs;
    this.setTimeout = st ?? globalThis.setTimeout.bind(globalThis);
    this.es = null;
    this.lastId = null;        // id of the last event applied (the snapshot's seq at first)
    this.poseVersion = -1;
    this.known = new Set();    // scan indices already reported through onScan
    this.done = false;
    this.stopped = false;
    this.attempt = 0;
    this.timer = null;
    this.stats = { snapshots: 0, events: 0, replaysDropped: 0, reconnects: 0, resets: 0 };
  }

  async start() {
    this.stopped = false;
    this.emitConn('connecting');
    let snap;
    try {
      snap = await this.api.scans();
    } catch (err) {
      this.onFailure(err);
      return;
    }
    if (this.stopped) return;
    this.applySnapshot(snap);
    this.open();
  }

  stop() {
    this.stopped = true;
    if (this.timer) clearTimeout(this.timer);
    this.timer = null;
    this.closeStream();
    this.emitConn('stopped');
  }

  /** Drops the push channel as a network cut would, and goes through the reconnect path. */
  cut() {
    if (!this.es) return false;
    this.onFailure(new Error('connection cut'));
    return true;
  }

  applySnapshot(snap) {
    this.stats.snapshots++;
    const changed = [];
    for (const s of snap.scans ?? []) {
      if (this.known.has(s.index)) changed.push({ index: s.index, pose: s.pose });
      else this.addScan(s);
    }
    if (changed.length) this.h.onPoses?.(changed, snap.pose_version);
    this.lastId = Number(snap.seq ?? 0);
    if (snap.pose_version !== undefined) this.poseVersion = Number(snap.pose_version);
  }

  addScan(s) {
    this.known.add(s.index);
    this.h.onScan?.(s);
  }

  open() {
    if (this.stopped || this.done) return;
    const es = new this.EventSourceImpl(this.api.eventsUrl(this.lastId));
    this.es = es;
    es.onopen = () => {
      if (this.es !== es) return;
      this.attempt = 0;
      this.emitConn('live');
    };
    es.onerror = () => {
      if (this.es !== es) return;
      this.onFailure(new Error('event stream error'));
    };
    for (const type of EVENT_TYPES) {
      es.addEventListener(type, (ev) => {
        if (this.es === es) this.onEvent(type, ev);
      });
    }
  }

  onEvent(type, ev) {
    const id = Number(ev.lastEventId);
    if (Number.isFinite(id) && ev.lastEventId !== '' && this.lastId !== null && id <= this.lastId) {
      this.stats.replaysDropped++;
      return;
    }
    let data;
    try {
      data = ev.data ? JSON.parse(ev.data) : {};
    } catch (err) {
      console.warn(`rescuemap: bad ${type} event ${ev.lastEventId}:`, err);
      return;
    }
    if (Number.isFinite(id) && ev.lastEventId !== '') this.lastId = id;
    this.stats.events++;
    switch (type) {
      case 'scan':
        if (this.known.has(data.index)) this.h.onPoses?.([{ index: data.index, pose: data.pose }], this.poseVersion);
        else this.addScan(data);
        break;
      case 'poses': {
        const v = data.pose_version;
        if (v !== undefined && v <= this.poseVersion) break;
        if (v !== undefined) this.poseVersion = v;
        this.h.onPoses?.(data.poses ?? [], v);
        break;
      }
      case 'status':
        this.h.onStatus?.(data);
        break;
      case 'done':
        this.done = true;
        this.closeStream();
        this.h.onDone?.();
        this.emitConn('done');
        break;
    }
  }

  closeStream() {
    if (this.es) {
      this.es.onopen = null;
      this.es.onerror = null;
      this.es.close();
      this.es = null;
    }
  }

  onFailure(err) {
    this.closeStream();
    if (this.stopped || this.done) return;
    if (err instanceof HttpError && err.status === 401) {
      this.emitConn('unauthorized', 'the server wants an access token: open the viewer with ?token=TOKEN');
      return;
    }
    const delay = this.backoffMs[Math.min(this.attempt, this.backoffMs.length - 1)];
    this.attempt++;
    this.emitConn('reconnecting', `${err.message}; retry in ${delay} ms`);
    if (this.timer) clearTimeout(this.timer);
    this.timer = this.setTimeout(() => {
      this.timer = null;
      this.reconnect();
    }, delay);
  }

  async reconnect() {
    if (this.stopped || this.done) return;
    this.stats.reconnects++;
    if (this.lastId === null) {
      await this.start();
      return;
    }
    // A restarted server numbers its events from 1 again; since=lastId would then skip
    // everything. Its status tells the current seq: if it is behind us, start over.
    let status;
    try {
      status = await this.api.status();
    } catch (err) {
      this.onFailure(err);
      return;
    }
    if (this.stopped) return;
    if (status.seq !== undefined && Number(status.seq) < this.lastId) {
      this.stats.resets++;
      this.known.clear();
      this.lastId = null;
      this.poseVersion = -1;
      this.h.onReset?.();
      await this.start();
      return;
    }
    this.open();
  }

  emitConn(state, detail = '') {
    this.h.onConnection?.(state, detail);
  }
}
