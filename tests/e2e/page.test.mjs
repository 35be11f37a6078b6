// End-to-end tests of the real dashboard in Debian's headless Chromium, driven by playwright-core.
// Serves dist/ (run `make site` first; `make test` does) and takes screenshots into
// tests/e2e/screenshots/ for a person to look at.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import os from 'node:os';
import { serve, launch, openPage, screenshot, inkFraction, canvasHash, ROOT } from './harness.mjs';

const FIGS = ['plot-variance', 'plot-altitude', 'plot-error', 'plot-measurements', 'plot-bias'];
let srv;
let browser;

before(async () => { srv = await serve(); browser = await launch(); });
after(async () => { await browser?.close(); srv?.close(); });

const metricsText = (page) => page.$eval('#metrics tbody', (t) => t.textContent);
// Waits until the page has run everything asked of it and written the URL (no fixed sleeps:
// these machines are sometimes loaded).
const settled = (page) => page.waitForFunction(() => window.altfuse.idle(), null, { timeout: 30000 });

// Moves a slider as a user does: set its position and fire `input`.
async function moveSlider(page, id, pos) {
  await page.$eval(id, (el, pos) => { el.value = String(pos); el.dispatchEvent(new Event('input', { bubbles: true })); }, pos);
  await settled(page);
}

test('loads with no console errors and draws the paper figures', async () => {
  const { page, context, errors } = await openPage(browser, srv.url);
  for (const id of FIGS) {
    const ink = await inkFraction(page, id);
    assert.ok(ink > 0.03, `${id}: only ${ink} of the pixels are drawn`);
  }
  const m = await metricsText(page);
  assert.match(m, /fused estimate \(filter\)/);
  assert.match(await page.$eval('#metrics-extra', (e) => e.textContent), /2001 samples/);
  await screenshot(page, 'desktop-1440');
  assert.deepEqual(errors, []);
  await context.close();
});

test('moving a slider changes the plots and the metrics', async () => {
  const { page, context, errors } = await openPage(browser, srv.url);
  const before = await Promise.all(FIGS.map((id) => canvasHash(page, id)));
  const m0 = await metricsText(page);
  const redraws = await page.evaluate(() => window.altfuse.redraws);
  await moveSlider(page, '#c-sensors-gpsVar-0-r', 900);
  const after = await Promise.all(FIGS.map((id) => canvasHash(page, id)));
  assert.ok(await page.evaluate(() => window.altfuse.redraws) > redraws, 'no redraw after the slider moved');
  assert.notEqual(await metricsText(page), m0, 'metrics unchanged');
  for (let i = 0; i < FIGS.length; i++) assert.notEqual(after[i], before[i], `${FIGS[i]} did not change`);
  // The number box follows the slider, and with the link on the filter's GPS 1 variance too.
  const v = Number(await page.inputValue('#c-sensors-gpsVar-0'));
  assert.ok(v > 1000, `slider at 900/1000 of 1e-2..1e4 gave ${v}`);
  assert.equal(Number(await page.inputValue('#c-filter-gpsVar-0')), v);
  assert.equal(await page.evaluate(() => window.altfuse.lastSummary.reusedSamples), false, 'a sensor change must simulate the sensors again');
  // A filter-only slider keeps the sensor samples (the CSV shows the same measurements).
  const h1 = await canvasHash(page, 'plot-measurements');
  await moveSlider(page, '#c-filter-jerkPsd-r', 800);
  assert.equal(await page.evaluate(() => window.altfuse.lastSummary.reusedSamples), true);
  assert.notEqual(await canvasHash(page, 'plot-measurements'), h1, 'the filtered line did not change');
  await screenshot(page, 'after-slider');
  assert.deepEqual(errors, []);
  await context.close();
});

test('a typed invalid value shows an error next to the control and keeps the plots', async () => {
  const { page, context } = await openPage(browser, srv.url);
  const before = await Promise.all(FIGS.map((id) => canvasHash(page, id)));
  const m0 = await metricsText(page);
  // An emptied box, then text that is not a number (the browser keeps it out of the value and
  // flags badInput): both caught in the page.
  await page.fill('#c-filter-jerkPsd', '');
  let err = await page.$eval('#c-filter-jerkPsd-e', (e) => e.textContent);
  assert.match(err, /enter a number/);
  await page.focus('#c-filter-jerkPsd');
  await page.keyboard.type('e');
  err = await page.$eval('#c-filter-jerkPsd-e', (e) => e.textContent);
  assert.match(err, /not a number/);
  // A number the core refuses: its message, next to the control that caused it.
  await page.fill('#c-filter-jerkPsd', '-5');
  await page.dispatchEvent('#c-filter-jerkPsd', 'change');
  await settled(page);
  err = await page.$eval('#c-filter-jerkPsd-e', (e) => e.textContent);
  assert.match(err, /filter\.jerkPsd/);
  assert.ok(await page.$eval('[data-path="filter.jerkPsd"]', (e) => e.classList.contains('invalid')));
  const after = await Promise.all(FIGS.map((id) => canvasHash(page, id)));
  assert.deepEqual(after, before, 'plots changed after an invalid value');
  assert.equal(await metricsText(page), m0);
  await screenshot(page, 'invalid-value');
  // A valid value clears the error and runs again.
  await page.fill('#c-filter-jerkPsd', '0.001');
  await page.dispatchEvent('#c-filter-jerkPsd', 'change');
  await settled(page);
  assert.equal(await page.$eval('[data-path="filter.jerkPsd"]', (e) => e.classList.contains('invalid')), false);
  await context.close();
});

test('the shared URL restores the parameters', async () => {
  const { page, context } = await openPage(browser, srv.url);
  await page.fill('#c-scenario-seed', '42');
  await page.dispatchEvent('#c-scenario-seed', 'change');
  await page.click('#on-gps2');
  await page.selectOption('#fault-kind', 'step');
  await settled(page);
  const url = page.url();
  assert.match(url, /scenario\.seed=42/);
  const want = await page.evaluate(() => window.altfuse.params());
  const m = await metricsText(page);
  const second = await openPage(browser, url);
  assert.deepEqual(await second.page.evaluate(() => window.altfuse.params()), want);
  assert.equal(await metricsText(second.page), m);
  assert.equal(await second.page.isChecked('#on-gps2'), false);
  assert.equal(await second.page.inputValue('#fault-kind'), 'step');
  // Reset goes back to the paper's preset and clears the hash.
  await second.page.click('#reset');
  await settled(second.page);
  assert.equal(new URL(second.page.url()).hash, '');
  await second.context.close();
  await context.close();
});

test('the CSV download matches the CLI for the same parameters', async () => {
  const { page, context } = await openPage(browser, srv.url);
  await page.fill('#c-scenario-seed', '7');
  await page.dispatchEvent('#c-scenario-seed', 'change');
  await page.fill('#c-scenario-duration', '30');
  await page.dispatchEvent('#c-scenario-duration', 'change');
  await settled(page);
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#download-csv')]);
  const file = await download.path();
  const csv = fs.readFileSync(file, 'utf8');
  const params = await page.evaluate(() => window.altfuse.params());
  const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'altfuse-e2e-'));
  fs.writeFileSync(path.join(dir, 'p.json'), JSON.stringify(params));
  const bin = path.join(ROOT, 'target/debug/altfuse');
  const cli = execFileSync(bin, ['simulate', '--params', path.join(dir, 'p.json'), '--summary', path.join(dir, 's.json')], { encoding: 'utf8' });
  assert.ok(csv.startsWith('t,h_true,v_true,a_true,b_true,gps1,gps2,baro,accel,h,v,a,b,p_hh,p_vv,p_aa,p_bb'));
  assert.equal(csv.trim().split('\n').length, 302, 'header + 301 rows');
  // Same columns, rows and empty cells; numbers equal to 1e-9 (the browser's libm and the
  // native one may round sin/exp/pow differently in the last bit).
  const rows = (t) => t.trim().split('\n').map((l) => l.split(','));
  const [a, b] = [rows(csv), rows(cli)];
  assert.deepEqual(a[0], b[0]);
  assert.equal(a.length, b.length);
  let maxRel = 0;
  for (let i = 1; i < a.length; i++) {
    assert.equal(a[i].length, b[i].length, `row ${i}`);
    for (let j = 0; j < a[i].length; j++) {
      if (a[i][j] === '' || b[i][j] === '') { assert.equal(a[i][j], b[i][j], `row ${i} col ${a[0][j]}`); continue; }
      const [x, y] = [Number(a[i][j]), Number(b[i][j])];
      const rel = Math.abs(x - y) / Math.max(1, Math.abs(y));
      maxRel = Math.max(maxRel, rel);
      assert.ok(rel <= 1e-9, `row ${i} col ${a[0][j]}: page ${x} CLI ${y}`);
    }
  }
  console.log(`CSV page vs CLI: ${a.length - 1} rows, largest relative difference ${maxRel}`);
  await context.close();
});

test('sensor toggles, faults and the gate change the result', async () => {
  const { page, context } = await openPage(browser, srv.url);
  const rmse = () => page.evaluate(() => window.altfuse.lastSummary.metrics.rmse.estimate.afterSettle);
  // Start near the truth: from the paper's 2001 m a gate would reject everything for good.
  await page.fill('#c-filter-x0-0', '500');
  await page.dispatchEvent('#c-filter-x0-0', 'change');
  await settled(page);
  const base = await rmse();
  await page.fill('#fault-magnitude', '300');
  await page.dispatchEvent('#fault-magnitude', 'change');
  await page.selectOption('#fault-kind', 'step');
  await settled(page);
  const faulty = await rmse();
  assert.ok(faulty > 2 * base, `a 300 m step on GPS 1 should hurt: ${faulty} vs ${base}`);
  await page.check('#gate-on');
  await settled(page);
  const gated = await rmse();
  assert.ok(gated < faulty / 2, `the 5σ gate should reject the step: ${gated} vs ${faulty}`);
  assert.ok(await page.evaluate(() => window.altfuse.lastSummary.metrics.rejected) > 100);
  await screenshot(page, 'fault-gated');
  await page.uncheck('#on-baro');
  await settled(page);
  assert.equal(await page.evaluate(() => window.altfuse.lastSummary.metrics.meanNis.baro), null);
  await context.close();
});

test('Monte Carlo runs without freezing the page and shows progress', async () => {
  const { page, context, errors } = await openPage(browser, srv.url);
  await page.fill('#c-scenario-dt', '0.01');
  await page.dispatchEvent('#c-scenario-dt', 'change');
  await page.fill('#mc-runs', '40');
  await page.click('#mc-start');
  // While it runs, the page still answers (a slider move is handled between batches).
  const t0 = Date.now();
  const progress = [];
  while (!(await page.evaluate(() => window.altfuse.mcDone))) {
    progress.push(await page.$eval('#mc-progress', (p) => p.value));
    assert.ok(Date.now() - t0 < 60000, 'Monte Carlo did not finish in 60 s');
    await page.waitForTimeout(20);
  }
  assert.ok(progress.some((v) => v > 0 && v < 1), `no intermediate progress: ${progress.slice(0, 5)}`);
  assert.match(await page.$eval('#mc-status', (e) => e.textContent), /40 runs: RMSE/);
  assert.ok(await inkFraction(page, 'plot-mc-error') > 0.03);
  assert.ok(await inkFraction(page, 'plot-mc-nees') > 0.03);
  await page.$eval('.mc', (e) => e.scrollIntoView());
  await screenshot(page, 'monte-carlo');
  assert.deepEqual(errors, []);
  await context.close();
});

test('tablet width and a high-DPI screen lay out and draw sharply', async () => {
  const { page, context, errors } = await openPage(browser, srv.url, { width: 820, height: 1100, scale: 2 });
  const c = await page.$eval('#plot-altitude', (c) => ({ w: c.width, cw: c.clientWidth, h: c.height, ch: c.clientHeight }));
  assert.equal(c.w, Math.round(c.cw * 2), 'canvas not at device resolution');
  assert.ok(await inkFraction(page, 'plot-altitude') > 0.03);
  // Nothing wider than the viewport.
  const overflow = await page.evaluate(() => document.documentElement.scrollWidth - window.innerWidth);
  assert.ok(overflow <= 0, `page is ${overflow}px wider than the tablet screen`);
  await screenshot(page, 'tablet-820-dpr2');
  assert.deepEqual(errors, []);
  await context.close();
});

test('hovering a plot shows the time and the values under the cursor', async () => {
  const { page, context } = await openPage(browser, srv.url);
  const box = await page.$eval('#plot-altitude', (c) => { const r = c.getBoundingClientRect(); return { x: r.x, y: r.y, w: r.width, h: r.height }; });
  await page.mouse.move(box.x + box.w * 0.5, box.y + box.h * 0.5);
  await settled(page);
  const tip = await page.$eval('#plot-altitude ~ .tooltip', (t) => ({ shown: t.style.display, text: t.textContent }));
  assert.equal(tip.shown, 'block');
  assert.match(tip.text, /t = \d/);
  assert.match(tip.text, /true: 5\d\d/);
  await context.close();
});

test('keyboard: the sliders and number boxes are labelled and work from the keyboard', async () => {
  const { page, context } = await openPage(browser, srv.url);
  const unlabelled = await page.$$eval('#controls input', (els) => els.filter((e) => !(e.labels && e.labels.length) && !e.getAttribute('aria-label')).map((e) => e.id));
  assert.deepEqual(unlabelled, []);
  const m0 = await metricsText(page);
  await page.focus('#c-sensors-baroVar-r');
  await page.keyboard.press('ArrowRight');
  await page.keyboard.press('ArrowRight');
  await settled(page);
  assert.notEqual(await metricsText(page), m0);
  await context.close();
});
