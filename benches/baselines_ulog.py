#!/usr/bin/env python3
"""The Python baseline for reading a .ulg: pyulog's parse of the topics altfuse reads, then one
pandas DataFrame per topic instance (what a notebook does before any fusion). Prints one JSON
line: seconds for each part, MB/s and peak RSS. Usage: baselines_ulog.py FILE.ulg"""
import json
import os
import resource
import sys
import time

import pandas as pd
from pyulog import ULog

# The topics altfuse keeps as tables (src/logs/binary/ulog.rs, TABLES).
TOPICS = ["vehicle_air_data", "sensor_baro", "vehicle_gps_position", "sensor_gps", "sensor_combined",
          "sensor_accel", "vehicle_attitude", "vehicle_local_position", "vehicle_global_position"]
path = sys.argv[1]
t0 = time.perf_counter()
u = ULog(path, TOPICS)
t1 = time.perf_counter()
frames = {f"{d.name}_{d.multi_id}": pd.DataFrame(d.data) for d in u.data_list}
t2 = time.perf_counter()
rows = sum(len(f) for f in frames.values())
size = os.path.getsize(path)
print(json.dumps({"file": path, "bytes": size, "parse_s": t1 - t0, "frames_s": t2 - t1, "total_s": t2 - t0,
                  "rows": rows, "mb_per_s": size / 1e6 / (t2 - t0),
                  "peak_rss_bytes": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024}))
