// The flight-log panel. The log is read, parsed and fused in a Web Worker (log_worker.js, the
// same Rust core), so a big log never freezes the page; this thread only draws the figures it
// sends back (LogView). A new read runs in the spare worker and replaces the loaded log only when
// it succeeds: cancelling it, or a file that cannot be read, leaves the previous log on screen.
import { LogView } from './pkg/altfuse.js';
import { $, el, fmt, dpr, clone, errorMessage, sizeCanvases, download, buildFigure } from './dom.js';
import { createPhotoPanel } from './photo_panel.js';

const MB = (b) => `${(b / 1048576).toFixed(b < 10485760 ? 1 : 0)} MB`;

// The panel for `spec` (pageSpec()). `wasmModule` is the compiled module the workers start from
// (they fetch nothing); `controls` holds the parameters; `hooks` records for the tests.
export function createLogPanel(spec, { wasmModule, controls, hooks }) {
  let logView = null;    // LogView: draws the worker's figures, maps pixels to times
  let logWorker = null;  // the worker holding the loaded log
  let spareWorker = null; // a ready worker for the next read
  let loading = null;    // a read in progress: {worker, cancel}
  let logLoaded = false;
  let recognised = '';   // what the reader found, kept above the fusion summary
  let logRequests = 0;   // requests to a log worker not yet answered
  let logFusing = false; // a fuse is in flight ...
  let logAgain = false;  // ... and another was asked for meanwhile (only the latest runs)
  let reqId = 0;
  let hoverInFlight = false;
  let memoryBytes = null; // the last worker's wasm memory
  const photos = createPhotoPanel({ hooks }); // the Photos section, refreshed after every fuse

  // A log worker, started with the page's compiled module.
  function spawnWorker() {
    const w = new Worker('./log_worker.js', { type: 'module' });
    w.ready = ask(w, 'init', { module: wasmModule });
    return w;
  }

  // One request to a worker; resolves with its value, rejects with its error message.
  function ask(worker, op, args = {}, onProgress = null) {
    const id = ++reqId;
    logRequests += 1;
    return new Promise((resolve, reject) => {
      const done = () => { worker.removeEventListener('message', onMessage); worker.removeEventListener('error', onError); logRequests -= 1; };
      const onMessage = (e) => {
        const m = e.data;
        if (m.id !== id) return;
        if (m.progress) { if (onProgress) onProgress(m.progress); return; }
        done();
        if (m.memory) { memoryBytes = m.memory; hooks.record({ logMemoryBytes: m.memory }); }
        if (m.ok) resolve(m.value); else reject(new Error(m.error));
      };
      const onError = (e) => { done(); e.preventDefault(); reject(new Error(e.message || 'the log reader stopped')); };
      worker.addEventListener('message', onMessage);
      worker.addEventListener('error', onError);
      worker.postMessage({ id, op, ...args });
    });
  }

  function logStatus(msg, isError = false) {
    const st = $('log-status');
    st.textContent = msg;
    st.classList.toggle('error', isError);
  }

  function showProgress(on, value = 0, text = '') {
    $('log-progress-row').hidden = !on;
    $('log-progress').value = value;
    $('log-progress-text').textContent = text;
  }

  async function loadFiles(fileList) {
    const files = [...fileList];
    if (!files.length) return;
    if (loading) loading.cancel();
    // The read runs in the spare worker; the loaded log stays in its own until this one succeeds.
    const worker = spareWorker || spawnWorker();
    spareWorker = null;
    let cancel;
    const cancelled = new Promise((_, reject) => { cancel = () => reject(new Error('cancelled')); });
    const me = { worker, cancel };
    loading = me;
    const total = files.reduce((n, f) => n + f.size, 0);
    // The status line keeps describing the loaded log until the new one replaces it.
    showProgress(true, 0, `reading ${files.length} file(s), ${MB(total)}…`);
    const t0 = performance.now();
    let firstProgressAt = null; // the worker has the files and starts reading them
    const onProgress = (p) => {
      firstProgressAt ??= performance.now();
      showProgress(true, 0.95 * p.done / Math.max(p.total, 1),
        `reading and parsing ${p.file}, ${MB(p.size)} (file ${p.index + 1} of ${p.count}; ${MB(p.done)} of ${MB(p.total)} done)`);
    };
    try {
      const res = await Promise.race([ask(worker, 'load', { files, map: $('log-map').value.trim() }, onProgress), cancelled]);
      showProgress(true, 0.95, 'fusing…');
      // The new log is read: it replaces the old one, whose worker becomes the spare.
      const old = logWorker;
      logWorker = worker;
      loading = null;
      if (old) { spareWorker = old; ask(old, 'clear').catch(() => {}); }
      showReport(res.report, true);
      const t1 = performance.now();
      const r = await fuseLog(t1);
      const t2 = performance.now();
      firstProgressAt ??= t1;
      hooks.record({ lastLoad: { bytes: res.bytes, handOffMs: firstProgressAt - t0, readParseFuseDrawMs: t2 - firstProgressAt, readMs: t1 - firstProgressAt, blockReadMs: res.blockReadMs, workerReadMs: res.readMs, fuseRoundTripMs: t2 - t1, fuseMs: r ? r.fuseMs : null, drawMs: r ? r.drawMs : null, wasmMemoryBytes: memoryBytes } });
    } catch (e) {
      // A newer read that replaced this one speaks for itself.
      const superseded = loading !== null && loading !== me;
      if (loading === me) loading = null;
      if (worker !== logWorker) {
        if (e.message === 'cancelled') {
          // The worker is still busy inside the parse: stop it, and start the next spare now.
          worker.terminate();
          if (!spareWorker) spareWorker = spawnWorker();
        } else if (!spareWorker) {
          spareWorker = worker; // it failed to read, but works: it is the next spare
          ask(worker, 'clear').catch(() => {});
        } else {
          worker.terminate();
        }
      }
      if (superseded) { /* nothing to say */ } else if (e.message === 'cancelled') logStatus(`Reading cancelled; ${logLoaded ? 'the previous log stays' : 'no log is loaded'}.`);
      else logStatus(`Could not read the log: ${e.message}`, true);
    } finally {
      if (!loading) showProgress(false);
    }
  }

  // Shows what the reader recognised (after a new read, or a re-read with another column map).
  function showReport(rep, rebuildMapping) {
    if (rebuildMapping) buildMapping(rep);
    logLoaded = true;
    $('log-report').textContent = rep.report;
    $('log-report').hidden = false;
    $('log-tools').hidden = false;
    $('log-zoom-hint').hidden = false;
    recognised = `${rep.files.length} file(s): ${rep.gps} GPS, ${rep.baro} baro, ${rep.accel} accelerometer, ${rep.reference} autopilot estimate(s)${rep.attitude ? ', attitude' : ''}` + (rep.warnings.length ? ` · ${rep.warnings.length} warning(s), see the report` : '');
    logStatus(recognised);
    sizeCanvases();
  }

  // Reads the loaded files again (another column map); on error the log on screen stays.
  async function rereadLog(rebuildMapping) {
    if (!logWorker || !logLoaded) return;
    try {
      const { report } = await ask(logWorker, 'read', { map: $('log-map').value.trim() });
      showReport(report, rebuildMapping);
      run(performance.now());
    } catch (e) {
      logStatus(`Could not read the log${rebuildMapping ? '' : ' with this mapping'}: ${e.message}`, true);
    }
  }

  // The column-mapping panel: one row per column of each generic table (its `headers`, split by
  // the reader itself, so `;` and tab tables list their real columns), with a role list and a
  // unit list from pageSpec(); the choices become the `column=role:unit` map (the text the CLI
  // takes with --map).
  function buildMapping(rep) {
    const generic = rep.files.filter((f) => f.format === 'Generic' && f.headers.length);
    const body = $('log-mapping-body');
    body.replaceChildren();
    $('log-mapping').hidden = generic.length === 0;
    for (const f of generic) {
      const used = new Map(f.columns.map(([col, usedAs, unit]) => [col, { role: usedAs.split(' ')[0], unit }]));
      const table = el('table', { 'aria-label': `columns of ${f.name}` });
      table.append(el('caption', { text: f.name }));
      table.append(el('tr', {}, el('th', { text: 'column' }), el('th', { text: 'role' }), el('th', { text: 'unit' })));
      for (const h of f.headers) {
        const u = used.get(h);
        const role = el('select', { 'aria-label': `role of column ${h}`, 'data-col': h, 'data-initial': u && spec.roles.includes(u.role) ? u.role : '' });
        role.append(el('option', { value: '', text: u ? `${u.role} (as read)` : 'not used' }));
        for (const r of spec.roles) role.append(el('option', { value: r, text: r }));
        const unit = el('select', { 'aria-label': `unit of column ${h}`, 'data-col': h });
        unit.append(el('option', { value: '', text: u ? `${u.unit} (as read)` : 'auto' }));
        for (const x of spec.units) unit.append(el('option', { value: x, text: x }));
        role.addEventListener('change', applyMapping);
        unit.addEventListener('change', applyMapping);
        table.append(el('tr', {}, el('td', { text: h }), el('td', {}, role), el('td', {}, unit)));
      }
      body.append(table);
    }
  }

  function applyMapping() {
    const rows = [...$('log-mapping-body').querySelectorAll('tr')].filter((tr) => tr.querySelector('select'));
    const parts = [];
    for (const tr of rows) {
      const [role, unit] = tr.querySelectorAll('select');
      const col = role.dataset.col;
      const r = role.value || role.dataset.initial;
      if (!role.value && !unit.value) continue; // untouched: the reader's own guess stands
      if (!r) continue;                          // a unit without a role has nothing to apply to
      parts.push(unit.value ? `${col}=${r}:${unit.value}` : `${col}=${r}`);
    }
    $('log-map').value = parts.join(', ');
    rereadLog(false);
  }

  // The sliders' parameters with the panel's own gate.
  function logParams() {
    const p = clone(controls.params());
    p.fusion = p.fusion || {};
    const v = Number($('log-gate').value);
    p.fusion.gateSigma = $('log-gate-on').checked ? v : null;
    p.fusion.heightRef = $('log-height-ref').value;
    p.fusion.noiseFromLog = $('log-noise-from-log').checked;
    return p;
  }

  // Re-fuses the loaded log with the sliders' parameters and draws the result. While a fuse is in
  // flight, further requests collapse into one that runs when it returns.
  function run(startedAt) {
    if (!logWorker || !logLoaded) return;
    if (logFusing) { logAgain = true; return; }
    fuseLog(startedAt);
  }

  async function fuseLog(startedAt) {
    logFusing = true;
    try {
      const asked = performance.now();
      const params = logParams();
      const r = await ask(logWorker, 'fuse', { params, widths: logView.widths() });
      r.params = params; // what was fused with (the page tests pass it to the CLI)
      r.answerMs = performance.now() - asked;
      r.drawMs = logView.draw(r.figures.figures, r.figures.points, dpr());
      delete r.figures;
      controls.clearErrors();
      const s = r.summary;
      const sensors = r.sensors.map((x) => `${x.name}: ${x.accepted}/${x.measurements} used${x.rejected ? `, ${x.rejected} gated` : ''}${x.accepted ? `, NIS ${fmt(x.meanNis)}` : ''}${x.innovationLag1 == null ? '' : `, lag-1 ${x.innovationLag1.toFixed(2)}`}`).join(' · ');
      const noise = s.noise.length
        ? s.noise.map((n) => `${n.parameter} ${fmt(n.value)} ${n.unit} (${n.source})`).join(' · ')
        : 'the sliders\' values';
      // The photo table of this fusion (null: the log has no camera triggers).
      try { photos.show(await ask(logWorker, 'photos')); } catch (e) { photos.failed(errorMessage(e)); }
      const rf = s.rangefinder;
      const range = rf ? ` · rangefinder ${rf.name} (${rf.fusedIn}): ${rf.accepted}/${rf.measurements} used, mean NIS ${fmt(rf.meanNis)}, noise ${rf.noiseSource}` : '';
      logStatus(`${recognised} — fused: ${s.epochs} epochs · log-likelihood ${fmt(s.logLikelihood)} · resets ${s.resets} · ${sensors}${range} · height reference ${s.heightRef} · noise: ${noise}` + (r.warnings.length ? ` · ${r.warnings.join(' · ')}` : ''));
      hooks.redrawn(startedAt, { lastLog: r });
      return r;
    } catch (e) {
      if (!controls.showError(e)) logStatus(errorMessage(e), true);
      hooks.failed();
      return null;
    } finally {
      logFusing = false;
      if (logAgain) { logAgain = false; run(performance.now()); }
    }
  }

  // Asks the worker for the figures again (a new window, or new canvas sizes) and draws them.
  async function refigure(op, args = {}) {
    if (!logWorker || !logLoaded) return;
    try {
      const figs = await ask(logWorker, op, { ...args, widths: logView.widths() });
      logView.draw(figs.figures, figs.points, dpr());
    } catch (e) { logStatus(e.message, true); }
  }

  // The values under the cursor, from the worker; `undefined` while an earlier answer is still on
  // its way (the mouse moves faster than a busy worker answers, so requests do not pile up).
  const hover = (index) => (px) => {
    const t = logView ? logView.timeAt(index, px) : null;
    if (t == null || !logWorker || !logLoaded) return Promise.resolve(null);
    if (hoverInFlight) return Promise.resolve(undefined);
    hoverInFlight = true;
    return ask(logWorker, 'hover', { t }).finally(() => { hoverInFlight = false; });
  };

  // The figures: drag across one to zoom into a time window, double-click for the whole log.
  spec.figures.log.forEach((f, i) => {
    const canvas = buildFigure($('log-figures'), f, hover(i));
    let dragFrom = null;
    canvas.addEventListener('mousedown', (e) => { dragFrom = e.offsetX * (canvas.width / canvas.clientWidth); });
    canvas.addEventListener('mouseup', (e) => {
      if (dragFrom === null || !logLoaded) return;
      const from = dragFrom;
      const to = e.offsetX * (canvas.width / canvas.clientWidth);
      dragFrom = null;
      if (Math.abs(to - from) < 5) return; // a click, not a drag
      const a = logView.timeAt(i, Math.min(from, to));
      const b = logView.timeAt(i, Math.max(from, to));
      if (a == null || b == null || b <= a) return;
      refigure('window', { t0: a, t1: b });
    });
    canvas.addEventListener('dblclick', () => refigure('window', { t0: 0, t1: 0 }));
  });
  logView = new LogView(spec.figures.log.map((f) => f.canvas));

  $('log-files').addEventListener('change', (e) => loadFiles(e.target.files));
  const drop = $('drop');
  drop.addEventListener('dragover', (e) => { e.preventDefault(); drop.classList.add('over'); });
  drop.addEventListener('dragleave', () => drop.classList.remove('over'));
  drop.addEventListener('drop', (e) => { e.preventDefault(); drop.classList.remove('over'); loadFiles(e.dataTransfer.files); });
  $('log-cancel').addEventListener('click', () => { if (loading) loading.cancel(); });
  $('log-reread').addEventListener('click', () => rereadLog(true));
  $('log-gate-on').addEventListener('change', () => run(performance.now()));
  $('log-gate').addEventListener('change', () => run(performance.now()));
  $('log-height-ref').addEventListener('change', () => run(performance.now()));
  $('log-noise-from-log').addEventListener('change', () => run(performance.now()));
  $('log-csv').addEventListener('click', async () => {
    if (!logWorker || !logLoaded) return;
    try { download(new Blob([await ask(logWorker, 'csv')], { type: 'text/csv' }), 'altfuse-fused.csv'); } catch (e) { logStatus(e.message, true); }
  });
  $('log-fit').addEventListener('click', async () => {
    if (!logWorker || !logLoaded) return;
    $('log-fit-status').textContent = 'fitting… (the page stays usable)';
    $('log-fit').disabled = true;
    try {
      const tf = performance.now();
      const f = await ask(logWorker, 'fit', { params: logParams() });
      f.fitMs = performance.now() - tf;
      const p = f.params;
      if (p.fusion) { $('log-gate-on').checked = p.fusion.gateSigma !== null; if (p.fusion.gateSigma !== null) $('log-gate').value = String(p.fusion.gateSigma); }
      controls.set(p);
      controls.unlink();
      $('log-noise-from-log').checked = false; // the sliders hold the fit: use them as given
      const h = f.heldOut;
      $('log-fit-status').textContent = `fitted ${f.fitted.join(', ')} on the first half: log-likelihood ${fmt(f.logLikelihoodBefore)} → ${fmt(f.logLikelihoodAfter)}; held-out second half ${fmt(h.perMeasurementBefore)} → ${fmt(h.perMeasurementAfter)} per measurement; ${f.notes.join('; ')}; ${f.accepted ? 'the sliders now hold the fit' : 'fit rejected: the sliders hold the starting noise'}`;
      hooks.record({ lastFit: f });
      run(performance.now());
    } catch (e) {
      $('log-fit-status').textContent = `fit failed: ${e.message}`;
    } finally {
      $('log-fit').disabled = false;
    }
  });

  // Two log workers from the start: one holds the loaded log, the other reads the next one.
  logWorker = spawnWorker();
  spareWorker = spawnWorker();
  // The worker holding no log yet warms the module's code up (log_worker.js, warmUp); the first
  // log dropped goes to the spare, so it never waits for this.
  ask(logWorker, 'warmUp')
    .then((ms) => hooks.record({ logWarmUpMs: ms }))
    .catch((e) => hooks.record({ logWarmUpError: e.message }));

  return {
    // Both workers have started (their scripts fetched).
    ready: Promise.all([logWorker.ready, spareWorker.ready]),
    loaded: () => logLoaded,
    run,
    // A slider was moved: fuse with the sliders' values, not the noise estimated from the log.
    slidersMoved: () => { $('log-noise-from-log').checked = false; },
    // The figures again at the canvases' new sizes.
    resized: () => refigure('figures'),
    // No log request is pending, none is queued and no read is under way.
    idle: () => logRequests === 0 && !logAgain && !loading,
  };
}
