#!/usr/bin/env python3
"""`altfuse batch` on N copies of the shared logs (tests/data, symbolic links under
target/bench/batch, so the copies share the page cache and the timing is of the fusion): wall
time with --threads 1 and --threads C (C = the core count), the speed-up, and whether both
summaries agree. Prints one JSON line. Usage: batch_cli.py N"""
import csv
import io
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
n = int(sys.argv[1])
data, root = ROOT / "tests/data", ROOT / "target/bench/batch"
shutil.rmtree(root, ignore_errors=True)
flights = sorted(p for p in data.iterdir() if p.is_dir())
for k in range(n):
    for f in flights:
        dest = root / f"copy{k:04}" / f.name
        dest.mkdir(parents=True)
        for file in f.iterdir():
            if file.is_file():
                (dest / file.name).symlink_to(file)
cores = os.cpu_count() or 1
exe = str(ROOT / "target/release/altfuse")
out = {}
for threads in (1, cores):
    summary = root.parent / f"batch_{threads}.csv"
    t0 = time.perf_counter()
    subprocess.run([exe, "batch", "--threads", str(threads), "--out", str(summary), str(root)], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    out[threads] = (time.perf_counter() - t0, summary.read_text())
rows = out[1][1].strip().splitlines()
failed = sum(1 for r in csv.DictReader(io.StringIO(out[1][1])) if r.get("error"))
shutil.rmtree(root, ignore_errors=True)
print(json.dumps({"copies": n, "flights": len(rows) - 1, "cores": cores, "t1_s": out[1][0], "tn_s": out[cores][0],
                  "speedup": out[1][0] / out[cores][0], "failed": failed, "same_rows": sorted(rows) == sorted(out[cores][1].strip().splitlines())}))
