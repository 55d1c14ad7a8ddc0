// rescuemap live viewer: wires the API client, the live sync, the point loader, the
// three.js map view and the side panel together. URL parameters:
//   token=T        access token, forwarded on every request
//   stride=k       fetch every k-th point of each scan (1 = all)
//   view=orbit|top, color=height|scan, size=px, draw=auto|1|0.5|0.25|0.1|0.05
//   preserve=1     keep the drawing buffer (lets a test read the canvas pixels)
//   terrain=1      show the traversability layer (GET /api/terrain)

import { Api } from './api.js';
import { LiveSync } from './sync.js';
import { PointLoader } from './loader.js';
import { MapView } from './map_view.js';
import { Panel } from './panel.js';
import { terrainTexels } from './terrain.js';

const params = new URLSearchParams(location.search);
const token = params.get('token');
const stride = Math.max(1, Math.min(1000, Number.parseInt(params.get('stride') ?? '1', 10) || 1));

const api = new Api({ token });
const panel = new Panel();
const view = new MapView(document.getElementById('map'), { preserveDrawingBuffer: params.get('preserve') === '1' });

const loader = new PointLoader({
  fetchPoints: (i) => api.points(i, stride),
  onPoints: (i, xyz) => {
    view.setScanPoints(i, xyz);
    scheduleViewerStats();
  },
});

// ---- status: the SSE `status` event is coalesced and small; the full figures (timing,
// per-scan reports) come from GET /api/status, fetched at most twice a second when
// something happened and every few seconds as a fallback while mapping.
let lastStatus = null;
let statusTimer = null;
let statusInFlight = false;
let statusAgain = false;

async function refreshStatus() {
  if (statusInFlight) {
    statusAgain = true;
    return;
  }
  statusInFlight = true;
  try {
    lastStatus = await api.status();
    panel.showStatus(lastStatus);
  } catch (err) {
    if (err.status === 401) panel.showConnection('unauthorized', 'the server wants an access token: open the viewer with ?token=TOKEN');
  } finally {
    statusInFlight = false;
    if (statusAgain) {
      statusAgain = false;
      scheduleStatus();
    }
  }
}

function scheduleStatus(now = false) {
  if (now) {
    clearTimeout(statusTimer);
    statusTimer = null;
    refreshStatus();
    return;
  }
  if (statusTimer) return;
  statusTimer = setTimeout(() => {
    statusTimer = null;
    refreshStatus();
  }, 500);
}

setInterval(() => {
  if (!lastStatus || lastStatus.state !== 'done') scheduleStatus();
}, 3000);

let statsPending = false;
function scheduleViewerStats() {
  if (statsPending) return;
  statsPending = true;
  requestAnimationFrame(() => {
    statsPending = false;
    let scans = 0;
    for (const s of view.scans.values()) if (s.points) scans++;
    panel.showViewer({ scans, points: view.totalLoaded, drawn: view.drawnPoints(), fraction: view.fraction, frames: view.frames });
  });
}

const sync = new LiveSync({
  api,
  handlers: {
    onScan: (s) => {
      view.addScan(s);
      if (s.accepted !== false) loader.enqueue(s.index);
      scheduleStatus();
    },
    onPoses: (poses) => {
      view.setPoses(poses);
    },
    onStatus: (st) => {
      panel.showStatus(st);
      scheduleStatus();
    },
    onDone: () => scheduleStatus(true),
    onReset: () => {
      loader.reset();
      view.clear();
      panel.clear();
      lastStatus = null;
      scheduleViewerStats();
    },
    onConnection: (state, detail) => panel.showConnection(state, detail),
  },
});

// ---- controls ------------------------------------------------------------------------
const $ = (id) => document.getElementById(id);

function selectView(v) {
  view.setView(v);
  $('btn-orbit').classList.toggle('active', v !== 'top');
  $('btn-top').classList.toggle('active', v === 'top');
}
$('btn-orbit').addEventListener('click', () => selectView('orbit'));
$('btn-top').addEventListener('click', () => selectView('top'));
$('btn-fit').addEventListener('click', () => view.resetFollow());

$('color-mode').addEventListener('change', (e) => view.setColorMode(e.target.value));
$('point-size').addEventListener('input', (e) => {
  view.setPointSize(Number(e.target.value));
  $('point-size-value').textContent = `${e.target.value} px`;
});
$('decimation').addEventListener('change', (e) => {
  view.setDecimation(e.target.value);
  scheduleViewerStats();
});
$('fetch-stride').value = String(stride);
$('fetch-stride').addEventListener('change', (e) => {
  // Points are fetched once per scan; another stride means fetching the map again.
  const u = new URL(location.href);
  u.searchParams.set('stride', e.target.value);
  location.assign(u.toString());
});
for (const what of ['points', 'trajectory', 'poses', 'grid']) {
  $(`show-${what}`).addEventListener('change', (e) => view.setVisible(what, e.target.checked));
}

// ---- terrain layer: GET /api/terrain while it is shown, every few seconds while mapping
// and once more when mapping is done (the server computes it when asked).
let terrainTimer = null;
let terrainSeq = -1;
async function refreshTerrain() {
  try {
    const t = await api.terrain();
    if (t.seq !== terrainSeq) {
      terrainSeq = t.seq;
      view.setTerrain(t, terrainTexels(t));
      panel.showTerrain(t.counts);
    }
  } catch (err) {
    panel.showTerrain(null, err.status === 404 ? 'off on this server' : String(err.message ?? err));
  }
}
$('show-terrain').addEventListener('change', (e) => {
  view.setVisible('terrain', e.target.checked);
  clearInterval(terrainTimer);
  terrainTimer = null;
  if (e.target.checked) {
    refreshTerrain();
    terrainTimer = setInterval(() => {
      if (!lastStatus || lastStatus.state !== 'done' || terrainSeq !== lastStatus.seq) refreshTerrain();
    }, 3000);
  }
});
if (params.get('terrain') === '1') {
  $('show-terrain').checked = true;
  $('show-terrain').dispatchEvent(new Event('change'));
}

function applyParam(id, value) {
  if (value === null) return;
  const el = $(id);
  el.value = value;
  el.dispatchEvent(new Event(el.tagName === 'INPUT' ? 'input' : 'change'));
}
applyParam('color-mode', params.get('color'));
applyParam('point-size', params.get('size'));
applyParam('decimation', params.get('draw'));
selectView(params.get('view') === 'top' ? 'top' : 'orbit');

// ---- test and debugging hooks ----------------------------------------------------------
globalThis.__rescuemap = {
  view,
  sync,
  loader,
  /** Cuts the push channel as a dropped network would; the sync reconnects with since=last id. */
  cut: () => sync.cut(),
  debug: () => ({
    scanObjects: view.scanGroup.children.length,
    objectIndices: view.scanGroup.children.map((o) => o.userData.index),
    registered: view.scans.size,
    loadedScans: [...view.scans.values()].filter((s) => s.points).length,
    loadedPoints: view.totalLoaded,
    drawnPoints: view.drawnPoints(),
    poses: Object.fromEntries([...view.scans.values()].map((s) => [s.index, s.pose])),
    pendingFetches: loader.pending,
    failedFetches: [...loader.failed],
    lastEventId: sync.lastId,
    syncStats: { ...sync.stats },
    frames: view.frames,
    view: view.view,
  }),
};

scheduleStatus(true);
sync.start();
