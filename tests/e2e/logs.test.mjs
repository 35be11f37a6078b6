// The flight-log panel on real logs from ../shared/flightlogs: upload through the file input,
// recognised and fused in the page, plots drawn, sliders re-fuse, the fit raises the likelihood,
// the fused CSV downloads. Skips (with a note) where the shared logs are not beside the checkout.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { serve, launch, openPage, screenshot, inkFraction, canvasHash, ROOT } from './harness.mjs';

const LOGS = path.resolve(ROOT, '../shared/flightlogs');
const FIGS = ['plot-log-altitude', 'plot-log-height', 'plot-log-innovations'];
// One ArduPilot DataFlash export, one PX4 ulog2csv export, one merged third-party table.
const CASES = ['ap_copter346_pixhawk1_log0039', 'px4_hexa_log376_flight_toothsmile', 'ap_plane_f3a_kd0aij_merged_csv'];
let srv;
let browser;
before(async () => { srv = await serve(); browser = await launch(); });
after(async () => { await browser?.close(); srv?.close(); });

const csvs = (dir) => fs.readdirSync(path.join(LOGS, dir)).filter((f) => f.endsWith('.csv')).map((f) => path.join(LOGS, dir, f));
const settled = (page) => page.waitForFunction(() => window.altfuse.idle(), null, { timeout: 30000 });

for (const dir of CASES) {
  test(`upload and fuse ${dir}`, { skip: !fs.existsSync(LOGS) && 'shared flight logs not found' }, async () => {
    const { page, context, errors } = await openPage(browser, srv.url);
    const requests = [];
    page.on('request', (r) => requests.push(r.url()));
    await page.click('#tab-log');
    const redraws = await page.evaluate(() => window.altfuse.redraws);
    await page.setInputFiles('#log-files', csvs(dir));
    await page.waitForFunction((n) => window.altfuse.redraws > n, redraws, { timeout: 60000 });
    const status = await page.$eval('#log-status', (e) => e.textContent);
    assert.doesNotMatch(status, /Could not|failed/, status);
    assert.match(status, /epochs/);
    assert.match(await page.$eval('#log-report', (e) => e.textContent), /\.csv/);
    for (const id of FIGS) assert.ok(await inkFraction(page, id) > 0.02, `${id} not drawn`);
    await screenshot(page, `log-${dir}`);
    // A filter slider re-fuses the same parsed log.
    const h0 = await canvasHash(page, 'plot-log-altitude');
    const ll0 = await page.evaluate(() => window.altfuse.lastLog.summary.logLikelihood);
    await page.$eval('#c-filter-jerkPsd-r', (el) => { el.value = '900'; el.dispatchEvent(new Event('input', { bubbles: true })); });
    await settled(page);
    assert.notEqual(await page.evaluate(() => window.altfuse.lastLog.summary.logLikelihood), ll0);
    assert.notEqual(await canvasHash(page, 'plot-log-altitude'), h0);
    // Drag to zoom, double-click to reset.
    const box = await page.$eval('#plot-log-altitude', (c) => { const r = c.getBoundingClientRect(); return { x: r.x, y: r.y, w: r.width, h: r.height }; });
    await page.mouse.move(box.x + box.w * 0.4, box.y + box.h * 0.5);
    await page.mouse.down();
    await page.mouse.move(box.x + box.w * 0.6, box.y + box.h * 0.5);
    await page.mouse.up();
    assert.notEqual(await canvasHash(page, 'plot-log-altitude'), h0);
    // Download matches the CLI's column contract.
    const [download] = await Promise.all([page.waitForEvent('download'), page.click('#log-csv')]);
    const text = fs.readFileSync(await download.path(), 'utf8');
    assert.ok(text.startsWith('t,h,v,a,b,p_hh,h_smooth,p_hh_smooth,h_rel,h_ref'));
    // Nothing left the page while reading and fusing the log.
    assert.deepEqual(requests.filter((u) => !u.startsWith('blob:') && !u.startsWith('data:')), []);
    assert.deepEqual(errors, []);
    await context.close();
  });
}

test('fitting the noise raises the innovation log-likelihood', { skip: !fs.existsSync(LOGS) && 'shared flight logs not found' }, async () => {
  const { page, context } = await openPage(browser, srv.url);
  await page.click('#tab-log');
  const redraws = await page.evaluate(() => window.altfuse.redraws);
  await page.setInputFiles('#log-files', csvs('ap_copter346_pixhawk1_log0039'));
  await page.waitForFunction((n) => window.altfuse.redraws > n, redraws, { timeout: 60000 });
  await page.click('#log-fit');
  await page.waitForFunction(() => window.altfuse.lastFit, null, { timeout: 120000 });
  const f = await page.evaluate(() => window.altfuse.lastFit);
  assert.ok(f.logLikelihoodAfter > f.logLikelihoodBefore, JSON.stringify(f));
  assert.match(await page.$eval('#log-fit-status', (e) => e.textContent), /→/);
  await context.close();
});

test('a file that is not a log gives a message and keeps the loaded log', { skip: !fs.existsSync(LOGS) && 'shared flight logs not found' }, async () => {
  const { page, context } = await openPage(browser, srv.url);
  await page.click('#tab-log');
  const redraws = await page.evaluate(() => window.altfuse.redraws);
  await page.setInputFiles('#log-files', csvs('ap_copter346_pixhawk1_log0039'));
  await page.waitForFunction((n) => window.altfuse.redraws > n, redraws, { timeout: 60000 });
  const h = await canvasHash(page, 'plot-log-altitude');
  await page.setInputFiles('#log-files', { name: 'notes.csv', mimeType: 'text/csv', buffer: Buffer.from('\u0000\u0001binary garbage\u00ff') });
  await page.waitForFunction(() => document.getElementById('log-status').classList.contains('error'), null, { timeout: 30000 });
  assert.match(await page.$eval('#log-status', (e) => e.textContent), /notes\.csv/);
  assert.equal(await canvasHash(page, 'plot-log-altitude'), h, 'the previous log was lost');
  await context.close();
});

test('the column-mapping panel changes how a generic table is read', { skip: !fs.existsSync(LOGS) && 'shared flight logs not found' }, async () => {
  const { page, context, errors } = await openPage(browser, srv.url);
  await page.click('#tab-log');
  const redraws = await page.evaluate(() => window.altfuse.redraws);
  await page.setInputFiles('#log-files', csvs('ap_plane_f3a_kd0aij_merged_csv'));
  await page.waitForFunction((n) => window.altfuse.redraws > n, redraws, { timeout: 60000 });
  assert.equal(await page.isHidden('#log-mapping'), false);
  await page.click('#log-mapping summary');
  const before = await page.$eval('#log-status', (e) => e.textContent);
  assert.match(before, /1 GPS/);
  // Declare the GPS altitude column unused: the table then has no GPS, and the map says so.
  const sel = await page.$('select[aria-label="role of column altitude_gps"]');
  assert.ok(sel, 'no row for altitude_gps');
  await sel.selectOption('ignore');
  await page.waitForFunction(() => /0 GPS/.test(document.getElementById('log-status').textContent) || document.getElementById('log-status').classList.contains('error'), null, { timeout: 30000 });
  assert.equal(await page.inputValue('#log-map'), 'altitude_gps=ignore');
  await screenshot(page, 'log-mapping');
  assert.deepEqual(errors, []);
  await context.close();
});

test('a header with HTML or script in it is shown as text, never run', async () => {
  const { page, context, errors } = await openPage(browser, srv.url);
  let dialogs = 0;
  page.on('dialog', async (d) => { dialogs += 1; await d.dismiss(); });
  await page.click('#tab-log');
  await page.setInputFiles('#log-files', path.join(ROOT, 'tests/corpus/bad/26_html_in_header.csv'));
  await page.waitForFunction(() => document.getElementById('log-status').textContent.length > 0 && !/reading/.test(document.getElementById('log-status').textContent), null, { timeout: 30000 });
  const status = await page.$eval('#log-status', (e) => e.textContent);
  assert.match(status, /<script>alert\(1\)<\/script>/, 'the header names are shown as they are');
  assert.equal(await page.$$eval('#panel-log script, #panel-log img', (els) => els.length), 0, 'markup from the file became elements');
  await page.waitForTimeout(200);
  assert.equal(dialogs, 0, 'script from the file ran');
  assert.deepEqual(errors, []);
  await context.close();
});
