// The three binary formats straight from the vehicle, uploaded through the page's file input:
// a PX4 ULog, an ArduPilot DataFlash log and a MAVLink telemetry log are each recognised by
// their content, read in the log worker and fused; the report names the format, the firmware and
// the height parameters, and the three log figures are drawn.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { serve, launch, openPage, screenshot, inkFraction, ROOT } from './harness.mjs';

const LOGS = path.join(ROOT, 'tests/data');
const FIGS = ['plot-log-altitude', 'plot-log-height', 'plot-log-innovations'];
const CASES = [
  ['px4_aero_rangefinder_esc_status/esc_status_log.ulg', /ULog|Px4|PX4/, /EKF2_/],
  ['ap_copter346_pixhawk1_log0039/log_0039.bin', /DataFlash|ArduPilot/, /EK2_/],
  ['ap_phoenix_ubc_20180917_tlog/2018-09-17_16-44-06.tlog', /[Tt]log|MAVLink|Mavlink/, /EK2_/],
];
let srv;
let browser;
before(async () => { srv = await serve(); browser = await launch(); });
after(async () => { await browser?.close(); srv?.close(); });

for (const [file, format, params] of CASES) {
  test(`a ${path.extname(file)} log from the vehicle is read and fused in the page`, async () => {
    const full = path.join(LOGS, file);
    if (!fs.existsSync(full)) throw new Error(`fixture ${full} is missing: tests/data is part of the repository`);
    const { page, errors } = await openPage(browser, srv.url);
    await page.click('#tab-log');
    const redraws = await page.evaluate(() => window.altfuse.redraws);
    await page.setInputFiles('#log-files', [full]);
    await page.waitForFunction((n) => window.altfuse.redraws > n, redraws, { timeout: 60000 });
    const status = await page.$eval('#log-status', (e) => e.textContent);
    assert.doesNotMatch(status, /Could not|failed/, status);
    assert.match(status, /epochs/);
    const report = await page.$eval('#log-report', (e) => e.textContent);
    assert.match(report, format, report.slice(0, 400));
    assert.match(report, params, 'the height parameters are listed');
    assert.match(report, new RegExp(path.basename(file).replace(/[.]/g, '[.]')));
    for (const id of FIGS) assert.ok(await inkFraction(page, id) > 0.02, `${id} not drawn`);
    await screenshot(page, `log-binary-${path.extname(file).slice(1)}`);
    assert.deepEqual(errors, []);
  });
}

// The page reads and fuses a short synthetic .ulg in a worker at start (log_worker.js, warmUp) so
// that the first real log runs in optimised code: it must finish, without an error, and leave the
// page as it was (no log loaded, nothing drawn in the log panel's status).
test('the log worker warms up at start without an error and loads nothing', async () => {
  const { page, errors } = await openPage(browser, srv.url);
  await page.waitForFunction(() => window.altfuse.logWarmUpMs !== undefined || window.altfuse.logWarmUpError !== undefined, null, { timeout: 60000 });
  const { ms, error, lastLoad } = await page.evaluate(() => ({ ms: window.altfuse.logWarmUpMs, error: window.altfuse.logWarmUpError, lastLoad: window.altfuse.lastLoad }));
  assert.equal(error, undefined, `warm-up failed: ${error}`);
  assert.ok(Number.isFinite(ms) && ms > 0, `warm-up time ${ms}`);
  assert.equal(lastLoad, undefined, 'the warm-up is not a load');
  assert.doesNotMatch(await page.$eval('#log-status', (e) => e.textContent), /warm-up|epochs/);
  assert.deepEqual(errors, []);
});

// The aero ULog has a downward rangefinder: the status names it (its NIS and noise source), and
// the height reference `range` fuses it as the height.
test('the rangefinder of the aero ULog is fused, and the range height reference is offered', async () => {
  const full = path.join(LOGS, CASES[0][0]);
  if (!fs.existsSync(full)) throw new Error(`fixture ${full} is missing: tests/data is part of the repository`);
  const { page, errors } = await openPage(browser, srv.url);
  await page.click('#tab-log');
  let redraws = await page.evaluate(() => window.altfuse.redraws);
  await page.setInputFiles('#log-files', [full]);
  await page.waitForFunction((n) => window.altfuse.redraws > n, redraws, { timeout: 60000 });
  let status = await page.$eval('#log-status', (e) => e.textContent);
  assert.match(status, /rangefinder distance_sensor_0 \(terrain filter\): \d+\/\d+ used, mean NIS/, status);
  redraws = await page.evaluate(() => window.altfuse.redraws);
  await page.selectOption('#log-height-ref', 'range');
  await page.waitForFunction((n) => window.altfuse.redraws > n, redraws, { timeout: 60000 });
  status = await page.$eval('#log-status', (e) => e.textContent);
  assert.match(status, /height reference range/, status);
  assert.match(status, /\(height reference\)/, status);
  await screenshot(page, 'log-binary-ulg-range');
  assert.deepEqual(errors, []);
});
