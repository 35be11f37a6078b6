#!/usr/bin/env python3
"""Message counts of every binary log in tests/data, as pyulog and pymavlink read them.

Prints JSON: {"<folder>/<file>": {"reader": "...", "counts": {type: n}, "parameters": n,
"events": {...}}},
with the type named as altfuse names it: `topic_multiid` for ULog, the message type for
DataFlash and MAVLink. `parameters` is the number of distinct parameter names (ULog: the
parameter section and the changes in the data; DataFlash: PARM; MAVLink: PARAM_VALUE).
`events` counts what altfuse reads beside the sensors, as these readers see it: `modes`, the
flight-mode changes (ArduPilot MODE records whose mode differs from the one before; PX4
`vehicle_status.nav_state` changes; MAVLink HEARTBEAT `custom_mode` changes of the autopilot:
component 1, a vehicle MAV_TYPE, autopilot not MAV_AUTOPILOT_INVALID), with `mode_names` as
pymavlink names them (DataFlash: `flightmode` after each MODE; tlog: `mode_string_v10`);
`messages` (MSG; pyulog's logged_messages and tagged ones; STATUSTEXT, distinct time and text),
`photos` (CAM, TRIG; camera_capture; CAMERA_FEEDBACK) and `ranges` (RFND rows per sensor;
distance_sensor; DISTANCE_SENSOR, RANGEFINDER).
tests/binary_logs.rs checks the library's counts against the committed output:

    python3 -m venv /tmp/venv && /tmp/venv/bin/pip install pyulog pymavlink
    /tmp/venv/bin/python tests/data/count_messages.py > tests/data/message_counts.json

Made with pyulog 1.3.0 and pymavlink 2.4.50.
"""

import collections
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))


def ulog(path):
    from pyulog import ULog

    log = ULog(path)
    counts = {f"{d.name}_{d.multi_id}": len(d.data["timestamp"]) for d in log.data_list}
    names = set(log.initial_parameters) | {name for _, name, _ in log.changed_parameters}
    events = {"modes": 0, "messages": 0, "photos": 0, "ranges": 0}
    for d in log.data_list:
        if d.name == "vehicle_status":
            last = None
            for ns in d.data["nav_state"]:
                if ns != last:
                    events["modes"] += 1
                last = ns
        elif d.name == "camera_capture":
            events["photos"] += len(d.data["timestamp"])
        elif d.name == "distance_sensor":
            events["ranges"] += len(d.data["timestamp"])
    tagged = getattr(log, "logged_messages_tagged", {}) or {}
    events["messages"] = len(log.logged_messages) + sum(len(v) for v in tagged.values())
    return {"reader": "pyulog", "counts": counts, "parameters": len(names), "events": events}


def mavlink(path, dataflash):
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(path, dialect="ardupilotmega")
    counts = collections.Counter()
    params = set()
    events = {"modes": 0, "messages": 0, "photos": 0, "ranges": 0}
    mode_names = []
    last_mode = None
    texts = set()
    vehicle_types = set(range(1, 6)) | set(range(7, 18)) | set(range(19, 26)) | {28, 29, 35}
    while True:
        m = conn.recv_match()
        if m is None:
            break
        t = m.get_type()
        counts[t] += 1
        if t == "MODE":
            if m.Mode != last_mode:
                events["modes"] += 1
                mode_names.append(conn.flightmode)
            last_mode = m.Mode
        elif t == "HEARTBEAT":
            if (
                m.get_srcComponent() == 1
                and m.autopilot != 8
                and m.type in vehicle_types
                and m.custom_mode != last_mode
            ):
                events["modes"] += 1
                mode_names.append(mavutil.mode_string_v10(m))
                last_mode = m.custom_mode
        elif t == "MSG":
            texts.add((m.TimeUS, m.Message))
        elif t == "STATUSTEXT":
            texts.add((m._timestamp, m.text))
        elif t in ("CAM", "TRIG", "CAMERA_FEEDBACK"):
            events["photos"] += 1
        elif t == "RFND":
            # Before 4.0 one row holds two sensors (Dist1, Dist2), the second often absent.
            fields = m.get_fieldnames()
            events["ranges"] += 1 + int("Dist2" in fields and m.Dist2 != 0)
        elif t in ("DISTANCE_SENSOR", "RANGEFINDER"):
            events["ranges"] += 1
        if t == "PARM":
            params.add(m.Name)
        elif t == "PARAM_VALUE":
            pid = m.param_id
            params.add(pid.decode() if isinstance(pid, bytes) else pid)
    events["messages"] = len(texts)
    events["mode_names"] = mode_names
    return {
        "reader": "pymavlink",
        "counts": dict(counts),
        "parameters": len(params),
        "events": events,
    }


def main():
    out = {}
    for folder in sorted(os.listdir(HERE)):
        d = os.path.join(HERE, folder)
        if not os.path.isdir(d):
            continue
        for f in sorted(os.listdir(d)):
            path = os.path.join(d, f)
            if f.endswith(".ulg"):
                out[f"{folder}/{f}"] = ulog(path)
            elif f.endswith(".bin"):
                out[f"{folder}/{f}"] = mavlink(path, True)
            elif f.endswith(".tlog"):
                out[f"{folder}/{f}"] = mavlink(path, False)
    json.dump(out, sys.stdout, indent=1, sort_keys=True)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
