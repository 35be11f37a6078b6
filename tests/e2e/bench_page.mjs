// Page benchmark (not a test): time from a slider's input event to the finished redraw of every
// plot, 50 moves per sampling rate, in Debian's headless Chromium; plus the wasm size.
// Usage: node tests/e2e/bench_page.mjs [out.json]   (serves dist/; run `make site` first)
import fs from 'node:fs';
import path from 'node:path';
import zlib from 'node:zlib';
import { serve, launch, openPage, DIST } from './harness.mjs';

const MOVES = 50;
const quantile = (xs, q) => { const s = [...xs].sort((a, b) => a - b); return s[Math.min(s.length - 1, Math.floor(q * s.length))]; };

const srv = await serve();
const browser = await launch();
const { page } = await openPage(browser, srv.url);
const results = [];
for (const [label, dt] of [['10 Hz', '0.1'], ['100 Hz', '0.01'], ['1 kHz', '0.001']]) {
  await page.fill('#c-scenario-dt', dt);
  await page.dispatchEvent('#c-scenario-dt', 'change');
  await page.waitForTimeout(300);
  const samples = await page.evaluate(async (moves) => {
    const el = document.getElementById('c-sensors-gpsVar-0-r');
    const out = [];
    for (let i = 0; i < moves; i++) {
      await new Promise((r) => setTimeout(r, 20)); // a fresh frame: the handler runs at once
      el.value = String(400 + (i % 2) * 300 + i);
      const t0 = performance.now();
      el.dispatchEvent(new Event('input', { bubbles: true }));
      const t1 = performance.now();
      const s = window.altfuse.lastSummary;
      out.push([t1 - t0, s.simulateMs, s.drawMs]);
    }
    return out;
  }, MOVES);
  const total = samples.map((s) => s[0]);
  const sim = samples.map((s) => s[1]);
  const draw = samples.map((s) => s[2]);
  const n = await page.evaluate(() => window.altfuse.lastSummary.metrics.samples);
  results.push({ rate: label, samples: n, medianMs: quantile(total, 0.5), p95Ms: quantile(total, 0.95),
    simulateMedianMs: quantile(sim, 0.5), drawMedianMs: quantile(draw, 0.5) });
}
const wasm = fs.readFileSync(path.join(DIST, 'pkg/altfuse_bg.wasm'));
const page_files = ['index.html', 'app.js', 'style.css', 'pkg/altfuse.js', 'pkg/altfuse_bg.wasm'];
const gz = (f) => zlib.gzipSync(fs.readFileSync(path.join(DIST, f)), { level: 9 }).length;
const size = { wasmBytes: wasm.length, wasmGzipBytes: gz('pkg/altfuse_bg.wasm'), pageGzipBytes: page_files.reduce((a, f) => a + gz(f), 0) };
await browser.close();
srv.close();

const out = { date: new Date().toISOString(), chromium: '/usr/bin/chromium', moves: MOVES, results, size };
if (process.argv[2]) fs.writeFileSync(process.argv[2], JSON.stringify(out, null, 2));
console.log('| rate | samples | input→redraw median (ms) | p95 (ms) | simulate median (ms) | draw median (ms) |');
console.log('|---|---|---|---|---|---|');
for (const r of results) console.log(`| ${r.rate} | ${r.samples} | ${r.medianMs.toFixed(1)} | ${r.p95Ms.toFixed(1)} | ${r.simulateMedianMs.toFixed(1)} | ${r.drawMedianMs.toFixed(1)} |`);
console.log(`wasm ${size.wasmBytes} B (${size.wasmGzipBytes} B gzip); whole page ${size.pageGzipBytes} B gzip`);
