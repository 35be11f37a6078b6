// DOM helpers shared by the panels: look-up and creation of elements, number formatting, the
// device-pixel ratio and canvas sizes, downloads, the page-wide error line, and one figure (its
// canvas, save button and hover tooltip). No parameter or panel state lives here.

export const $ = (id) => document.getElementById(id);

// An element with attributes (`class`, `text` for its text, anything else as an attribute) and
// children (nodes or strings; falsy ones are skipped).
export function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v;
    else if (k === 'text') e.textContent = v;
    else e.setAttribute(k, v);
  }
  for (const c of children) if (c) e.append(c);
  return e;
}

export const clone = (v) => JSON.parse(JSON.stringify(v));

// A number as a person reads it: four significant digits, exponential when very large or small.
export function fmt(v) {
  if (v === null || v === undefined) return '—';
  if (typeof v !== 'number') return String(v);
  if (v !== 0 && (Math.abs(v) >= 1e5 || Math.abs(v) < 1e-3)) return v.toExponential(2);
  return String(Number(v.toPrecision(4)));
}

export const errorMessage = (e) => (e && e.message ? e.message : String(e));

// The device-pixel ratio the canvases are drawn at (1–3).
export const dpr = () => Math.min(Math.max(window.devicePixelRatio || 1, 1), 3);

// Gives every canvas as many pixels as it shows at the device-pixel ratio.
export function sizeCanvases() {
  const r = dpr();
  for (const c of document.querySelectorAll('canvas')) {
    const w = Math.round(c.clientWidth * r);
    const h = Math.round(c.clientHeight * r);
    if (w > 0 && h > 0 && (c.width !== w || c.height !== h)) { c.width = w; c.height = h; }
  }
}

export function download(blob, name) {
  const a = el('a', { href: URL.createObjectURL(blob), download: name });
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

// ---- the page-wide error line (#global-error) ----------------------------------------------------
// Whether it shows, so that clearing it after every good run touches the DOM only when needed.
let globalErrorShown = false;
export function showGlobalError(msg) {
  const g = $('global-error');
  globalErrorShown = true;
  g.textContent = msg;
  g.classList.add('shown');
}
export function clearGlobalError() {
  if (!globalErrorShown) return;
  $('global-error').classList.remove('shown');
  $('global-error').textContent = '';
  globalErrorShown = false;
}

// ---- one figure ----------------------------------------------------------------------------------
// Appends a figure for `spec` ({canvas, name, title} from pageSpec) to `container` and returns its
// canvas. `hover(px)`, when given, returns the values under canvas pixel column `px`
// ({t, rows: [[label, value, unit]], notes?: [text]} or null), or a promise of them (undefined: no answer, keep
// what shows); the tooltip shows them.
export function buildFigure(container, spec, hover = null) {
  const canvas = el('canvas', { id: spec.canvas, role: 'img', 'aria-label': spec.title });
  // The accessible name starts with the visible text ("save PNG"), as a speech user says it.
  const save = el('button', { type: 'button', text: 'save PNG', 'aria-label': `save PNG: ${spec.title}` });
  save.addEventListener('click', () => canvas.toBlob((b) => b && download(b, `altfuse-${spec.name}.png`)));
  const tip = el('div', { class: 'tooltip' });
  const guide = el('div', { class: 'guide' });
  const fig = el('div', { class: 'fig' }, el('div', { class: 'fig-head' }, save), canvas, guide, tip);
  container.append(fig);
  if (!hover) return canvas;
  const show = (h, e) => {
    if (!h) { tip.style.display = 'none'; guide.style.display = 'none'; return; }
    tip.replaceChildren(el('div', { text: `t = ${fmt(h.t)} s` }), ...h.rows.map(([l, v, u]) => el('div', { text: `${l}: ${fmt(v)} ${v === null ? '' : u}` })),
      ...(h.notes || []).map((n) => el('div', { class: 'tip-note', text: n })));
    tip.style.display = 'block';
    const x = canvas.offsetLeft + e.offsetX;
    tip.style.left = `${Math.min(x + 12, fig.clientWidth - tip.offsetWidth - 4)}px`;
    tip.style.top = `${canvas.offsetTop + Math.max(e.offsetY - 20, 0)}px`;
    guide.style.display = 'block';
    guide.style.left = `${x}px`;
    guide.style.top = `${canvas.offsetTop}px`;
    guide.style.height = `${canvas.clientHeight}px`;
  };
  let hoverSeq = 0;
  canvas.addEventListener('mousemove', (e) => {
    const px = e.offsetX * (canvas.width / canvas.clientWidth);
    const seq = ++hoverSeq;
    const h = hover(px);
    if (!h || typeof h.then !== 'function') { show(h, e); return; }
    // An answer from a worker: only the latest request's, and only while the cursor is here.
    h.then((v) => { if (v !== undefined && seq === hoverSeq) show(v, e); }, () => show(null, e));
  });
  canvas.addEventListener('mouseleave', () => { hoverSeq += 1; tip.style.display = 'none'; guide.style.display = 'none'; });
  return canvas;
}
