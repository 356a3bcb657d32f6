"""Reads C3D files with an independent reader and prints what it saw as JSON.

Usage: python3 read_c3d.py ezc3d|pyc3d FILE...

One JSON object per line and file: frames, point count, rate, labels,
events, analog channels and rate, PROCESSING values, and per point the
number of valid samples and the x, y, z sums over valid samples with finite
coordinates (float64). Validity is the reader's own: ezc3d's residual >= 0,
pyc3d's error column >= 0. Used by tests/interop.rs.
"""
import json
import math
import sys
import warnings

warnings.simplefilter("ignore")


def strings(v):
    return [str(s).rstrip(" \x00") for s in v]


def read_ezc3d(path):
    import ezc3d
    import numpy as np

    c = ezc3d.c3d(path)
    params = c["parameters"]
    pts = c["data"]["points"]  # 4 x points x frames (last row 1)
    res = c["data"]["meta_points"]["residuals"]  # 1 x points x frames
    n = pts.shape[1]
    frames = pts.shape[2]
    valid = []
    sums = []
    for i in range(n):
        ok = res[0, i, :] >= 0
        xyz = pts[:3, i, ok]
        fin = np.all(np.isfinite(xyz), axis=0)
        valid.append(int(ok.sum()))
        sums.append([float(np.sum(xyz[k, fin], dtype=np.float64)) for k in range(3)])
    labels = strings(params["POINT"]["LABELS"]["value"])
    k = 2
    while "LABELS%d" % k in params["POINT"]:
        labels += strings(params["POINT"]["LABELS%d" % k]["value"])
        k += 1
    events = []
    if "EVENT" in params and "TIMES" in params["EVENT"]:
        ev = params["EVENT"]
        t = np.asarray(ev["TIMES"]["value"])
        used = int(ev["USED"]["value"][0]) if "USED" in ev else t.shape[1]
        lab = strings(ev["LABELS"]["value"]) if "LABELS" in ev else []
        ctx = strings(ev["CONTEXTS"]["value"]) if "CONTEXTS" in ev else []
        for j in range(min(used, t.shape[1], len(lab))):
            events.append({"label": lab[j], "context": ctx[j] if j < len(ctx) else "",
                           "time": float(60.0 * t[0, j] + t[1, j])})
    processing = {}
    if "PROCESSING" in params:
        for name, p in params["PROCESSING"].items():
            if isinstance(p, dict) and "value" in p:
                try:
                    processing[name.upper()] = [float(x) for x in np.asarray(p["value"]).ravel()]
                except (TypeError, ValueError):
                    pass
    analogs = c["data"]["analogs"]  # 1 x channels x samples, scaled
    analog_sum = [float(np.sum(analogs[0, ch, :], dtype=np.float64)) for ch in range(analogs.shape[1])]
    return {
        "analog_sum": analog_sum,
        "analog_samples": int(analogs.shape[2]),
        "frames": int(frames),
        "points": int(n),
        "rate": float(params["POINT"]["RATE"]["value"][0]),
        "labels": labels,
        "events": events,
        "analog_channels": int(c["data"]["analogs"].shape[1]),
        "analog_rate": float(params["ANALOG"]["RATE"]["value"][0]) if "ANALOG" in params and "RATE" in params["ANALOG"] else 0.0,
        "processing": processing,
        "valid": valid,
        "sum": sums,
    }


def read_pyc3d(path):
    import c3d
    import numpy as np

    with open(path, "rb") as f:
        r = c3d.Reader(f)
        n = r.point_used
        valid = np.zeros(n, dtype=np.int64)
        sums = np.zeros((n, 3), dtype=np.float64)
        frames = 0
        for _, points, _analog in r.read_frames():
            frames += 1
            ok = points[:, 3] >= 0
            valid += ok
            xyz = points[:, :3].astype(np.float64)
            fin = ok & np.all(np.isfinite(xyz), axis=1)
            sums[fin] += xyz[fin]
        valid = [int(v) for v in valid]
        sums = [[float(v) for v in row] for row in sums]
        labels = strings(r.get("POINT:LABELS").string_array)
        k = 2
        while r.get("POINT:LABELS%d" % k) is not None:
            labels += strings(r.get("POINT:LABELS%d" % k).string_array)
            k += 1
        events = []
        t = r.get("EVENT:TIMES")
        if t is not None:
            times = t.float_array
            used = r.get("EVENT:USED").int16_value if r.get("EVENT:USED") is not None else times.shape[0]
            lab = strings(r.get("EVENT:LABELS").string_array) if r.get("EVENT:LABELS") is not None else []
            ctxp = r.get("EVENT:CONTEXTS")
            ctx = strings(ctxp.string_array) if ctxp is not None else []
            # float_array is (n, 2): minutes, seconds per event.
            times = np.asarray(times).reshape(-1, 2)
            for j in range(min(used, times.shape[0], len(lab))):
                events.append({"label": lab[j], "context": ctx[j] if j < len(ctx) else "",
                               "time": float(60.0 * times[j, 0] + times[j, 1])})
        processing = {}
        pg = r.get("PROCESSING")
        if pg is not None:
            for name, p in pg.param_items():
                if p.bytes_per_element in (1, 2, 4) and p.bytes_per_element != -1:
                    try:
                        vals = p.float_array if p.bytes_per_element == 4 else p.int16_array
                        processing[name.upper()] = [float(x) for x in np.asarray(vals).ravel()]
                    except Exception:
                        pass
        return {
            "frames": frames,
            "points": int(n),
            "rate": float(r.point_rate),
            "labels": labels,
            "events": events,
            "analog_channels": int(r.analog_used),
            "analog_rate": float(r.analog_rate) if r.analog_used else 0.0,
            "processing": processing,
            "valid": valid,
            "sum": sums,
        }


def main():
    reader = sys.argv[1]
    fn = {"ezc3d": read_ezc3d, "pyc3d": read_pyc3d}[reader]
    for path in sys.argv[2:]:
        try:
            out = fn(path)
            out["path"] = path
        except Exception as e:  # reported, the Rust test fails on it
            out = {"path": path, "error": "%s: %s" % (type(e).__name__, e)}
        print(json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
