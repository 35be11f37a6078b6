// Flight modes and logged messages on the page: a MAVLink telemetry log with 18 mode changes
// and 51 STATUSTEXT messages (17 of them errors, as pymavlink reads it) is uploaded; the report
// lists the modes and the messages, the altitude plots carry the modes as shaded bands (their
// light fills cover a good part of the plot) and the messages as ticks, and hovering shows the
// mode and the messages near the cursor.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { serve, launch, openPage, screenshot, ROOT } from './harness.mjs';

const LOG = path.join(ROOT, 'tests/data/ap_phoenix_ubc_20180917_tlog/2018-09-17_16-44-06.tlog');
let srv;
let browser;
before(async () => { srv = await serve(); browser = await launch(); });
after(async () => { await browser?.close(); srv?.close(); });

// The fraction of a canvas's pixels that are a mode band's fill: one of the eight pastel
// colours of src/plot/log_events.rs drawn at 22 % over white (within 3 levels).
async function bandFraction(page, id) {
  return page.evaluate((id) => {
    const pastel = [[174, 199, 232], [255, 187, 120], [152, 223, 138], [255, 152, 150],
      [197, 176, 213], [196, 156, 148], [247, 182, 210], [219, 219, 141]];
    const fills = pastel.map((c) => c.map((v) => 0.78 * 255 + 0.22 * v));
    const c = document.getElementById(id);
    const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    const per = fills.map(() => 0);
    for (let i = 0; i < d.length; i += 4) {
      const k = fills.findIndex((f) => Math.abs(d[i] - f[0]) <= 3 && Math.abs(d[i + 1] - f[1]) <= 3 && Math.abs(d[i + 2] - f[2]) <= 3);
      if (k >= 0) per[k]++;
    }
    const px = d.length / 4;
    return { all: per.reduce((a, b) => a + b, 0) / px, colours: per.filter((n) => n / px > 0.02).length };
  }, id);
}

// Pixels of the error tick's red (214, 39, 40) in the top fifth of a canvas.
async function redTicks(page, id) {
  return page.evaluate((id) => {
    const c = document.getElementById(id);
    const h = Math.round(c.height / 5);
    const d = c.getContext('2d').getImageData(0, 0, c.width, h).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (Math.abs(d[i] - 214) < 8 && Math.abs(d[i + 1] - 39) < 8 && Math.abs(d[i + 2] - 40) < 8) n++;
    return n;
  }, id);
}

test('modes are shaded bands and messages are marks on the altitude plots', async () => {
  if (!fs.existsSync(LOG)) throw new Error(`fixture ${LOG} is missing: tests/data is part of the repository`);
  const { page, errors } = await openPage(browser, srv.url);
  await page.click('#tab-log');
  const redraws = await page.evaluate(() => window.altfuse.redraws);
  await page.setInputFiles('#log-files', [LOG]);
  await page.waitForFunction((n) => window.altfuse.redraws > n, redraws, { timeout: 60000 });
  const report = await page.$eval('#log-report', (e) => e.textContent);
  assert.match(report, /modes: 18 changes: STABILIZE at 0\.0 s, LOITER at 146\.6 s, AUTO at 149\.2 s/);
  assert.match(report, /messages: 51 \(17 errors, 0 warnings\)/);
  assert.match(report, /error PreArm: Throttle below Failsafe/);
  for (const id of ['plot-log-altitude', 'plot-log-height']) {
    const bands = await bandFraction(page, id);
    assert.ok(bands.all > 0.2, `${id}: mode bands cover ${bands.all}`);
    // STABILIZE and AUTO, the modes that last, in two colours.
    assert.ok(bands.colours >= 2, `${id}: ${bands.colours} band colour(s)`);
    assert.ok(await redTicks(page, id) > 20, `${id}: no error ticks`);
  }
  // The innovations figure has no bands.
  assert.ok((await bandFraction(page, 'plot-log-innovations')).all < 0.01);
  // Hover across the altitude plot: the mode is always said; an error message somewhere.
  // The plot may sit below the fold (the status above it lists the noise taken from the log).
  await page.locator('#plot-log-altitude').scrollIntoViewIfNeeded();
  const box = await page.locator('#plot-log-altitude').boundingBox();
  const seen = new Set();
  for (let k = 1; k < 120; k++) {
    await page.mouse.move(box.x + (box.width * k) / 120, box.y + box.height / 2);
    await page.waitForTimeout(15);
    const tip = await page.evaluate(() => [...document.querySelectorAll('.tooltip')].map((t) => t.textContent).join(' '));
    for (const m of tip.match(/mode: [A-Z_]+|error at [0-9.]+ s/g) || []) seen.add(m.startsWith('error') ? 'error' : m);
  }
  assert.ok(seen.has('mode: STABILIZE') && seen.has('mode: AUTO'), [...seen].join(', '));
  assert.ok(seen.has('error'), [...seen].join(', '));
  await page.mouse.move(box.x + box.width * 0.42, box.y + box.height / 2);
  await page.waitForTimeout(200);
  await screenshot(page, 'log-events-tlog');
  assert.deepEqual(errors, []);
});
