// The page's test hooks: `window.altfuse`, which the page tests (tests/e2e) and the benchmark
// (tests/e2e/bench_page.mjs) read. The panels report to it through the object createHooks returns;
// nothing on the page reads it back.
//
// window.altfuse: {ready, redraws, errors, lastRedrawMs, lastSummary, lastLog, lastLoad, lastFit,
// lastPhotos, lastMc, mcDone, mcStartedAt, logMemoryBytes, logWarmUpMs (or logWarmUpError),
// wasmMemoryBytes(), params(), idle(), figureKinds}; lastLog.params is what the log was last fused with.
export function createHooks() {
  const api = { ready: false, redraws: 0, errors: 0, lastRedrawMs: null };
  window.altfuse = api;
  return {
    // A redraw finished: its latency from `startedAt` (the input event, or when the run began),
    // and what it produced (`lastSummary`, `lastLog`).
    redrawn(startedAt, fields = {}) {
      api.lastRedrawMs = performance.now() - startedAt;
      api.redraws += 1;
      Object.assign(api, fields);
    },
    // A run or fuse failed (its message is on the page).
    failed() { api.errors += 1; },
    record(fields) { Object.assign(api, fields); },
    // The page is up: `params()` the current parameters (a copy), `idle()` true when no run, URL
    // write or log request is pending.
    ready({ params, idle, figureKinds }) {
      Object.assign(api, { params, idle, figureKinds, ready: true });
      document.body.dataset.ready = '1';
    },
  };
}
