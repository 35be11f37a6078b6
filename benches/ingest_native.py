#!/usr/bin/env python3
"""Native log ingest: runs `benches/tools/fuse_timing.rs` (parse, then fuse + smooth) on a folder's CSVs
or on one log file (a .ulg)
and records its wall time and peak RSS (the VmHWM the child reports; getrusage of the child
counts this Python's own ~14 MB, from the fork before the exec, and is the fallback).
Usage: ingest_native.py LABEL DIR|FILE"""
import glob
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
label, d = sys.argv[1], sys.argv[2]
files = [d] if Path(d).is_file() else sorted(glob.glob(f"{d}/*.csv"))
t0 = time.perf_counter()
out = subprocess.run([str(ROOT / "target/release/examples/fuse_timing"), *files], capture_output=True, text=True, check=True).stdout
wall = time.perf_counter() - t0
rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024
# "N bytes: parse X s, fuse + smooth Y s, E epochs, I innovations, peak RSS R bytes"
parts = out.split()
nbytes, parse_s, fuse_s = int(parts[0]), float(parts[3]), float(parts[8])
if "RSS" in parts and parts[parts.index("RSS") + 1].isdigit():
    rss = int(parts[parts.index("RSS") + 1])
print(json.dumps({"label": label, "bytes": nbytes, "parse_s": parse_s, "fuse_s": fuse_s, "wall_s": wall,
                  "mb_per_s": nbytes / 1e6 / (parse_s + fuse_s), "read_mb_per_s": nbytes / 1e6 / parse_s, "peak_rss_bytes": rss}))
