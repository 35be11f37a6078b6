// altfuse dashboard, startup: compiles the wasm module once (the page instantiates it, and so
// does each flight-log worker), builds the controls and both panels from pageSpec(), and runs
// every change: at once when nothing ran in this frame (a slider answers with no added latency),
// otherwise coalesced into one run at the next frame. Every number is computed in Rust
// (pkg/altfuse.js); the modules beside this one do DOM, events and files only:
//   controls.js   the parameters, their controls and the URL     dom.js         DOM helpers
//   sim_panel.js  the paper experiment and Monte Carlo           test_hooks.js  window.altfuse
//   log_panel.js  the flight log (its worker: log_worker.js; its photo table: photo_panel.js)
import init, { pageSpec, defaultParams, normalizeParams } from './pkg/altfuse.js';
import { $, clone, errorMessage, sizeCanvases } from './dom.js';
import { createControls } from './controls.js';
import { createSimPanel } from './sim_panel.js';
import { createLogPanel } from './log_panel.js';
import { createHooks } from './test_hooks.js';

async function main() {
  const hooks = createHooks();
  const url = new URL('./pkg/altfuse_bg.wasm', import.meta.url);
  const wasmModule = await WebAssembly.compileStreaming(fetch(url)).catch(async () => WebAssembly.compile(await (await fetch(url)).arrayBuffer()));
  const wasm = await init({ module_or_path: wasmModule });
  hooks.record({ wasmMemoryBytes: () => wasm.memory.buffer.byteLength });
  const spec = pageSpec();

  // ---- running -----------------------------------------------------------------------------------
  let mode = 'sim';
  let pending = false;       // a run waits for the next frame
  let pendingInputAt = null; // the input event the next run answers
  let ranAt = -1;
  const requestRun = (inputAt) => {
    if (inputAt !== undefined) pendingInputAt = inputAt;
    if (pending) return;
    const now = performance.now();
    if (now - ranAt > 16) { ranAt = now; runNow(); return; }
    pending = true;
    requestAnimationFrame(() => { ranAt = performance.now(); runNow(); });
  };

  // A slider moved on the log tab is the user's value: the noise estimated from the log gives way.
  const onChange = (inputAt) => { if (mode === 'log') log.slidersMoved(); requestRun(inputAt); };
  const controls = createControls(spec, defaultParams(), { normalize: normalizeParams, onChange });
  const sim = createSimPanel(spec, { controls, hooks });
  const log = createLogPanel(spec, { wasmModule, controls, hooks });

  function runNow() {
    pending = false;
    const started = pendingInputAt ?? performance.now();
    pendingInputAt = null;
    if (mode === 'log') log.run(started); else sim.run(started);
  }

  function setMode(m) {
    mode = m;
    document.body.classList.toggle('mode-log', m === 'log');
    $('tab-sim').setAttribute('aria-selected', String(m === 'sim'));
    $('tab-log').setAttribute('aria-selected', String(m === 'log'));
    $('panel-sim').hidden = m !== 'sim';
    $('panel-log').hidden = m !== 'log';
    // On a flight log the filter's noise is its own: the sensors are the log's.
    if (m === 'log') controls.unlink();
    sizeCanvases();
    if (m === 'sim' || log.loaded()) requestRun();
  }
  $('tab-sim').addEventListener('click', () => setMode('sim'));
  $('tab-log').addEventListener('click', () => setMode('log'));

  sizeCanvases();
  // Both log workers are ready (their scripts fetched) before the page says it is ready.
  await log.ready;
  new ResizeObserver(() => {
    sizeCanvases();
    sim.redraw();
    log.resized();
  }).observe($('results'));

  runNow();
  hooks.ready({
    params: () => clone(controls.params()),
    idle: () => !pending && controls.idle() && log.idle(),
    figureKinds: sim.figureKinds(),
  });
}

main().catch((e) => {
  const f = $('fatal');
  f.textContent = `altfuse could not start: ${errorMessage(e)}`;
  f.classList.add('shown');
});
