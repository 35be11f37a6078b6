// The flight-log worker: reads the dropped files, parses and fuses them in Rust (LogSession) off
// the page's main thread, so a large log never freezes the page. The main thread draws the
// figures this worker returns; cancelling a read terminates the worker.
//
// The first message is {op: 'init', module}: the WebAssembly module the page compiled, so the
// worker fetches nothing; then, for one of the page's two workers, {op: 'warmUp'}. Then {id, op, ...args}; out: {id, ok: true, value, memory} |
// {id, ok: false, error} and, while reading, {id, progress: {phase, done, total}}.
import init, { LogSession } from './pkg/altfuse.js';

// wasm32 has 4 GiB of memory, and reading a log takes up to about 3 times its size in it (the
// samples, the fused track): larger inputs are refused up front with a clear message.
const MAX_BYTES = 700 * 1024 * 1024;

let wasm = null;
let session = null;
let sessionFiles = []; // the File objects of the loaded log (read again for another column map)

// At most `length` bytes of file i from `offset`, read synchronously when the Rust reader asks
// for them: each file is parsed as it is read, a chunk at a time, and never held whole in the
// wasm memory. Every FileReaderSync call costs a round trip to the browser's blob store (about
// 2 ms here), so the file is read in blocks of BLOCK bytes, kept on the JavaScript side, and
// the reader's small chunks are served from the current block.
const BLOCK = 8 * 1024 * 1024;
const reader = new FileReaderSync();
// The time (ms) the last load spent waiting for FileReaderSync (reported with its result, for
// the page benchmark's breakdown).
let blockReadMs = 0;
const chunks = (files) => {
  let block = { index: -1, start: 0, bytes: new Uint8Array(0) };
  blockReadMs = 0;
  return (i, offset, length) => {
    const end = block.start + block.bytes.length;
    // Outside the block, unless the block already reaches the end of the file: read the next one.
    if (block.index !== i || offset < block.start || (offset + length > end && end < files[i].size)) {
      const stop = Math.min(files[i].size, offset + Math.max(BLOCK, length));
      const t = performance.now();
      block = { index: i, start: offset, bytes: new Uint8Array(reader.readAsArrayBuffer(files[i].slice(offset, stop))) };
      blockReadMs += performance.now() - t;
    }
    const from = offset - block.start;
    return block.bytes.subarray(from, from + length);
  };
};

const ops = {
  init() { return null; },
  // Reads and fuses a short synthetic .ulg and forgets it (LogSession.warmUp), once, while the
  // page is idle: the browser then has the reader and the fusion compiled for speed before the
  // first real log (otherwise that log is read in the baseline compiler's code, about twice as
  // slowly). The compiled code is the module's, shared by every worker.
  warmUp() { return LogSession.warmUp(30, [800, 800, 800]); },
  clear() { if (session) session.free(); session = null; sessionFiles = []; return null; },
  async load(id, { files, map }) {
    const total = files.reduce((n, f) => n + f.size, 0);
    if (total > MAX_BYTES) {
      const big = files.reduce((a, b) => (b.size > a.size ? b : a));
      throw new Error(`${files.length > 1 ? `these ${files.length} files are` : `${big.name} is`} ${(total / 1048576).toFixed(0)} MB; `
        + `the browser reads up to ${MAX_BYTES / 1048576} MB of logs at once (WebAssembly's 4 GB memory). `
        + 'Use the command line for bigger logs: altfuse fuse FILE…');
    }
    const fresh = new LogSession();
    // Bytes before file i, for the progress the reader reports (files read, fractional).
    const before = [0];
    for (const f of files) before.push(before[before.length - 1] + f.size);
    const progress = (x) => {
      const i = Math.min(Math.floor(x), files.length - 1);
      const done = Math.min(before[i] + (x - i) * files[i].size, total);
      postMessage({ id, progress: { done, total, file: files[i].name, size: files[i].size, index: i, count: files.length } });
    };
    progress(0);
    const t = performance.now();
    const report = fresh.read(files.map((f) => f.name), files.map((f) => f.size), chunks(files), map, progress);
    const readMs = performance.now() - t;
    if (session) session.free();
    session = fresh;
    sessionFiles = files;
    return { report, bytes: total, readMs, blockReadMs };
  },
  read(id, { map }) { return { report: need().read(sessionFiles.map((f) => f.name), sessionFiles.map((f) => f.size), chunks(sessionFiles), map, null) }; },
  fuse(id, { params, widths }) { return need().fuse(params, widths); },
  window(id, { t0, t1, widths }) { return need().setWindow(t0, t1, widths); },
  figures(id, { widths }) { return need().figures(widths); },
  hover(id, { t }) { return need().hover(t); },
  csv() { return need().csv(); },
  photos() { return need().photos(); },
  fit(id, { params }) { return need().fit(params); },
};

function need() {
  if (!session) throw new Error('no flight log has been read yet');
  return session;
}

let ready = null;

onmessage = async (e) => {
  const { id, op, ...args } = e.data;
  if (op === 'init') ready = init({ module_or_path: args.module }).then((w) => { wasm = w; });
  try {
    if (!ready) throw new Error('the log worker was not initialised');
    await ready;
    const f = ops[op];
    if (!f) throw new Error(`unknown request ${op}`);
    const value = await f(id, args);
    // Packed figures' points move to the page instead of being copied.
    const points = value && (value.points || (value.figures && value.figures.points));
    postMessage({ id, ok: true, value, memory: wasm.memory.buffer.byteLength }, points instanceof Float64Array ? [points.buffer] : []);
  } catch (err) {
    postMessage({ id, ok: false, error: err && err.message ? err.message : String(err) });
  }
};
