// The live sync protocol against a scripted server: snapshot, replay, reconnect,
// restart, token refusal — with a fake EventSource, no network.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { LiveSync } from '../src/sync.js';
import { HttpError } from '../src/api.js';

class FakeES {
  static all = [];
  constructor(url) {
    this.url = url;
    this.listeners = {};
    this.closed = false;
    FakeES.all.push(this);
  }
  addEventListener(type, fn) { (this.listeners[type] ??= []).push(fn); }
  close() { this.closed = true; }
  open() { this.onopen?.(); }
  emit(type, id, data) {
    for (const fn of this.listeners[type] ?? []) fn({ lastEventId: String(id), data: JSON.stringify(data) });
  }
  fail() { this.onerror?.(new Event('error')); }
}

const pose = (x) => [1, 0, 0, x, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];

function harness({ snapshot, status = { seq: 0 } }) {
  FakeES.all = [];
  const log = [];
  const timers = [];
  const server = { snapshot, status, scansCalls: 0 };
  const api = {
    scans: async () => {
      server.scansCalls++;
      if (server.scansError) throw server.scansError;
      return structuredClone(server.snapshot);
    },
    status: async () => {
      if (server.statusError) throw server.statusError;
      return structuredClone(server.status);
    },
    eventsUrl: (since) => `api/events?since=${since}`,
  };
  const sync = new LiveSync({
    api,
    EventSourceImpl: FakeES,
    backoffMs: [10],
    setTimeout: (fn, ms) => { timers.push({ fn, ms }); return timers.length; },
    handlers: {
      onScan: (s) => log.push(['scan', s.index, s.pose[3]]),
      onPoses: (p, v) => log.push(['poses', p.map((q) => [q.index, q.pose[3]]), v]),
      onStatus: (s) => log.push(['status', s.scans]),
      onDone: () => log.push(['done']),
      onReset: () => log.push(['reset']),
      onConnection: (state) => log.push(['conn', state]),
    },
  });
  const runTimers = async () => {
    while (timers.length) await timers.shift().fn();
  };
  return { sync, log, server, timers, runTimers, es: () => FakeES.all.at(-1) };
}

const only = (log, kind) => log.filter((e) => e[0] === kind);

test('snapshot first, then events after its seq; replays of older ids are dropped', async () => {
  const h = harness({ snapshot: { seq: 3, pose_version: 0, scans: [{ index: 0, points: 5, accepted: true, pose: pose(0) }, { index: 1, points: 5, accepted: true, pose: pose(1) }] } });
  await h.sync.start();
  assert.equal(h.es().url, 'api/events?since=3');
  h.es().open();
  h.es().emit('scan', 2, { index: 1, points: 5, accepted: true, pose: pose(1) }); // replay: already in the snapshot
  h.es().emit('scan', 4, { index: 2, points: 5, accepted: true, pose: pose(2) });
  h.es().emit('poses', 5, { pose_version: 1, poses: [{ index: 0, pose: pose(10) }] });
  h.es().emit('status', 6, { scans: 3 });
  assert.deepEqual(only(h.log, 'scan'), [['scan', 0, 0], ['scan', 1, 1], ['scan', 2, 2]]);
  assert.deepEqual(only(h.log, 'poses'), [['poses', [[0, 10]], 1]]);
  assert.deepEqual(only(h.log, 'status'), [['status', 3]]);
  assert.equal(h.sync.lastId, 6);
  assert.equal(h.sync.stats.replaysDropped, 1);
  assert.ok(h.log.some((e) => e[0] === 'conn' && e[1] === 'live'));
});

test('after a cut the sync reconnects with since = the last id and applies nothing twice', async () => {
  const h = harness({ snapshot: { seq: 1, pose_version: 0, scans: [{ index: 0, points: 5, accepted: true, pose: pose(0) }] }, status: { seq: 9 } });
  await h.sync.start();
  const first = h.es();
  first.emit('scan', 2, { index: 1, points: 5, accepted: true, pose: pose(1) });
  first.emit('scan', 3, { index: 2, points: 5, accepted: true, pose: pose(2) });
  assert.equal(h.sync.cut(), true);
  assert.equal(first.closed, true);
  first.emit('scan', 4, { index: 3, points: 5, accepted: true, pose: pose(3) }); // a closed stream is ignored
  assert.deepEqual(h.log.filter((e) => e[0] === 'conn').at(-1), ['conn', 'reconnecting']);
  await h.runTimers();
  const second = h.es();
  assert.notEqual(second, first);
  assert.equal(second.url, 'api/events?since=3');
  // the server replays from its log; ids <= 3 would be duplicates
  second.emit('scan', 3, { index: 2, points: 5, accepted: true, pose: pose(2) });
  second.emit('scan', 4, { index: 3, points: 5, accepted: true, pose: pose(3) });
  second.emit('poses', 7, { pose_version: 2, poses: [{ index: 1, pose: pose(11) }, { index: 3, pose: pose(13) }] });
  second.emit('poses', 8, { pose_version: 1, poses: [{ index: 1, pose: pose(99) }] }); // older version: ignored
  second.emit('done', 9, {});
  assert.deepEqual(only(h.log, 'scan').map((e) => e[1]), [0, 1, 2, 3]);
  assert.deepEqual(only(h.log, 'poses'), [['poses', [[1, 11], [3, 13]], 2]]);
  assert.deepEqual(only(h.log, 'done'), [['done']]);
  assert.equal(second.closed, true, 'done closes the stream');
  second.fail();
  assert.equal(h.timers.length, 0, 'no reconnect after done');
  assert.equal(h.sync.stats.reconnects, 1);
});

test('a scan event for a known scan only moves it', async () => {
  const h = harness({ snapshot: { seq: 1, scans: [{ index: 0, points: 5, accepted: true, pose: pose(0) }] } });
  await h.sync.start();
  h.es().emit('scan', 2, { index: 0, points: 5, accepted: true, pose: pose(5) });
  assert.deepEqual(only(h.log, 'scan'), [['scan', 0, 0]]);
  assert.deepEqual(only(h.log, 'poses'), [['poses', [[0, 5]], -1]]);
});

test('a restarted server (seq behind ours) resets the map and resyncs from a snapshot', async () => {
  const h = harness({ snapshot: { seq: 5, scans: [{ index: 0, points: 5, accepted: true, pose: pose(0) }] } });
  await h.sync.start();
  h.es().emit('scan', 6, { index: 1, points: 5, accepted: true, pose: pose(1) });
  h.server.status = { seq: 2 };
  h.server.snapshot = { seq: 2, scans: [{ index: 0, points: 7, accepted: true, pose: pose(0.5) }] };
  h.es().fail();
  await h.runTimers();
  assert.deepEqual(h.log.filter((e) => e[0] === 'reset'), [['reset']]);
  assert.deepEqual(only(h.log, 'scan'), [['scan', 0, 0], ['scan', 1, 1], ['scan', 0, 0.5]]);
  assert.equal(h.es().url, 'api/events?since=2');
  assert.equal(h.sync.stats.resets, 1);
});

test('a server that is down is retried; 401 stops with a message', async () => {
  const h = harness({ snapshot: { seq: 0, scans: [] } });
  h.server.scansError = new TypeError('fetch failed');
  await h.sync.start();
  assert.equal(h.timers.length, 1, 'retry scheduled');
  h.server.scansError = new HttpError(401, 'api/scans');
  await h.runTimers();
  assert.equal(h.timers.length, 0, 'no retry on 401');
  assert.deepEqual(h.log.filter((e) => e[0] === 'conn').at(-1), ['conn', 'unauthorized']);
  h.server.scansError = null;
  await h.sync.start();
  assert.equal(h.es().url, 'api/events?since=0');
});

test('malformed event data is skipped without advancing the last id', async () => {
  const h = harness({ snapshot: { seq: 1, scans: [] } });
  await h.sync.start();
  for (const fn of h.es().listeners.scan) fn({ lastEventId: '2', data: '{broken' });
  assert.equal(h.sync.lastId, 1);
  h.es().emit('scan', 2, { index: 4, points: 1, accepted: true, pose: pose(4) });
  assert.deepEqual(only(h.log, 'scan'), [['scan', 4, 4]]);
});
