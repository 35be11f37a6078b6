// The flight log's photos: after every fusion the log worker's `photos` answer (LogSession.photos
// in Rust: the rows of src/photos.rs, and the photo CSV and OpenDroneMap geo.txt exactly as
// `altfuse photos` writes them) fills the Photos section: a count line, one table row per camera
// trigger, and the two downloads (Blob URLs of the worker's text: nothing is formatted or fetched
// here). A log without triggers hides the section. The numbers shown are rounded for reading
// only; the downloads carry the full values.
import { $, el, download } from './dom.js';

// A height and its 1σ as read on the page (cm: the σ are decimetres at best), or a dash.
const pm = (h, s) => (h === null || h === undefined ? '—' : `${h.toFixed(2)} ± ${s === null || s === undefined ? '?' : s.toFixed(2)}`);
const num = (v, digits) => (v === null || v === undefined ? '—' : v.toFixed(digits));

// The columns: [header, cell of a row, numeric?]; the optional ones only when a row has a value.
function columns(rows) {
  const any = (k) => rows.some((r) => r[k] !== null && r[k] !== undefined);
  return [
    ['#', (r, i) => String(i + 1), true],
    ['time (s)', (r) => num(r.t, 2), true],
    ['image', (r) => r.imageName, false, 'row'],
    ['h MSL ± σ (m)', (r) => pm(r.hMsl, r.hMslSigma), true],
    ['h above take-off ± σ (m)', (r) => pm(r.hRel, r.hRelSigma), true],
    any('hAgl') && ['h above ground ± σ (m)', (r) => pm(r.hAgl, r.hAglSigma), true],
    any('autopilotAltMsl') && ['autopilot MSL (m)', (r) => num(r.autopilotAltMsl, 2), true],
    any('autopilotRelAlt') && ['autopilot rel. (m)', (r) => num(r.autopilotRelAlt, 2), true],
    any('autopilotAgl') && ['autopilot AGL (m)', (r) => num(r.autopilotAgl, 2), true],
    ['note', (r) => r.note || '', false],
  ].filter(Boolean);
}

export function createPhotoPanel({ hooks }) {
  let csv = null;
  let geo = null;

  function hide() {
    $('log-photos').hidden = true;
    csv = null;
    geo = null;
    hooks.record({ lastPhotos: null });
  }

  // `p`: the worker's answer ({rows, warnings, flagged, placed, csv, geo, geoError}), or null.
  function show(p) {
    if (!p) { hide(); return; }
    csv = p.csv;
    geo = p.geo;
    $('photos-csv').disabled = false;
    const n = p.rows.length;
    const stream = n ? p.rows[0].stream : '';
    $('log-photos-count').textContent = `${n} photo${n === 1 ? '' : 's'}, ${p.flagged} flagged`
      + (p.flagged ? ' (no fused height: see the note column)' : '')
      + ` · ${p.placed} in geo.txt`;
    $('photos-geo').disabled = !geo;
    $('photos-geo-note').textContent = geo ? '' : `no geo.txt: ${p.geoError}`;
    const cols = columns(p.rows);
    // Short enough to stay in view when a narrow screen scrolls the table sideways.
    $('photo-table-caption').textContent = `Every camera trigger (${stream}): fused, smoothed height ± 1σ; the autopilot's logged altitudes.`;
    const table = $('photo-table');
    table.tHead.replaceChildren(el('tr', {}, ...cols.map(([h, , isNum]) => el('th', { scope: 'col', class: isNum ? 'num' : '', text: h }))));
    const body = document.createDocumentFragment();
    p.rows.forEach((r, i) => {
      const cells = cols.map(([h, cell, isNum, scope]) => {
        const text = cell(r, i);
        if (scope === 'row') return el('th', { scope: 'row', text });
        return el('td', { class: h === 'note' ? 'flag' : (isNum ? 'num' : ''), text });
      });
      body.append(el('tr', r.note ? { class: 'flagged' } : {}, ...cells));
    });
    table.tBodies[0].replaceChildren(body);
    $('log-photos-warnings').replaceChildren(...p.warnings.map((w) => el('li', { text: w })));
    $('log-photos').hidden = false;
    hooks.record({ lastPhotos: { count: n, flagged: p.flagged, placed: p.placed } });
  }

  // The table could not be made (a bug upstream, named): said in the section, no downloads.
  function failed(msg) {
    hide();
    $('log-photos-count').textContent = `The photo table could not be made: ${msg}`;
    $('photos-geo-note').textContent = '';
    $('photos-csv').disabled = true;
    $('photos-geo').disabled = true;
    $('photo-table').tBodies[0].replaceChildren();
    $('log-photos').hidden = false;
  }

  $('photos-csv').addEventListener('click', () => { if (csv !== null) download(new Blob([csv], { type: 'text/csv' }), 'photos.csv'); });
  $('photos-geo').addEventListener('click', () => { if (geo) download(new Blob([geo], { type: 'text/plain' }), 'geo.txt'); });

  return { show, hide, failed };
}
