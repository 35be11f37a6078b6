// The photo table on the page: the synthetic survey (tests/data/synthetic_survey, a CAM trigger
// every 2 s on the lawn-mower legs) is uploaded through the file input. The Photos section has one
// row per trigger of the CAM table (counted here from the file itself); photos.csv and geo.txt
// download as the debug CLI's `altfuse photos` writes them for the same parameters, byte for
// byte; a change of the height reference or a slider refreshes the table; the altitude plot
// carries a tick per photo along its bottom edge and hovering there names the image with the
// table's height; a trigger after the log's end is flagged with its note; at tablet width the
// table scrolls inside its box; a log without camera triggers shows no Photos section. Needs the
// debug CLI (`cargo build`).
//
// "Byte for byte" holds for every cell but the last digits of the fused numbers: the browser's
// libm (wasm32: Rust's own, from musl) and the native one (glibc) round pow/exp differently in
// the last bit, and the difference grows to ~1e-14 relative over the filter's steps (the paper
// experiment's CSV test, page.test.mjs, allows 1e-9 for the same reason). So the files must
// have the same lines, the same text and empty cells byte for byte, the logged values copied
// through byte for byte, and the fused numbers equal to 1e-9 relative.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { createRequire } from 'node:module';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { serve, launch, openPage, screenshot, ROOT } from './harness.mjs';

const SURVEY = path.join(ROOT, 'tests/data/synthetic_survey');
const NO_TRIGGERS = path.join(ROOT, 'tests/data/ap_copter346_pixhawk1_log0039');
const BIN = path.join(ROOT, 'target/debug/altfuse');
// The magenta of the photo marks (src/plot/log_photos.rs PHOTO_COLOR).
const MAGENTA = [204, 0, 153];
const axeSource = fs.readFileSync(createRequire(import.meta.url).resolve('axe-core/axe.min.js'), 'utf8');

let srv;
let browser;
before(async () => { srv = await serve(); browser = await launch(); });
after(async () => { await browser?.close(); srv?.close(); });

function csvs(folder) {
  if (!fs.existsSync(folder)) throw new Error(`fixture ${folder} is missing: tests/data is part of the repository`);
  const files = fs.readdirSync(folder).filter((f) => f.endsWith('.csv')).sort().map((f) => path.join(folder, f));
  assert.ok(files.length > 0, `no CSV in ${folder}`);
  return files;
}
const settled = (page) => page.waitForFunction(() => window.altfuse.idle(), null, { timeout: 30000 });
async function loadLog(page, files) {
  const redraws = await page.evaluate(() => window.altfuse.redraws);
  await page.setInputFiles('#log-files', files);
  await page.waitForFunction((n) => window.altfuse.redraws > n, redraws, { timeout: 60000 });
  await settled(page);
}
async function downloadText(page, button) {
  const [d] = await Promise.all([page.waitForEvent('download'), page.click(button)]);
  return { name: d.suggestedFilename(), url: d.url(), text: fs.readFileSync(await d.path(), 'utf8') };
}
// `altfuse photos` on the survey with the parameters the page last fused with: {csv, geo}.
function cli(params) {
  if (!fs.existsSync(BIN)) throw new Error(`${BIN} is missing: build the debug CLI first (cargo build)`);
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'altfuse-photos-'));
  fs.writeFileSync(path.join(dir, 'p.json'), JSON.stringify(params));
  execFileSync(BIN, ['photos', ...csvs(SURVEY), '--params', path.join(dir, 'p.json'), '--out', path.join(dir, 'photos.csv'), '--geo', path.join(dir, 'geo.txt')], { stdio: ['ignore', 'ignore', 'pipe'] });
  const out = { csv: fs.readFileSync(path.join(dir, 'photos.csv'), 'utf8'), geo: fs.readFileSync(path.join(dir, 'geo.txt'), 'utf8') };
  fs.rmSync(dir, { recursive: true, force: true });
  return out;
}
// Compares a page download with the CLI's file (`sep`-separated cells): the same lines, each cell
// byte for byte or, where both are numbers, equal to 1e-9 relative. Returns the largest relative
// difference and how many cells were not byte-identical.
function sameFile(page, cli, sep, what) {
  const [a, b] = [page, cli].map((t) => t.split('\n'));
  assert.equal(a.length, b.length, `${what}: ${a.length} lines on the page, ${b.length} from the CLI`);
  let maxRel = 0;
  let inexact = 0;
  let cells = 0;
  for (let i = 0; i < a.length; i++) {
    const [x, y] = [a[i].split(sep), b[i].split(sep)];
    assert.equal(x.length, y.length, `${what} line ${i + 1}`);
    for (let j = 0; j < x.length; j++) {
      cells += 1;
      if (x[j] === y[j]) continue;
      const [u, v] = [Number(x[j]), Number(y[j])];
      assert.ok(x[j] !== '' && y[j] !== '' && Number.isFinite(u) && Number.isFinite(v), `${what} line ${i + 1} cell ${j + 1}: page '${x[j]}', CLI '${y[j]}'`);
      const rel = Math.abs(u - v) / Math.max(1, Math.abs(v));
      assert.ok(rel <= 1e-9, `${what} line ${i + 1} cell ${j + 1}: page ${x[j]}, CLI ${y[j]}`);
      maxRel = Math.max(maxRel, rel);
      inexact += 1;
    }
  }
  return { maxRel, inexact, cells };
}

// The table's body rows as text cells.
const tableRows = (page) => page.$$eval('#photo-table tbody tr', (trs) => trs.map((tr) => [...tr.children].map((c) => c.textContent)));
const headers = (page) => page.$$eval('#photo-table thead th', (ths) => ths.map((th) => th.textContent));

// Pixels of the photo marks' magenta in the bottom 40 % of a canvas: the magenta itself, or
// (a 1-px tick at a whole-pixel x is spread over two columns by the canvas's anti-aliasing)
// magenta over white, (255 − 51a, 255 − 255a, 255 − 102a) for some a ≥ 0.3. No other colour of
// the plot is near that line (the ±2σ band's blue and the lines have b ≥ r or g ≫ 0).
async function magentaBottom(page, id) {
  return page.evaluate(([id, [r0, g0, b0]]) => {
    const c = document.getElementById(id);
    const y0 = Math.round(c.height * 0.6);
    const d = c.getContext('2d').getImageData(0, y0, c.width, c.height - y0).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) {
      const a = (255 - d[i + 1]) / (255 - g0);
      if (a >= 0.3 && Math.abs(d[i] - (255 - a * (255 - r0))) <= 8 && Math.abs(d[i + 2] - (255 - a * (255 - b0))) <= 8) n++;
    }
    return n;
  }, [id, MAGENTA]);
}

test('the survey log shows one table row per camera trigger, and downloads the CLI\'s photos.csv and geo.txt', async (t) => {
  // The triggers, counted from the CAM table itself: one data row per photo.
  const camLines = fs.readFileSync(path.join(SURVEY, 'survey_CAM.csv'), 'utf8').split('\n').filter((l) => l.trim());
  assert.match(camLines[0], /^timestamp,TimeUS,I,Img,/);
  const triggers = camLines.length - 1;
  assert.ok(triggers > 50, `${triggers} triggers`);
  const imgCol = camLines[0].split(',').indexOf('Img');

  const { page, context, errors } = await openPage(browser, srv.url);
  const requests = [];
  page.on('request', (r) => requests.push(r.url()));
  await page.click('#tab-log');
  assert.equal(await page.isHidden('#log-photos'), true, 'the Photos section shows before any log');
  await loadLog(page, csvs(SURVEY));
  assert.equal(await page.isVisible('#log-photos'), true);
  const rows = await tableRows(page);
  assert.equal(rows.length, triggers);
  assert.match(await page.$eval('#log-photos-count', (e) => e.textContent), new RegExp(`^${triggers} photos, 0 flagged · ${triggers} in geo.txt`));
  // Rows in the CAM table's order, named from its Img column with the CLI's default pattern.
  const cols = await headers(page);
  const imageCol = cols.indexOf('image');
  assert.ok(imageCol >= 0, cols.join('|'));
  rows.forEach((r, i) => assert.equal(r[imageCol], `IMG_${camLines[i + 1].split(',')[imgCol].padStart(4, '0')}.JPG`));
  // A real table: a caption, column headers and row headers.
  assert.ok((await page.$eval('#photo-table caption', (c) => c.textContent)).length > 20);
  assert.equal(await page.$$eval('#photo-table thead th[scope=col]', (a) => a.length), cols.length);
  assert.equal(await page.$$eval('#photo-table tbody th[scope=row]', (a) => a.length), triggers);
  // Numbers are right-aligned.
  const align = await page.$eval('#photo-table tbody tr td.num', (td) => getComputedStyle(td).textAlign);
  assert.equal(align, 'right');
  // The long table scrolls inside its box: the box is shorter than the table.
  const box = await page.$eval('.photo-table-wrap', (w) => ({ client: w.clientHeight, scroll: w.scrollHeight, wide: w.scrollWidth > w.clientWidth }));
  assert.ok(box.scroll > box.client && box.client <= 400, JSON.stringify(box));
  assert.equal(box.wide, false, 'the table overflows its box sideways at 1440 px');

  // The downloads are the CLI's bytes for the parameters the page fused with.
  const params = await page.evaluate(() => window.altfuse.lastLog.params);
  const want = cli(params);
  const csv = await downloadText(page, '#photos-csv');
  assert.equal(csv.name, 'photos.csv');
  assert.match(csv.url, /^blob:/);
  const csvDiff = sameFile(csv.text, want.csv, ',', 'photos.csv');
  // The logged values (time, index, name, lat, lon, the autopilot's altitudes, stream) are the
  // same bytes; only fused numbers may differ in their last digits.
  const logged = ['t', 'image', 'image_name', 'lat', 'lon', 'autopilot_alt_msl', 'autopilot_rel_alt', 'autopilot_gps_alt', 'autopilot_agl', 'stream', 'note'];
  const split = (t) => t.trim().split('\n').map((l) => l.split(','));
  const [pageRows, cliRows] = [split(csv.text), split(want.csv)];
  for (const name of logged) {
    const k = pageRows[0].indexOf(name);
    assert.ok(k >= 0, name);
    assert.deepEqual(pageRows.map((r) => r[k]), cliRows.map((r) => r[k]), `column ${name}`);
  }
  assert.equal(csv.text.trim().split('\n').length, triggers + 1);
  const geo = await downloadText(page, '#photos-geo');
  assert.equal(geo.name, 'geo.txt');
  const geoDiff = sameFile(geo.text, want.geo, ' ', 'geo.txt');
  t.diagnostic(`page vs CLI: photos.csv ${csvDiff.inexact} of ${csvDiff.cells} cells not byte-identical, largest relative difference ${csvDiff.maxRel.toExponential(2)}; geo.txt ${geoDiff.inexact} of ${geoDiff.cells}, ${geoDiff.maxRel.toExponential(2)}`);
  // ODM's format: the projection, then `name lon lat z omega phi kappa horz vert` per photo, the
  // vertical accuracy being the photo's fused h_msl_sigma from photos.csv.
  const geoLines = geo.text.trim().split('\n');
  assert.equal(geoLines[0], 'EPSG:4326');
  assert.equal(geoLines.length, triggers + 1);
  const [head, ...data] = csv.text.trim().split('\n').map((l) => l.split(','));
  const sigma = new Map(data.map((r) => [r[head.indexOf('image_name')], Number(r[head.indexOf('h_msl_sigma')])]));
  for (const line of geoLines.slice(1)) {
    const f = line.split(' ');
    assert.equal(f.length, 9, line);
    const vert = Number(f[8]);
    assert.ok(vert > 0 && vert < 20, line); // a 1σ in metres
    assert.equal(vert, sigma.get(f[0]), line);
  }
  // The table's first h MSL ± σ is that row of the CSV, rounded to the centimetre.
  const hCol = cols.indexOf('h MSL ± σ (m)');
  const h0 = Number(data[0][head.indexOf('h_msl')]);
  assert.equal(rows[0][hCol], `${h0.toFixed(2)} ± ${Number(data[0][head.indexOf('h_msl_sigma')]).toFixed(2)}`);

  // Marks: magenta ticks along the bottom of the altitude plot only.
  await page.locator('#plot-log-altitude').scrollIntoViewIfNeeded();
  const ink = await magentaBottom(page, 'plot-log-altitude');
  assert.ok(ink > 100, `${ink} magenta pixels at the bottom of the altitude plot`);
  assert.ok(await magentaBottom(page, 'plot-log-height') < 10, 'photo marks on the height plot');
  // Hovering along the bottom edge in the survey names a photo with the table's height.
  const b = await page.locator('#plot-log-altitude').boundingBox();
  let named = null;
  for (let k = 30; k < 90 && !named; k++) {
    await page.mouse.move(b.x + (b.width * k) / 100, b.y + b.height - 40);
    await page.waitForTimeout(20);
    const tip = await page.evaluate(() => [...document.querySelectorAll('.tooltip')].filter((t) => t.style.display === 'block').map((t) => t.textContent).join(' '));
    const m = tip.match(/photo (IMG_\d{4}\.JPG) at ([0-9.]+) s: ([0-9.]+ ± [0-9.]+) m MSL/);
    if (m) named = m;
  }
  assert.ok(named, 'no tooltip named a photo');
  const row = rows.find((r) => r[imageCol] === named[1]);
  assert.ok(row, `${named[1]} is not in the table`);
  assert.equal(row[hCol], named[3]);
  await page.mouse.move(b.x + b.width * 0.5, b.y + b.height - 40);
  await page.waitForTimeout(300);
  await screenshot(page, 'log-photos-survey');

  // Another height reference re-fuses: the table and the download follow (and still match the CLI).
  await page.selectOption('#log-height-ref', 'gnss');
  await page.waitForFunction(() => window.altfuse.lastLog.params.fusion.heightRef === 'gnss', null, { timeout: 30000 });
  await settled(page);
  const rows2 = await tableRows(page);
  assert.equal(rows2.length, triggers);
  assert.notDeepEqual(rows2.map((r) => r[hCol]), rows.map((r) => r[hCol]), 'the table did not change with the height reference');
  const csv2 = await downloadText(page, '#photos-csv');
  assert.notEqual(csv2.text, csv.text);
  sameFile(csv2.text, cli(await page.evaluate(() => window.altfuse.lastLog.params)).csv, ',', 'photos.csv (gnss)');

  // So does a slider (it turns 'noise from the log' off: the sliders' values are fused).
  const redraws = await page.evaluate(() => window.altfuse.redraws);
  await page.$eval('#c-filter-jerkPsd-r', (e) => { e.value = '900'; e.dispatchEvent(new Event('input', { bubbles: true })); });
  await page.waitForFunction((n) => window.altfuse.redraws > n, redraws, { timeout: 30000 });
  await settled(page);
  const rows3 = await tableRows(page);
  assert.equal(rows3.length, triggers);
  assert.notDeepEqual(rows3.map((r) => r[hCol]), rows2.map((r) => r[hCol]), 'the table did not follow the slider');
  sameFile((await downloadText(page, '#photos-csv')).text, cli(await page.evaluate(() => window.altfuse.lastLog.params)).csv, ',', 'photos.csv (slider)');

  // The section passes axe (no serious or critical violation).
  await page.evaluate(axeSource);
  const violations = await page.evaluate(async () => {
    const r = await window.axe.run('#log-photos', { resultTypes: ['violations'] });
    return r.violations.filter((v) => v.impact === 'serious' || v.impact === 'critical').map((v) => `${v.id}: ${v.nodes.map((n) => n.target.join(' ')).join(', ')}`);
  });
  assert.deepEqual(violations, []);

  // A log without camera triggers: no Photos section, and no marks.
  await loadLog(page, csvs(NO_TRIGGERS));
  assert.match(await page.$eval('#log-status', (e) => e.textContent), /epochs/);
  assert.equal(await page.isHidden('#log-photos'), true, 'a log without triggers shows a Photos section');
  assert.ok(await magentaBottom(page, 'plot-log-altitude') < 10);
  t.diagnostic(`${triggers} photos; ${ink} magenta pixels at the bottom of the altitude plot; hover named ${named[1]} at ${named[2]} s`);
  assert.deepEqual(requests.filter((u) => !u.startsWith('blob:') && !u.startsWith('data:')), []);
  assert.deepEqual(errors, []);
  await context.close();
});

test('a trigger after the log ends is flagged, kept out of geo.txt, and said why in its row', async () => {
  // The survey with one more CAM row (image 121) a second after its last sample (IMU at
  // TimeUS 427 000 000): outside the fused span.
  const files = csvs(SURVEY).map((f) => ({ name: path.basename(f), mimeType: 'text/csv', buffer: fs.readFileSync(f) }));
  const cam = files.find((f) => f.name === 'survey_CAM.csv');
  const lastImu = fs.readFileSync(path.join(SURVEY, 'survey_IMU.csv'), 'utf8').trim().split('\n').pop().split(',')[1];
  assert.equal(lastImu, '427000000');
  cam.buffer = Buffer.concat([cam.buffer, Buffer.from('1700000428.000000,428000000,0,121,300398000,2290,47.3977420,8.5457002,112.40,0.40,111.30,0,0,90\n')]);
  const triggers = cam.buffer.toString('utf8').trim().split('\n').length - 1;
  const { page, context, errors } = await openPage(browser, srv.url);
  await page.click('#tab-log');
  await loadLog(page, files);
  assert.match(await page.$eval('#log-photos-count', (e) => e.textContent), new RegExp(`^${triggers} photos, 1 flagged .* · ${triggers - 1} in geo.txt`));
  const flagged = await page.$$eval('#photo-table tbody tr.flagged', (trs) => trs.map((tr) => [...tr.children].map((c) => c.textContent)));
  assert.equal(flagged.length, 1);
  const cols = await headers(page);
  assert.equal(flagged[0][cols.indexOf('image')], 'IMG_0121.JPG');
  assert.match(flagged[0][cols.indexOf('note')], /^outside the fused span/);
  assert.equal(flagged[0][cols.indexOf('h MSL ± σ (m)')], '—');
  // The autopilot's altitude logged with it is still shown.
  assert.equal(flagged[0][cols.indexOf('autopilot MSL (m)')], '112.40');
  assert.match(await page.$eval('#log-photos-warnings', (e) => e.textContent), /1 of 121 trigger\(s\) of CAM have no fused height/);
  const geo = await downloadText(page, '#photos-geo');
  assert.equal(geo.text.trim().split('\n').length, triggers);
  assert.doesNotMatch(geo.text, /IMG_0121/);
  await page.$eval('.photo-table-wrap', (w) => { w.scrollTop = w.scrollHeight; });
  await page.locator('#log-photos').screenshot({ path: path.join(ROOT, 'tests/e2e/screenshots/log-photos-flagged.png') });
  assert.deepEqual(errors, []);
  await context.close();
});

test('at tablet width the photo table scrolls inside its box and the page does not overflow', async () => {
  const { page, context, errors } = await openPage(browser, srv.url, { width: 768, height: 1000 });
  await page.click('#tab-log');
  await loadLog(page, csvs(SURVEY));
  const m = await page.evaluate(() => {
    const wrap = document.querySelector('.photo-table-wrap');
    const range = document.createRange();
    range.selectNodeContents(document.getElementById('photo-table-caption'));
    return { page: document.documentElement.scrollWidth, inner: window.innerWidth, box: wrap.clientWidth, table: wrap.scrollWidth, caption: range.getBoundingClientRect().width };
  });
  assert.ok(m.page <= m.inner, `the page is ${m.page} px wide in a ${m.inner} px window`);
  assert.ok(m.table > m.box, `the table (${m.table} px) fits its box (${m.box} px): nothing to check`);
  assert.ok(m.caption <= m.box, `the caption (${m.caption} px) is cut off in its ${m.box} px box`);
  await page.locator('#log-photos').screenshot({ path: path.join(ROOT, 'tests/e2e/screenshots/log-photos-tablet.png') });
  assert.deepEqual(errors, []);
  await context.close();
});

test('a log without camera triggers never shows the Photos section', async () => {
  const { page, context, errors } = await openPage(browser, srv.url);
  await page.click('#tab-log');
  await loadLog(page, csvs(NO_TRIGGERS));
  assert.match(await page.$eval('#log-status', (e) => e.textContent), /epochs/);
  assert.equal(await page.isHidden('#log-photos'), true);
  assert.equal(await page.evaluate(() => window.altfuse.lastPhotos), null);
  assert.deepEqual(errors, []);
  await context.close();
});
