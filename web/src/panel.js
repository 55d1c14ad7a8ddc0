// The side panel: the server's status figures (from GET /api/status) and the viewer's
// own counts. Each figure is an element with a stable id whose data-value attribute
// holds the raw number (the text is formatted for people); the end-to-end test reads them.

const $ = (id) => document.getElementById(id);

export function formatInt(n) {
  return Number(n).toLocaleString('en-US');
}

export function formatMs(x) {
  return x === undefined || x === null || !Number.isFinite(Number(x)) ? '–' : Number(x).toFixed(1);
}

function setStat(id, raw, text = String(raw)) {
  const el = $(id);
  if (!el) return;
  const v = String(raw);
  if (el.dataset.value !== v) {
    el.dataset.value = v;
    el.textContent = text;
  }
}

export class Panel {
  constructor() {
    this.rows = new Map(); // scan index -> <tr>
    this.tbody = $('scan-table-body');
  }

  showStatus(st) {
    setStat('stat-state', st.state ?? 'unknown');
    $('stat-state')?.setAttribute('data-state', st.state ?? 'unknown');
    setStat('stat-scans', st.scans ?? 0, formatInt(st.scans ?? 0));
    setStat('stat-points', st.points ?? 0, formatInt(st.points ?? 0));
    setStat('stat-rejected', st.rejected ?? 0, formatInt(st.rejected ?? 0));
    if (st.strategy !== undefined) setStat('stat-strategy', st.strategy);
    if (st.timing) {
      setStat('stat-last-ms', st.timing.last_ms ?? '', formatMs(st.timing.last_ms));
      setStat('stat-mean-ms', st.timing.mean_ms ?? '', formatMs(st.timing.mean_ms));
      setStat('stat-total-ms', st.timing.total_ms ?? '', formatMs(st.timing.total_ms));
    }
    if (st.seq !== undefined) setStat('stat-seq', st.seq);
    if (Array.isArray(st.scan_reports)) this.showReports(st.scan_reports);
  }

  /** Per-scan RMSE and inlier share; rows are added or updated, never rebuilt. */
  showReports(reports) {
    for (const r of reports) {
      let tr = this.rows.get(r.index);
      if (!tr) {
        tr = document.createElement('tr');
        tr.id = `scan-row-${r.index}`;
        for (let i = 0; i < 6; i++) tr.appendChild(document.createElement('td'));
        this.insertRow(r.index, tr);
      }
      const cells = tr.children;
      const acc = r.accepted !== false;
      tr.className = acc ? 'accepted' : 'rejected';
      tr.dataset.rmse = String(r.rmse ?? '');
      tr.dataset.inlierRatio = String(r.inlier_ratio ?? '');
      tr.title = acc ? '' : `rejected${r.reason ? ': ' + r.reason : ''}`;
      cells[0].textContent = String(r.index);
      cells[1].textContent = acc ? '✓' : '✗';
      cells[2].textContent = Number.isFinite(r.rmse) ? (r.rmse * 100).toFixed(2) : '–';
      cells[3].textContent = Number.isFinite(r.inlier_ratio) ? (r.inlier_ratio * 100).toFixed(1) : '–';
      cells[4].textContent = r.iterations ?? '–';
      cells[5].textContent = formatMs(r.time_ms);
    }
  }

  insertRow(index, tr) {
    // keep rows ordered by scan index; reports normally arrive in order, so this appends
    let before = null;
    let beforeIndex = Infinity;
    for (const [i, row] of this.rows) {
      if (i > index && i < beforeIndex) {
        before = row;
        beforeIndex = i;
      }
    }
    this.tbody.insertBefore(tr, before);
    this.rows.set(index, tr);
  }

  showViewer({ scans, points, drawn, fraction, frames }) {
    setStat('view-scans', scans, formatInt(scans));
    setStat('view-points', points, formatInt(points));
    setStat('view-drawn', drawn, `${formatInt(drawn)} (${(fraction * 100).toFixed(fraction < 0.1 ? 1 : 0)} %)`);
    setStat('view-frames', frames);
  }

  /** The terrain layer's cell counts (GET /api/terrain), or why there is none. */
  showTerrain(counts, problem) {
    const el = $('terrain-legend');
    if (!el) return;
    el.hidden = false;
    el.textContent = counts
      ? `terrain cells: ${formatInt(counts.free)} free (green) · ${formatInt(counts.risky)} risky (yellow) · ` +
        `${formatInt(counts.blocked)} blocked (red)`
      : `terrain: ${problem}`;
  }

  showConnection(state, detail) {
    const el = $('conn');
    if (!el) return;
    el.dataset.state = state;
    el.textContent = state;
    el.title = detail || '';
    const msg = $('message');
    if (msg) {
      msg.textContent = state === 'unauthorized' ? detail : '';
      msg.hidden = state !== 'unauthorized';
    }
  }

  clear() {
    for (const tr of this.rows.values()) tr.remove();
    this.rows.clear();
  }
}
