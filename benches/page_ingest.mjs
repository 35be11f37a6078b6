// Page benchmark (not a test): a binary log dropped on the page's log panel, from the file to
// the drawn plots, in Debian's headless Chromium: the page's own time from the file input's
// change to the end of the redraw (hand-off to the worker, read + parse + fuse in the worker,
// figures, drawing), and the worker's memory: its wasm memory after the load (wasm memory never
// shrinks, so this is its peak) and its JS heap, sampled over CDP (Runtime.getHeapUsage on the
// worker targets) every 50 ms during the load, the peak kept.
// Usage: node benches/page_ingest.mjs LABEL FILE [out.json]   (serves dist/; `make site` first)
import fs from 'node:fs';
import { serve, launch, openPage } from '../tests/e2e/harness.mjs';

const [label, file, outPath] = process.argv.slice(2);
if (!file || !fs.existsSync(file)) throw new Error(`${file}: missing (make bench writes target/bench/synth.ulg)`);
const srv = await serve();
const browser = await launch();
const { page, context, errors } = await openPage(browser, srv.url);

// The log workers' JS heaps, over a CDP session that auto-attaches to the page's workers.
const cdp = await context.newCDPSession(page);
const sessions = new Set();
const pending = new Map();
let nextId = 1;
cdp.on('Target.attachedToTarget', (e) => { if (e.targetInfo.type === 'worker') sessions.add(e.sessionId); });
cdp.on('Target.detachedFromTarget', (e) => sessions.delete(e.sessionId));
cdp.on('Target.receivedMessageFromTarget', (e) => {
  const m = JSON.parse(e.message);
  if (pending.has(m.id)) { pending.get(m.id)(m.result); pending.delete(m.id); }
});
const heap = (sessionId) => new Promise((resolve) => {
  const id = nextId++;
  pending.set(id, resolve);
  cdp.send('Target.sendMessageToTarget', { sessionId, message: JSON.stringify({ id, method: 'Runtime.getHeapUsage' }) }).catch(() => resolve(null));
  setTimeout(() => { pending.delete(id); resolve(null); }, 2000);
});
await cdp.send('Target.setAutoAttach', { autoAttach: true, waitForDebuggerOnStart: false, flatten: false });
await page.waitForTimeout(500);

await page.click('#tab-log');
// The page warms its log worker's code up at start (log_worker.js, warmUp): a user opens a file
// dialog after the page is up, not within its first second, so the file is given after that.
await page.waitForFunction(() => window.altfuse.logWarmUpMs || window.altfuse.logWarmUpError, null, { timeout: 60000 });
const warmUp = await page.evaluate(() => window.altfuse.logWarmUpMs ?? window.altfuse.logWarmUpError);
const before = await page.evaluate(() => window.altfuse.redraws);
let peakHeap = 0;
let sampling = true;
// The worker's wasm memory as each of its replies reports it (the read's, then the fuse's):
// which phase leaves it where it ends. The page records it with Object.assign, which calls a
// setter: every value is kept, however quickly the next reply follows.
await page.evaluate(() => {
  const seen = [];
  let last = window.altfuse.logMemoryBytes;
  window.altfuseMemorySeen = seen;
  Object.defineProperty(window.altfuse, 'logMemoryBytes', {
    configurable: true,
    enumerable: true,
    get: () => last,
    set: (v) => { last = v; seen.push(v); },
  });
});
const sampler = (async () => {
  while (sampling) {
    for (const s of [...sessions]) {
      const h = await heap(s);
      if (h) peakHeap = Math.max(peakHeap, h.usedSize);
    }
    await new Promise((r) => setTimeout(r, 50));
  }
})();
const t0 = Date.now();
await page.setInputFiles('#log-files', [file]);
await page.waitForFunction((n) => window.altfuse.redraws > n && window.altfuse.lastLoad, before, { timeout: 300000 });
const wallMs = Date.now() - t0;
sampling = false;
await sampler;
const load = await page.evaluate(() => window.altfuse.lastLoad);
// The worker's wasm memory at the end of each phase of the fusion (LogSession::fuse).
const fusePhases = await page.evaluate(() => window.altfuse.lastLog?.memoryPhases ?? []);
const memorySeen = await page.evaluate(() => window.altfuseMemorySeen);
const report = await page.evaluate(() => document.getElementById('log-status')?.textContent?.slice(0, 400) ?? '');
const drawn = await page.evaluate(() => [...document.querySelectorAll('canvas')].filter((c) => c.width > 0).length);
await browser.close();
srv.close();
if (errors.length) throw new Error(`page errors: ${errors.join('; ')}`);
const bytes = fs.statSync(file).size;
const out = { label, file, bytes, wallMs, warmUpMs: warmUp, ...load, totalMs: load.handOffMs + load.readParseFuseDrawMs, workerJsHeapPeakBytes: peakHeap, wasmMemorySeenBytes: memorySeen, wasmMemoryFusePhases: fusePhases, canvases: drawn, report };
out.memoryRatio = (out.wasmMemoryBytes + peakHeap) / bytes;
if (outPath) fs.writeFileSync(outPath, JSON.stringify(out, null, 2));
console.log(`${label}: ${(bytes / 1e6).toFixed(1)} MB (page warm-up ${typeof warmUp === 'number' ? warmUp.toFixed(0) + ' ms' : warmUp}), file → drawn plots ${out.totalMs.toFixed(0)} ms (hand-off ${load.handOffMs.toFixed(0)}, read ${load.readMs?.toFixed(0)} of which FileReaderSync ${load.blockReadMs?.toFixed(0)}, fuse → drawn ${load.fuseRoundTripMs?.toFixed(0)} of which fuse ${load.fuseMs?.toFixed(0)} and draw ${load.drawMs?.toFixed(0)}; node wall ${wallMs} ms); worker wasm memory ${(out.wasmMemoryBytes / 1e6).toFixed(0)} MB (as the replies came: ${memorySeen.map((m) => (m / 1e6).toFixed(0)).join(' → ')} MB) + JS heap peak ${(peakHeap / 1e6).toFixed(1)} MB = ${out.memoryRatio.toFixed(2)}× the file`);
if (fusePhases.length) console.log(`  wasm memory in the fuse: ${fusePhases.map(([n, b]) => `${n} ${(b / 1e6).toFixed(0)}`).join(' → ')} MB`);
