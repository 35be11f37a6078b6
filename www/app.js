// altfuse dashboard: DOM, events and files only. Every number is computed in Rust (pkg/altfuse.js);
// each interaction makes one call into WebAssembly, and every call sits in a try/catch that shows
// the error next to the control that caused it, leaving the last good plots on screen.
import init, { Dashboard, LogView, defaultParams, normalizeParams } from './pkg/altfuse.js';

const $ = (id) => document.getElementById(id);

// ---- parameter paths -------------------------------------------------------------------------
function getPath(obj, path) {
  return path.split('.').reduce((o, k) => (o == null ? undefined : o[k]), obj);
}
function setPath(obj, path, value) {
  const keys = path.split('.');
  let o = obj;
  for (const k of keys.slice(0, -1)) o = o[k];
  o[keys[keys.length - 1]] = value;
}
function flatten(obj, prefix = '', out = {}) {
  for (const [k, v] of Object.entries(obj)) {
    const p = prefix ? `${prefix}.${k}` : k;
    if (v !== null && typeof v === 'object') flatten(v, p, out);
    else out[p] = v;
  }
  return out;
}
const clone = (v) => JSON.parse(JSON.stringify(v));

// ---- the controls ------------------------------------------------------------------------------
// A slider maps position 0..1000 to [min, max], logarithmically where the range spans decades.
const NOISE = [
  ['gpsVar.0', 'GPS 1 noise variance', 'm²', 1e-2, 1e4],
  ['gpsVar.1', 'GPS 2 noise variance', 'm²', 1e-2, 1e4],
  ['baroVar', 'Baro noise variance σ²ap', 'm²', 1e-2, 1e4],
  ['accelVar', 'Accel noise variance σ²g', '(m/s²)²', 1e-6, 1],
  ['biasVar', 'Baro bias variance σ²b', 'm²', 1e-2, 1e4],
  ['biasTau', 'Baro bias time constant τb', 's', 1, 1e4],
];
const GROUPS = [
  { title: 'Scenario', id: 'grp-scenario', controls: [
    { path: 'scenario.dt', label: 'Sample interval T', unit: 's', min: 0.001, max: 1, log: true, rate: true },
    { path: 'scenario.duration', label: 'Duration', unit: 's', min: 10, max: 1000, log: false, step: 1 },
    { path: 'scenario.seed', label: 'Random seed', unit: '', min: 1, max: 100000, log: false, int: true, newSeed: true },
  ] },
  { title: 'Sensors: what they really do', id: 'grp-sensors', controls: [
    ...NOISE.map(([k, label, unit, min, max]) => ({ path: `sensors.${k}`, label, unit, min, max, log: true, mirror: `filter.${k}` })),
    { path: 'sensors.baroScale', label: 'Baro scale error λ', unit: '', min: -0.05, max: 0.05, log: false, step: 0.0005 },
  ], extra: 'sensors' },
  { title: 'Filter: what it assumes', id: 'grp-filter', controls: [
    ...NOISE.map(([k, label, unit, min, max]) => ({ path: `filter.${k}`, label, unit, min, max, log: true, linked: true })),
    { path: 'filter.jerkPsd', label: 'Jerk spectral density qa', unit: 'm²/s⁵', min: 1e-8, max: 1e2, log: true },
  ], extra: 'filter' },
  { title: 'Initial covariance P(0)', id: 'grp-p0', controls: [
    { path: 'filter.p0.0', label: 'P(0) altitude', unit: 'm²', min: 1e-4, max: 1e6, log: true },
    { path: 'filter.p0.1', label: 'P(0) velocity', unit: '(m/s)²', min: 1e-4, max: 1e6, log: true },
    { path: 'filter.p0.2', label: 'P(0) acceleration', unit: '(m/s²)²', min: 1e-4, max: 1e6, log: true },
    { path: 'filter.p0.3', label: 'P(0) baro bias', unit: 'm²', min: 1e-4, max: 1e6, log: true },
  ] },
  { title: 'Initial state X̂(0)', id: 'grp-x0', controls: [
    { path: 'filter.x0.0', label: 'altitude ĥ(0)', unit: 'm', min: -1000, max: 3000, log: false, step: 1 },
    { path: 'filter.x0.1', label: 'velocity v̂(0)', unit: 'm/s', min: -20, max: 20, log: false, step: 0.01 },
    { path: 'filter.x0.2', label: 'acceleration â(0)', unit: 'm/s²', min: -2, max: 2, log: false, step: 0.001 },
    { path: 'filter.x0.3', label: 'baro bias b̂(0)', unit: 'm', min: -50, max: 50, log: false, step: 0.1 },
  ] },
];

const controls = new Map(); // path -> {spec, el, range, num, err}
let params = null;
let defaults = null;
let linked = true;
let dash = null;
let figureKinds = [];
let pending = false;
let pendingInputAt = null;
let lastSummary = null;
const dpr = () => Math.min(Math.max(window.devicePixelRatio || 1, 1), 3);

function toPos(spec, v) {
  const t = spec.log ? (Math.log10(v) - Math.log10(spec.min)) / (Math.log10(spec.max) - Math.log10(spec.min))
    : (v - spec.min) / (spec.max - spec.min);
  return Math.round(Math.min(Math.max(t, 0), 1) * 1000);
}
function fromPos(spec, pos) {
  const t = pos / 1000;
  let v = spec.log ? 10 ** (Math.log10(spec.min) + t * (Math.log10(spec.max) - Math.log10(spec.min)))
    : spec.min + t * (spec.max - spec.min);
  if (spec.int) return Math.round(v);
  // Round to 3 significant digits so the number box shows what a person would type.
  return Number(v.toPrecision(3));
}
function fmt(v) {
  if (v === null || v === undefined) return '—';
  if (typeof v !== 'number') return String(v);
  if (v !== 0 && (Math.abs(v) >= 1e5 || Math.abs(v) < 1e-3)) return v.toExponential(2);
  return String(Number(v.toPrecision(4)));
}
function rateText(dt) {
  const hz = 1 / dt;
  return `${fmt(hz)} Hz`;
}

function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v;
    else if (k === 'text') e.textContent = v;
    else e.setAttribute(k, v);
  }
  for (const c of children) if (c) e.append(c);
  return e;
}

function buildControls() {
  const root = $('control-groups');
  for (const g of GROUPS) {
    const fs = el('fieldset', g.id ? { id: g.id } : {}, el('legend', { text: g.title }));
    if (g.extra === 'filter') {
      const cb = el('input', { type: 'checkbox', id: 'link-noise', checked: '' });
      cb.addEventListener('change', () => { linked = cb.checked; syncLinked(); requestRun(); });
      fs.append(el('label', { class: 'check sim-only', for: 'link-noise' }, cb, 'filter assumes the true noise'));
    }
    for (const spec of g.controls) fs.append(buildControl(spec));
    if (g.extra === 'sensors') fs.append(buildSensorExtras());
    if (g.extra === 'filter') fs.append(buildGate());
    root.append(fs);
  }
}

function buildControl(spec) {
  const id = 'c-' + spec.path.replaceAll('.', '-');
  const range = el('input', { type: 'range', min: '0', max: '1000', step: '1', id: id + '-r', 'aria-label': spec.label + ' slider' });
  const num = el('input', { type: 'number', id, step: spec.int ? '1' : 'any', 'aria-describedby': id + '-e' });
  const unit = el('span', { class: 'unit', text: spec.unit });
  const err = el('div', { class: 'err', id: id + '-e', role: 'alert' });
  const row = el('div', { class: 'ctl-row' }, range, num, unit);
  if (spec.newSeed) {
    const b = el('button', { type: 'button', id: 'new-seed', text: 'new seed' });
    b.addEventListener('click', () => {
      setValue(spec.path, 1 + Math.floor(Math.random() * 100000));
      requestRun();
    });
    row.append(b);
  }
  const wrap = el('div', { class: 'ctl', 'data-path': spec.path }, el('label', { class: 'name', for: id, text: spec.label }), row, err);
  const c = { spec, el: wrap, range, num, err, unit };
  controls.set(spec.path, c);
  range.addEventListener('input', (e) => {
    const v = fromPos(spec, Number(range.value));
    setValue(spec.path, v, { from: 'range' });
    pendingInputAt = e.timeStamp || performance.now();
    requestRun();
  });
  num.addEventListener('input', () => onNumber(c));
  num.addEventListener('change', () => onNumber(c));
  return wrap;
}

function onNumber(c) {
  const text = c.num.value.trim();
  const v = Number(text);
  // A number box holds "" both when empty and when what was typed is not a number (badInput).
  if (c.num.validity.badInput || (text !== '' && !Number.isFinite(v))) {
    markInvalid(c.spec.path, 'not a number');
    return;
  }
  if (text === '') {
    markInvalid(c.spec.path, 'enter a number');
    return;
  }
  if (c.spec.int && !Number.isInteger(v)) {
    markInvalid(c.spec.path, 'must be a whole number');
    return;
  }
  setValue(c.spec.path, v, { from: 'num' });
  pendingInputAt = performance.now();
  requestRun();
}

function setValue(path, v, { from } = {}) {
  setPath(params, path, v);
  const c = controls.get(path);
  if (c) {
    if (from !== 'num') c.num.value = String(v);
    if (from !== 'range') c.range.value = String(toPos(c.spec, v));
    if (c.spec.rate) c.unit.textContent = `s (${rateText(v)})`;
    if (c.spec.mirror && linked) setValue(c.spec.mirror, v);
  }
}

function syncLinked() {
  for (const c of controls.values()) {
    if (!c.spec.linked) continue;
    c.el.classList.toggle('disabled', linked);
    c.range.disabled = linked;
    c.num.disabled = linked;
    if (linked) setValue(c.spec.path, getPath(params, c.spec.path.replace(/^filter\./, 'sensors.')));
  }
}

const SENSORS = [['gps1', 'GPS 1'], ['gps2', 'GPS 2'], ['baro', 'barometer'], ['accel', 'accelerometer']];

function buildSensorExtras() {
  const box = el('div');
  box.append(el('div', { class: 'name', text: 'sensors fitted' }));
  for (const [k, label] of SENSORS) {
    const cb = el('input', { type: 'checkbox', id: `on-${k}`, checked: '' });
    cb.addEventListener('change', () => { setPath(params, `sensors.enabled.${k}`, cb.checked); requestRun(); });
    box.append(el('label', { class: 'check', for: `on-${k}` }, cb, label));
  }
  box.append(el('div', { class: 'name', text: 'fault injection' }));
  const sensor = el('select', { id: 'fault-sensor' });
  for (const [k, label] of SENSORS) sensor.append(el('option', { value: k, text: label }));
  const kind = el('select', { id: 'fault-kind' });
  for (const [k, label] of [['none', 'none'], ['step', 'step'], ['ramp', 'ramp'], ['dropout', 'dropout']]) kind.append(el('option', { value: k, text: label }));
  const grid = el('div', { class: 'row2' },
    el('label', { for: 'fault-sensor' }, 'sensor', sensor),
    el('label', { for: 'fault-kind' }, 'kind', kind));
  const nums = [['start', 'from (s)'], ['end', 'to (s)'], ['magnitude', 'size (m or m/s²)']];
  for (const [k, label] of nums) {
    const inp = el('input', { type: 'number', id: `fault-${k}`, step: 'any' });
    grid.append(el('label', { for: `fault-${k}` }, label, inp));
    inp.addEventListener('change', () => {
      const v = Number(inp.value);
      if (inp.value.trim() === '' || !Number.isFinite(v)) { showGlobalError(`fault ${label}: “${inp.value}” is not a number`); return; }
      setPath(params, `sensors.fault.${k}`, v);
      requestRun();
    });
  }
  sensor.addEventListener('change', () => { params.sensors.fault.sensor = sensor.value; requestRun(); });
  kind.addEventListener('change', () => { params.sensors.fault.kind = kind.value; requestRun(); });
  box.append(grid);
  return box;
}

function buildGate() {
  const cb = el('input', { type: 'checkbox', id: 'gate-on' });
  const num = el('input', { type: 'number', id: 'gate-sigma', step: 'any', value: '5', min: '0.5', 'aria-label': 'gate in standard deviations' });
  const apply = () => {
    const v = Number(num.value);
    if (cb.checked && !(Number.isFinite(v) && v > 0)) { showGlobalError(`innovation gate: “${num.value}” is not a positive number`); return; }
    params.filter.gateSigma = cb.checked ? v : null;
    requestRun();
  };
  cb.addEventListener('change', apply);
  num.addEventListener('change', apply);
  return el('div', { class: 'sim-only' }, el('label', { class: 'check', for: 'gate-on' }, cb, 'innovation gate at', num, 'σ'),
    el('p', { class: 'hint', text: 'With the paper’s start at 2001 m a gate rejects every measurement for good: set ĥ(0) near 500 m first.' }));
}

function refreshControls() {
  for (const [path, c] of controls) {
    const v = getPath(params, path);
    c.num.value = String(v);
    c.range.value = String(toPos(c.spec, v ?? c.spec.min));
    if (c.spec.rate) c.unit.textContent = `s (${rateText(v)})`;
  }
  for (const [k] of SENSORS) $(`on-${k}`).checked = params.sensors.enabled[k];
  const f = params.sensors.fault;
  $('fault-sensor').value = f.sensor;
  $('fault-kind').value = f.kind;
  for (const k of ['start', 'end', 'magnitude']) $(`fault-${k}`).value = String(f[k]);
  $('gate-on').checked = params.filter.gateSigma !== null;
  if (params.filter.gateSigma !== null) $('gate-sigma').value = String(params.filter.gateSigma);
  // The link stays on only while the filter's noise equals the sensors'.
  linked = NOISE.every(([k]) => getPath(params, `filter.${k}`) === getPath(params, `sensors.${k}`));
  $('link-noise').checked = linked;
  syncLinked();
}

// ---- errors ------------------------------------------------------------------------------------
// The controls marked invalid and whether the global error shows, so that clearing after every
// good run touches only those (writing each control's message box would be ~40 DOM changes per
// slider move).
const invalidPaths = new Set();
let globalErrorShown = false;
function clearErrors() {
  for (const path of invalidPaths) {
    const c = controls.get(path);
    if (c) { c.el.classList.remove('invalid'); c.err.textContent = ''; }
  }
  invalidPaths.clear();
  if (globalErrorShown) {
    $('global-error').classList.remove('shown');
    $('global-error').textContent = '';
    globalErrorShown = false;
  }
}
function markInvalid(path, msg) {
  const c = controls.get(path);
  if (c) { c.el.classList.add('invalid'); c.err.textContent = msg; invalidPaths.add(path); } else showGlobalError(msg);
}
function showGlobalError(msg) {
  const g = $('global-error');
  globalErrorShown = true;
  g.textContent = msg;
  g.classList.add('shown');
}
// A core error names the parameter as `filter.gpsVar[0]`; controls use `filter.gpsVar.0`.
function errorPath(e) {
  return e && e.field ? e.field.replace(/\[(\d+)\]/g, '.$1') : null;
}

// ---- running -----------------------------------------------------------------------------------
// Runs at once when nothing ran in this frame (so a slider answers with no added latency), and
// otherwise coalesces the requests into one run at the next frame.
let ranAt = -1;
function requestRun() {
  if (pending) return;
  const now = performance.now();
  if (now - ranAt > 16) { ranAt = now; runNow(); return; }
  pending = true;
  requestAnimationFrame(() => { ranAt = performance.now(); runNow(); });
}

function runNow() {
  pending = false;
  const started = pendingInputAt ?? performance.now();
  pendingInputAt = null;
  if (mode === 'log') { runLog(started); return; }
  try {
    const summary = dash.update(params, dpr());
    clearErrors();
    lastSummary = summary;
    renderMetrics(summary.metrics);
    scheduleSaveToUrl();
    window.altfuse.lastRedrawMs = performance.now() - started;
    window.altfuse.redraws += 1;
    window.altfuse.lastSummary = summary;
  } catch (e) {
    const path = errorPath(e);
    const msg = e && e.message ? e.message : String(e);
    if (path && controls.has(path)) markInvalid(path, msg);
    else showGlobalError(msg);
    window.altfuse.errors += 1;
  }
}

function row(tbody, name, rmse, nis, best) {
  const tr = el('tr', best ? { class: 'best' } : {});
  tr.append(el('td', { text: name }), el('td', { text: rmse ? fmt(rmse.overall) : '—' }),
    el('td', { text: rmse ? fmt(rmse.afterSettle) : '—' }), el('td', { text: nis === undefined ? '' : fmt(nis) }));
  tbody.append(tr);
}

function renderMetrics(m) {
  const tbody = $('metrics').querySelector('tbody');
  tbody.replaceChildren();
  row(tbody, 'fused estimate (filter)', m.rmse.estimate, undefined, true);
  row(tbody, 'fused estimate (RTS smoother)', m.rmse.smoothed, undefined, false);
  row(tbody, 'GPS 1 alone', m.rmse.gps1, m.meanNis.gps1);
  row(tbody, 'GPS 2 alone', m.rmse.gps2, m.meanNis.gps2);
  row(tbody, 'average of the two GPS', m.rmse.gpsMean, undefined);
  row(tbody, 'barometer alone (with bias)', m.rmse.baro, m.meanNis.baro);
  row(tbody, 'accelerometer', null, m.meanNis.accel);
  const conv = m.convergenceTime === null ? 'never within 3 m' : `within 3 m from t = ${fmt(m.convergenceTime)} s`;
  $('metrics-extra').textContent = `${m.samples} samples · converges ${conv} · max |error| after ${fmt(m.settle)} s: ${fmt(m.maxAbsErrorAfterSettle)} m · final σh ${fmt(m.finalSigmaH)} m · mean NEES ${m.meanNeesAfterSettle === null ? fmt(m.meanNees) : `after ${fmt(m.settle)} s ${fmt(m.meanNeesAfterSettle)}, over the run ${fmt(m.meanNees)}`} (4 if consistent) · gate rejections ${m.rejected}`;
}

// ---- URL state ---------------------------------------------------------------------------------
// history.replaceState is not free; while a slider moves, write the URL once it rests.
let urlTimer = null;
function scheduleSaveToUrl() {
  clearTimeout(urlTimer);
  urlTimer = setTimeout(() => { urlTimer = null; saveToUrl(); }, 150);
}
function saveToUrl() {
  const now = flatten(params);
  const base = flatten(defaults);
  const q = new URLSearchParams();
  for (const [k, v] of Object.entries(now)) if (v !== base[k]) q.set(k, v === null ? 'null' : String(v));
  const hash = q.toString();
  history.replaceState(null, '', hash ? `#${hash}` : location.pathname + location.search);
}

function loadFromUrl() {
  const p = clone(defaults);
  const hash = location.hash.slice(1);
  if (!hash) return p;
  const base = flatten(defaults);
  for (const [k, raw] of new URLSearchParams(hash)) {
    if (!(k in base)) { showGlobalError(`The link names an unknown parameter “${k}”; it was ignored.`); continue; }
    let v = raw;
    if (raw === 'null') v = null;
    else if (raw === 'true' || raw === 'false') v = raw === 'true';
    else if (typeof base[k] === 'number' || base[k] === null) v = Number(raw);
    if (typeof v === 'number' && !Number.isFinite(v)) { showGlobalError(`The link's value for “${k}” is not a number; it was ignored.`); continue; }
    setPath(p, k, v);
  }
  try {
    return normalizeParams(p);
  } catch (e) {
    showGlobalError(`The link's parameters are not valid (${e.message}); showing the paper's preset instead.`);
    return clone(defaults);
  }
}

// ---- figures -----------------------------------------------------------------------------------
const FIG_NAMES = { variance: 'fig3-error-variance', altitude: 'fig4-altitude', error: 'fig5-error', measurements: 'fig6-measurements', bias: 'baro-bias' };

function buildFigure(container, id, name, hoverIndex, logIndex = null) {
  const canvas = el('canvas', { id, role: 'img', 'aria-label': name.replaceAll('-', ' ') });
  const save = el('button', { type: 'button', text: 'save PNG', 'aria-label': `save ${name} as PNG` });
  save.addEventListener('click', () => canvas.toBlob((b) => b && download(b, `altfuse-${name}.png`)));
  const tip = el('div', { class: 'tooltip' });
  const guide = el('div', { class: 'guide' });
  const fig = el('div', { class: 'fig' }, el('div', { class: 'fig-head' }, save), canvas, guide, tip);
  container.append(fig);
  if (hoverIndex !== null || logIndex !== null) {
    let hoverSeq = 0;
    canvas.addEventListener('mousemove', (e) => {
      const px = e.offsetX * (canvas.width / canvas.clientWidth);
      const seq = ++hoverSeq;
      // The simulation answers at once; the log's answer comes from its worker.
      if (logIndex === null) { let h = null; try { h = dash.hover(hoverIndex, px); } catch (err) { h = null; } show(h, e); return; }
      logHover(logIndex, px).then((h) => { if (h !== undefined && seq === hoverSeq) show(h, e); }, () => show(null, e));
    });
    const show = (h, e) => {
      if (!h) { tip.style.display = 'none'; guide.style.display = 'none'; return; }
      tip.replaceChildren(el('div', { text: `t = ${fmt(h.t)} s` }), ...h.rows.map(([l, v, u]) => el('div', { text: `${l}: ${fmt(v)} ${v === null ? '' : u}` })));
      tip.style.display = 'block';
      const x = canvas.offsetLeft + e.offsetX;
      tip.style.left = `${Math.min(x + 12, fig.clientWidth - tip.offsetWidth - 4)}px`;
      tip.style.top = `${canvas.offsetTop + Math.max(e.offsetY - 20, 0)}px`;
      guide.style.display = 'block';
      guide.style.left = `${x}px`;
      guide.style.top = `${canvas.offsetTop}px`;
      guide.style.height = `${canvas.clientHeight}px`;
    };
    canvas.addEventListener('mouseleave', () => { hoverSeq += 1; tip.style.display = 'none'; guide.style.display = 'none'; });
  }
  return canvas;
}

function sizeCanvases() {
  const r = dpr();
  for (const c of document.querySelectorAll('canvas')) {
    const w = Math.round(c.clientWidth * r);
    const h = Math.round(c.clientHeight * r);
    if (w > 0 && h > 0 && (c.width !== w || c.height !== h)) { c.width = w; c.height = h; }
  }
}

function download(blob, name) {
  const a = el('a', { href: URL.createObjectURL(blob), download: name });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

// ---- Monte Carlo -------------------------------------------------------------------------------
let mcCancelled = false;
function startMonteCarlo() {
  const runs = Number($('mc-runs').value);
  if (!Number.isInteger(runs) || runs < 1) { showGlobalError(`Monte Carlo: “${$('mc-runs').value}” is not a whole number of runs`); return; }
  try { dash.mcStart(params, runs); } catch (e) { showGlobalError(`Monte Carlo: ${e.message}`); return; }
  mcCancelled = false;
  if ($('mc-figures').classList.contains('hidden')) { $('mc-figures').classList.remove('hidden'); sizeCanvases(); }
  $('mc-start').disabled = true;
  $('mc-cancel').disabled = false;
  $('mc-progress').value = 0;
  let lastDraw = 0;
  const step = () => {
    if (mcCancelled) { finish('cancelled'); return; }
    let s;
    try { s = dash.mcStep(12); } catch (e) { finish(`error: ${e.message}`); return; }
    $('mc-progress').value = s.runs / s.total;
    $('mc-status').textContent = `${s.runs} / ${s.total} runs`;
    const now = performance.now();
    if (s.runs === s.total || now - lastDraw > 250) {
      try { dash.mcDraw(dpr()); } catch (e) { finish(`error: ${e.message}`); return; }
      lastDraw = now;
    }
    if (s.runs < s.total) setTimeout(step, 0);
    else finish(`${s.runs} runs: RMSE after settle ${fmt(s.meanRmseAfterSettle)} ± ${fmt(s.sdRmseAfterSettle)} m · average NEES ${fmt(s.meanNeesAfterSettle)} (95 % bounds ${fmt(s.neesLower)}–${fmt(s.neesUpper)}), inside ${fmt(100 * s.fractionInside)} % of the time`);
  };
  const finish = (msg) => {
    window.altfuse.lastMc = { runs: Number($('mc-runs').value), ms: performance.now() - window.altfuse.mcStartedAt };
    $('mc-status').textContent = msg;
    $('mc-start').disabled = false;
    $('mc-cancel').disabled = true;
    window.altfuse.mcDone = true;
  };
  window.altfuse.mcDone = false;
  const mcStarted = performance.now();
  window.altfuse.mcStartedAt = mcStarted;
  setTimeout(step, 0);
}

// ---- flight logs -------------------------------------------------------------------------------
// The log is read, parsed and fused in a Web Worker (log_worker.js, the same Rust core), so a big
// log never freezes the page; this thread only draws the figures it sends back (LogView). A new
// read runs in a new worker and replaces the loaded log only when it succeeds: cancelling it, or
// a file that cannot be read, leaves the previous log on screen.
let mode = 'sim';
let logView = null;    // LogView: draws the worker's figures, maps pixels to times
let logWorker = null;  // the worker holding the loaded log
let loading = null;    // a read in progress: {worker, cancel}
let logLoaded = false;
let recognised = '';   // what the reader found, kept above the fusion summary
let logRequests = 0;   // requests to a log worker not yet answered
let logFusing = false; // a fuse is in flight ...
let logAgain = false;  // ... and another was asked for meanwhile (only the latest runs)
let reqId = 0;
let wasmModule = null;   // compiled once, shared with the workers
let spareWorker = null;  // a ready worker for the next read

// A log worker, started with the page's compiled module (it fetches nothing itself).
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
      if (m.memory) window.altfuse.logMemoryBytes = m.memory;
      if (m.ok) resolve(m.value); else reject(new Error(m.error));
    };
    const onError = (e) => { done(); e.preventDefault(); reject(new Error(e.message || 'the log reader stopped')); };
    worker.addEventListener('message', onMessage);
    worker.addEventListener('error', onError);
    worker.postMessage({ id, op, ...args });
  });
}

function setMode(m) {
  mode = m;
  document.body.classList.toggle('mode-log', m === 'log');
  $('tab-sim').setAttribute('aria-selected', String(m === 'sim'));
  $('tab-log').setAttribute('aria-selected', String(m === 'log'));
  $('panel-sim').hidden = m !== 'sim';
  $('panel-log').hidden = m !== 'log';
  if (m === 'log' && linked) { linked = false; $('link-noise').checked = false; syncLinked(); }
  sizeCanvases();
  if (m === 'sim' || logLoaded) requestRun();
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

const MB = (b) => `${(b / 1048576).toFixed(b < 10485760 ? 1 : 0)} MB`;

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
    window.altfuse.lastLoad = { bytes: res.bytes, handOffMs: firstProgressAt - t0, readParseFuseDrawMs: t2 - firstProgressAt, fuseMs: r ? r.fuseMs : null, drawMs: r ? r.drawMs : null, wasmMemoryBytes: window.altfuse.logMemoryBytes };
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
    runLog(performance.now());
  } catch (e) {
    logStatus(`Could not read the log${rebuildMapping ? '' : ' with this mapping'}: ${e.message}`, true);
  }
}

// The column-mapping panel: one row per column of each generic table, with a role list and a unit
// list; the choices become the `column=role:unit` map (the same text the CLI takes with --map).
const ROLES = ['time', 'gps_alt', 'gps_vacc', 'gps_fix', 'baro_pressure', 'baro_alt', 'temperature',
  'accel_x', 'accel_y', 'accel_z', 'reference', 'reference_down', 'roll', 'pitch', 'ignore'];
const UNITS = ['s', 'ms', 'us', 'm', 'cm', 'mm', 'ft', 'Pa', 'hPa', 'kPa', 'm/s2', 'g', 'mg', 'degC', 'cdegC', 'K', 'rad', 'deg', 'cdeg'];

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
      const role = el('select', { 'aria-label': `role of column ${h}`, 'data-col': h, 'data-initial': u && ROLES.includes(u.role) ? u.role : '' });
      role.append(el('option', { value: '', text: u ? `${u.role} (as read)` : 'not used' }));
      for (const r of ROLES) role.append(el('option', { value: r, text: r }));
      const unit = el('select', { 'aria-label': `unit of column ${h}`, 'data-col': h });
      unit.append(el('option', { value: '', text: u ? `${u.unit} (as read)` : 'auto' }));
      for (const x of UNITS) unit.append(el('option', { value: x, text: x }));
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

function logParams() {
  const p = clone(params);
  p.fusion = p.fusion || {};
  const v = Number($('log-gate').value);
  p.fusion.gateSigma = $('log-gate-on').checked ? v : null;
  return p;
}

// Re-fuses the loaded log with the sliders' parameters and draws the result. While a fuse is in
// flight, further requests collapse into one that runs when it returns.
function runLog(started) {
  if (!logWorker || !logLoaded) return;
  if (logFusing) { logAgain = true; return; }
  fuseLog(started);
}

async function fuseLog(started) {
  logFusing = true;
  try {
    const asked = performance.now();
    const r = await ask(logWorker, 'fuse', { params: logParams(), widths: logView.widths() });
    r.answerMs = performance.now() - asked;
    r.drawMs = logView.draw(r.figures.figures, r.figures.points, dpr());
    delete r.figures;
    clearErrors();
    const s = r.summary;
    const sensors = r.sensors.map((x) => `${x.name}: ${x.accepted}/${x.measurements} used${x.rejected ? `, ${x.rejected} gated` : ''}`).join(' · ');
    logStatus(`${recognised} — fused: ${s.epochs} epochs · log-likelihood ${fmt(s.logLikelihood)} · resets ${s.resets} · ${sensors}` + (r.warnings.length ? ` · ${r.warnings.join(' · ')}` : ''));
    window.altfuse.lastLog = r;
    window.altfuse.lastRedrawMs = performance.now() - started;
    window.altfuse.redraws += 1;
    return r;
  } catch (e) {
    const path = errorPath(e);
    if (path && controls.has(path)) markInvalid(path, e.message); else logStatus(e.message, true);
    window.altfuse.errors += 1;
    return null;
  } finally {
    logFusing = false;
    if (logAgain) { logAgain = false; runLog(performance.now()); }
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
let hoverInFlight = false;
function logHover(index, px) {
  const t = logView ? logView.timeAt(index, px) : null;
  if (t == null || !logWorker || !logLoaded) return Promise.resolve(null);
  if (hoverInFlight) return Promise.resolve(undefined);
  hoverInFlight = true;
  return ask(logWorker, 'hover', { t }).finally(() => { hoverInFlight = false; });
}

function buildLogPanel() {
  const figs = $('log-figures');
  const ids = ['altitude', 'height', 'innovations'].map((k) => `plot-log-${k}`);
  ['altitude', 'height', 'innovations'].forEach((k, i) => {
    const canvas = buildFigure(figs, ids[i], `log-${k}`, null, i);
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
  logView = new LogView(ids);
  $('tab-sim').addEventListener('click', () => setMode('sim'));
  $('tab-log').addEventListener('click', () => setMode('log'));
  $('log-files').addEventListener('change', (e) => loadFiles(e.target.files));
  const drop = $('drop');
  drop.addEventListener('dragover', (e) => { e.preventDefault(); drop.classList.add('over'); });
  drop.addEventListener('dragleave', () => drop.classList.remove('over'));
  drop.addEventListener('drop', (e) => { e.preventDefault(); drop.classList.remove('over'); loadFiles(e.dataTransfer.files); });
  $('log-cancel').addEventListener('click', () => { if (loading) loading.cancel(); });
  $('log-reread').addEventListener('click', () => rereadLog(true));
  $('log-gate-on').addEventListener('change', () => runLog(performance.now()));
  $('log-gate').addEventListener('change', () => runLog(performance.now()));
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
      params = f.params;
      if (params.fusion) { $('log-gate-on').checked = params.fusion.gateSigma !== null; if (params.fusion.gateSigma !== null) $('log-gate').value = String(params.fusion.gateSigma); }
      refreshControls();
      if (linked) { linked = false; $('link-noise').checked = false; syncLinked(); }
      $('log-fit-status').textContent = `fitted ${f.fitted.join(', ')}: log-likelihood ${fmt(f.logLikelihoodBefore)} → ${fmt(f.logLikelihoodAfter)} (${f.iterations} iterations); the sliders now hold the fit`;
      window.altfuse.lastFit = f;
      runLog(performance.now());
    } catch (e) {
      $('log-fit-status').textContent = `fit failed: ${e.message}`;
    } finally {
      $('log-fit').disabled = false;
    }
  });
}

// ---- start -------------------------------------------------------------------------------------
async function main() {
  window.altfuse = { ready: false, redraws: 0, errors: 0, lastRedrawMs: null };
  // Compiled once: the page instantiates it, and so does each flight-log worker.
  const url = new URL('./pkg/altfuse_bg.wasm', import.meta.url);
  wasmModule = await WebAssembly.compileStreaming(fetch(url)).catch(async () => WebAssembly.compile(await (await fetch(url)).arrayBuffer()));
  const wasm = await init({ module_or_path: wasmModule });
  window.altfuse.wasmMemoryBytes = () => wasm.memory.buffer.byteLength;
  defaults = defaultParams();
  buildControls();
  const figs = $('figures');
  const ids = [];
  dash = null;
  // Figure order is the core's (variance, altitude, error, measurements, bias).
  ['variance', 'altitude', 'error', 'measurements', 'bias'].forEach((k, i) => { ids.push(`plot-${k}`); buildFigure(figs, `plot-${k}`, FIG_NAMES[k], i); });
  const mcIds = ['plot-mc-error', 'plot-mc-nees'];
  buildFigure($('mc-figures'), mcIds[0], 'monte-carlo-error', null);
  buildFigure($('mc-figures'), mcIds[1], 'monte-carlo-nees', null);
  dash = new Dashboard(ids, mcIds);
  figureKinds = dash.figureKinds();
  params = loadFromUrl();
  refreshControls();
  sizeCanvases();

  $('reset').addEventListener('click', () => { params = clone(defaults); refreshControls(); clearErrors(); requestRun(); });
  $('copy-link').addEventListener('click', async () => {
    saveToUrl();
    try { await navigator.clipboard.writeText(location.href); $('copy-link').textContent = 'Link copied'; } catch { $('copy-link').textContent = 'Link is in the address bar'; }
    setTimeout(() => { $('copy-link').textContent = 'Copy link'; }, 1500);
  });
  $('download-csv').addEventListener('click', () => {
    try { download(new Blob([dash.csv()], { type: 'text/csv' }), 'altfuse-run.csv'); } catch (e) { showGlobalError(e.message); }
  });
  $('mc-start').addEventListener('click', startMonteCarlo);
  $('mc-cancel').addEventListener('click', () => { mcCancelled = true; });
  window.addEventListener('hashchange', () => { params = loadFromUrl(); refreshControls(); requestRun(); });
  buildLogPanel();
  // Two log workers from the start: one holds the loaded log, the other reads the next one.
  // Both are ready (their scripts fetched) before the page says it is ready.
  logWorker = spawnWorker();
  spareWorker = spawnWorker();
  await Promise.all([logWorker.ready, spareWorker.ready]);
  new ResizeObserver(() => {
    sizeCanvases();
    try { dash.redraw(dpr()); } catch (e) { showGlobalError(e.message); }
    refigure('figures');
  }).observe($('results'));

  runNow();
  window.altfuse.params = () => clone(params);
  // For tests: true when no run, no URL write and no log request is pending.
  window.altfuse.idle = () => !pending && urlTimer === null && logRequests === 0 && !logAgain && !loading;
  window.altfuse.figureKinds = figureKinds;
  window.altfuse.ready = true;
  document.body.dataset.ready = '1';
}

main().catch((e) => {
  const f = $('fatal');
  f.textContent = `altfuse could not start: ${e && e.message ? e.message : e}`;
  f.classList.add('shown');
});
