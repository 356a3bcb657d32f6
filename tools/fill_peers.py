#!/usr/bin/env python3
"""Score the gap-filling peers on the very gaps `poulaine bench fill` scored.

    poulaine bench fill --markerset auto --windows 20 --gaps-out gaps.json FILE...
    python3 tools/fill_peers.py gaps.json [--json peers.json] [--markdown]
    python3 tools/fill_peers.py --self-test

The peers, written here from their published descriptions (numpy only, so
that they share no code with poulaine's cascade):

* ``spline``: a natural cubic spline through the marker's measured samples,
  up to ``SPLINE_SIDE`` of them on either side of the hidden stretch (the
  influence of a knot farther away decays by about 0.27 per knot, so this is
  a global cubic spline to 1e-10 of the gap's size). Interior stretches only:
  a stretch touching either end of the capture is not filled.
* ``pmm_r1`` and ``pmm_r2``: PredictMissingMarkers, strategies R1 and R2 of
  Gloersen and Federolf (2016), "Predicting missing marker trajectories in
  human motion data using marker intercorrelations", PLoS ONE 11(3): e0152616,
  with the published defaults (weight scale 200 mm, missing-marker weight
  0.02, distal threshold 0.5, 99 % of the cumulative singular values). The
  per-frame mean of the complete markers is removed first; each
  reconstruction normalises the columns by the complete frames' mean and SD,
  weights each marker by exp(-d^2 / (2 sigma^2)) of its mean distance d to
  the gapped marker(s), takes the PCA of the complete frames with and
  without the gapped columns zeroed, and maps the zero-filled frames from the
  second basis into the first (Federolf 2013, eq. 1). R2 reconstructs each
  gapped marker on its own, the gapped markers farther than the threshold
  and those hidden at the same frames zeroed.

Each window's error is the RMSE over all its hidden samples (every stretch
of the window together), as poulaine's; a line's figure is the mean over the
windows a method filled. The goals checked are issue 20's: at 0.1 s the
cascade at or under the spline, from 0.25 s at or under half the best peer.
"""

import argparse
import json
import math
import os
import sys

import numpy as np

SPLINE_SIDE = 20
WEIGHT_SCALE_MM = 200.0
MM_WEIGHT = 0.02
DISTAL_THRESHOLD = 0.5
MIN_CUM_SV = 0.99
PEERS = ("spline", "pmm_r1", "pmm_r2")


# --- the cubic spline -------------------------------------------------------


def natural_spline(t, y, at):
    """A natural cubic spline through (t, y) (y: n x d), evaluated at `at`."""
    n = len(t)
    h = np.diff(t)
    a = np.zeros((n, n))
    b = np.zeros((n, y.shape[1]))
    a[0, 0] = a[-1, -1] = 1.0
    for i in range(1, n - 1):
        a[i, i - 1] = h[i - 1]
        a[i, i] = 2.0 * (h[i - 1] + h[i])
        a[i, i + 1] = h[i]
        b[i] = 6.0 * ((y[i + 1] - y[i]) / h[i] - (y[i] - y[i - 1]) / h[i - 1])
    m = np.linalg.solve(a, b)
    j = np.clip(np.searchsorted(t, at, side="right") - 1, 0, n - 2)
    hj = h[j][:, None]
    u = (t[j + 1][:, None] - at[:, None]) / hj
    v = (at[:, None] - t[j][:, None]) / hj
    return (
        u * y[j]
        + v * y[j + 1]
        + ((u**3 - u) * m[j] + (v**3 - v) * m[j + 1]) * hj**2 / 6.0
    )


def spline_fill(x, marker, first, last):
    """The stretch first..=last of `marker` (x: frames x markers x 3, NaN
    where hidden) by the spline, or None at either end of the capture."""
    frames = x.shape[0]
    if first == 0 or last == frames - 1:
        return None
    ok = ~np.isnan(x[:, marker, 0])
    before = np.flatnonzero(ok[:first])[-SPLINE_SIDE:]
    after = first + np.flatnonzero(ok[first:])
    after = after[after > last][:SPLINE_SIDE]
    if len(before) < 2 or len(after) < 2:
        return None
    t = np.concatenate([before, after]).astype(float)
    y = x[t.astype(int), marker, :]
    return natural_spline(t, y, np.arange(first, last + 1, dtype=float))


# --- PredictMissingMarkers ----------------------------------------------------


def mean_distances(d, gapped):
    """Mean over frames (where both are measured) of the distance from each
    gapped marker to every marker: len(gapped) x markers."""
    frames, cols = d.shape
    p = d.reshape(frames, cols // 3, 3)
    out = np.empty((len(gapped), cols // 3))
    for r, g in enumerate(gapped):
        dist = np.linalg.norm(p - p[:, g : g + 1, :], axis=2)
        out[r] = np.nanmean(dist, axis=0)
    return out


def pca(data):
    """PC vectors (columns) and singular values of data / sqrt(n - 1)."""
    n = data.shape[0]
    _, s, vt = np.linalg.svd(data / math.sqrt(max(n - 1, 1)), full_matrices=False)
    return vt.T, s


def components(s):
    """How many singular values reach MIN_CUM_SV of their sum."""
    c = np.cumsum(s)
    return int(np.searchsorted(c, MIN_CUM_SV * c[-1]) + 1)


def reconstruct(m, full):
    """Federolf's reconstruction of the NaN columns of `m` (rows: complete
    frames, then frames to fill); weights from the distances in `full`."""
    gap_cols = np.flatnonzero(np.isnan(m).any(axis=0))
    gapped = sorted(set(gap_cols // 3))
    w = mean_distances(full, gapped)
    w = w.min(axis=0) if w.shape[0] > 1 else w[0]
    w = np.exp(-(w**2) / (2.0 * WEIGHT_SCALE_MM**2))
    w[gapped] = MM_WEIGHT
    wc = np.repeat(w, 3)
    complete = ~np.isnan(m).any(axis=1)
    n = m[complete]
    if n.shape[0] < 2:
        return None
    m_zeros = m.copy()
    m_zeros[:, gap_cols] = 0.0
    n_zeros = n.copy()
    n_zeros[:, gap_cols] = 0.0
    mean_n = n.mean(axis=0)
    mean_nz = n_zeros.mean(axis=0)
    sd = n.std(axis=0)
    sd[sd == 0] = 1.0
    m_zeros = (m_zeros - mean_nz) / sd * wc
    n = (n - mean_n) / sd * wc
    n_zeros = (n_zeros - mean_nz) / sd * wc
    pc, s = pca(n)
    pcz, sz = pca(n_zeros)
    k = min(max(components(s), components(sz)), pc.shape[1], pcz.shape[1])
    pc, pcz = pc[:, :k], pcz[:, :k]
    t = pc.T @ pcz
    r = m_zeros @ pcz @ t @ pc.T
    return mean_n + r * sd / wc


def pmm(x, algorithm):
    """PredictMissingMarkers on x (frames x markers x 3, NaN where hidden):
    the filled copy (NaN left where it cannot fill)."""
    frames, count, _ = x.shape
    d = x.reshape(frames, 3 * count).copy()
    gap_cols = np.isnan(d).any(axis=0)
    gapped = [k for k in range(count) if gap_cols[3 * k]]
    whole = [k for k in range(count) if not gap_cols[3 * k]]
    if not gapped or not whole:
        return x.copy()
    mean_traj = x[:, whole, :].mean(axis=1)
    d -= np.tile(mean_traj, count)
    out = d.copy()
    if algorithm == 1:
        r = reconstruct(d, d)
        if r is not None:
            hole = np.isnan(d)
            out[hole] = r[hole]
    else:
        dist = mean_distances(d, gapped)
        for row, i in enumerate(gapped):
            e = dist[row]
            far = np.repeat(e > DISTAL_THRESHOLD * e.mean(), 3) & gap_cols
            di = d.copy()
            di[:, far] = 0.0
            di[:, 3 * i : 3 * i + 3] = d[:, 3 * i : 3 * i + 3]
            hidden = np.isnan(d[:, 3 * i])
            for j in gapped:
                if j != i and np.isnan(di[hidden, 3 * j]).any():
                    di[:, 3 * j : 3 * j + 3] = 0.0
            complete = np.flatnonzero(~np.isnan(di).any(axis=1))
            fill = np.flatnonzero(hidden)
            r = reconstruct(di[np.concatenate([complete, fill])], d)
            if r is not None:
                out[fill, 3 * i : 3 * i + 3] = r[len(complete) :, 3 * i : 3 * i + 3]
    out += np.tile(mean_traj, count)
    return out.reshape(frames, count, 3)


# --- scoring ------------------------------------------------------------------


def window_error(truth, filled, window):
    """RMSE over the window's hidden samples, or None if any is unfilled."""
    sq, n = 0.0, 0
    for g in window:
        a = filled[g["first"] : g["last"] + 1, g["marker"], :]
        if np.isnan(a).any():
            return None
        b = truth[g["first"] : g["last"] + 1, g["marker"], :]
        sq += float(((a - b) ** 2).sum())
        n += a.shape[0]
    return math.sqrt(sq / n)


def run_peers(truth, window):
    """Each peer's error on one window."""
    x = truth.copy()
    for g in window:
        x[g["first"] : g["last"] + 1, g["marker"], :] = np.nan
    errors = {}
    s = x.copy()
    for g in window:
        p = spline_fill(x, g["marker"], g["first"], g["last"])
        if p is not None:
            s[g["first"] : g["last"] + 1, g["marker"], :] = p
    errors["spline"] = window_error(truth, s, window)
    errors["pmm_r1"] = window_error(truth, pmm(x, 1), window)
    errors["pmm_r2"] = window_error(truth, pmm(x, 2), window)
    return errors


def mean(values):
    v = [e for e in values if e is not None]
    return (sum(v) / len(v), len(v)) if v else (None, 0)


def score_file(f):
    """Every line of one trial: the cascade and the peers."""
    frames, count = f["frames"], len(f["labels"])
    truth = np.asarray(f["positions"], dtype=float).reshape(frames, count, 3)
    lines = []
    for line in f["lines"]:
        per_peer = {p: [] for p in PEERS}
        for window in line["windows"]:
            for p, e in run_peers(truth, window).items():
                per_peer[p].append(e)
        cascade, filled = mean(line["cascade_rmse_mm"])
        out = {
            "scenario": line["scenario"],
            "length_s": line["length_s"],
            "windows": len(line["windows"]),
            "cascade_mm": cascade,
            "cascade_filled": filled,
        }
        for p in PEERS:
            out[p + "_mm"], out[p + "_filled"] = mean(per_peer[p])
        out.update(goal(out))
        lines.append(out)
    return {"path": f["path"], "frames": frames, "markers": count, "rate": f["rate"], "lines": lines}


def goal(line):
    """Issue 20's goal for one line: the bar and whether the cascade holds it."""
    c = line["cascade_mm"]
    if line["scenario"] == "edge" or c is None:
        return {"goal_mm": None, "met": None}
    if line["length_s"] < 0.2:
        bar = line["spline_mm"]
    else:
        peers = [line[p + "_mm"] for p in PEERS if line[p + "_mm"] is not None]
        bar = 0.5 * min(peers) if peers else None
    return {"goal_mm": bar, "met": None if bar is None else c <= bar}


def fmt(v):
    return "–" if v is None else f"{v:.2f}"


PEER_NAMES = {"spline": "spline", "pmm_r1": "R1", "pmm_r2": "R2"}


def best_peer(line):
    """The peer with the lowest error on a line: (name, mm), or None."""
    got = [(line[p + "_mm"], p) for p in PEERS if line[p + "_mm"] is not None]
    if not got:
        return None
    e, p = min(got)
    r1, r2 = line["pmm_r1_mm"], line["pmm_r2_mm"]
    if p.startswith("pmm") and r1 is not None and r2 is not None and abs(r1 - r2) < 1e-6:
        return "PMM", e  # one gapped marker: R1 and R2 are the same fill
    return PEER_NAMES[p], e


def trial_name(f):
    return f["path"].replace("\\", "/").rsplit("/", 1)[-1]


def markdown(scored):
    """Issue 20's table for each trial: per scenario and length, the
    cascade / the best peer (bold: the cascade misses the goal)."""
    lengths = sorted({line["length_s"] for f in scored for line in f["lines"]})
    rows = [
        "| trial | gaps | " + " | ".join(f"{x:g} s" for x in lengths) + " |",
        "|---|---|" + "---|" * len(lengths),
    ]
    for f in scored:
        name = trial_name(f)
        for scenario in ("single", "triple"):
            cells = []
            for x in lengths:
                line = next(
                    (l for l in f["lines"] if l["scenario"] == scenario and l["length_s"] == x),
                    None,
                )
                if line is None or line["cascade_mm"] is None:
                    cells.append("–")
                    continue
                c = fmt(line["cascade_mm"])
                if line["met"] is False:
                    c = f"**{c}**"
                b = best_peer(line)
                cells.append(c if b is None else f"{c} / {b[1]:.2f} {b[0]}")
            if all(c == "–" for c in cells):
                continue
            rows.append(f"| {name} | {scenario} | " + " | ".join(cells) + " |")
            name = ""
    return "\n".join(rows)


def detail(scored):
    """Every line of every trial, every peer, and the goal."""
    rows = [
        "| trial | gaps | length | cascade | spline | PMM R1 | PMM R2 | goal |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for f in scored:
        name = trial_name(f)
        for line in f["lines"]:
            if line["windows"] == 0:
                continue
            c = fmt(line["cascade_mm"])
            if line["met"] is False:
                c = f"**{c}**"
            rows.append(
                f"| {name} | {line['scenario']} | {line['length_s']:g} s | {c} | "
                f"{fmt(line['spline_mm'])} | {fmt(line['pmm_r1_mm'])} | {fmt(line['pmm_r2_mm'])} | "
                f"{fmt(line['goal_mm'])} |"
            )
            name = ""
    return "\n".join(rows)


def summary(scored):
    """How many goal lines are met, per trial and in all."""
    held = [(trial_name(f), sum(l["met"] is True for l in f["lines"]),
             sum(l["met"] is not None for l in f["lines"])) for f in scored]
    met = sum(h[1] for h in held)
    total = sum(h[2] for h in held)
    return f"{met} of {total} goal lines met; " + ", ".join(f"{n} {m}/{t}" for n, m, t in held)


# --- self-test ----------------------------------------------------------------


def self_test():
    """Checks each peer where its answer is known exactly."""
    rng = np.random.default_rng(3)
    frames, count = 400, 8
    t = np.arange(frames) / 100.0
    # Markers that are fixed linear mixtures of three smooth signals plus a
    # per-marker offset, at a body's scales (markers about 100 mm apart,
    # moving about 30 mm): the data are of rank three about their mean. The
    # published mapping from the zero-filled basis (T = PC' PCz, not its
    # inverse) is exact only as the missing-marker weight goes to zero: it
    # leaves about 0.15 mm here. A slip in the weights, the normalisation or
    # the mean trajectory leaves tens of mm.
    signals = np.stack([np.sin(2 * t), np.cos(3.1 * t), 0.5 * t], axis=1)
    mix = rng.normal(size=(count, 3, 3)) * 30.0
    offset = rng.normal(size=(count, 3)) * 100.0
    truth = offset[None, :, :] + np.einsum("fs,mcs->fmc", signals, mix)
    for algorithm in (1, 2):
        for window in (
            [{"marker": 2, "first": 100, "last": 149}],
            [{"marker": 0, "first": 0, "last": 59}, {"marker": 5, "first": 30, "last": 99}],
        ):
            x = truth.copy()
            for g in window:
                x[g["first"] : g["last"] + 1, g["marker"], :] = np.nan
            e = window_error(truth, pmm(x, algorithm), window)
            assert e is not None and e < 0.5, f"PMM R{algorithm} on a rank-3 set: {e} mm"
    # A cubic polynomial is reproduced by the spline away from the natural
    # ends' influence (20 knots away: under 1e-6 of the curve's size).
    cubic = np.stack([(t - 2) ** 3, 3 * t**2, -t], axis=1)[:, None, :] * 100.0
    x = cubic.copy()
    x[200:230, 0, :] = np.nan
    p = spline_fill(x, 0, 200, 229)
    err = np.abs(p - cubic[200:230, 0, :]).max()
    assert err < 1e-3, f"spline on a cubic: {err} mm"
    assert spline_fill(x, 0, 0, 10) is None
    print("fill_peers self-test: ok")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("gaps", nargs="?", help="the JSON of `poulaine bench fill --gaps-out`")
    ap.add_argument("--json", help="write the scores to this JSON file")
    ap.add_argument("--markdown", action="store_true", help="print issue 20's table per trial")
    ap.add_argument("--detail", action="store_true", help="print every line with every peer")
    ap.add_argument("--self-test", action="store_true", help="check the peers and exit")
    a = ap.parse_args()
    if a.self_test:
        self_test()
        return 0
    if not a.gaps:
        ap.error("a gaps file is needed (or --self-test)")
    with open(a.gaps) as fh:
        gaps = json.load(fh)
    if "lines" in gaps["files"][0] and "cascade_mm" in gaps["files"][0]["lines"][0]:
        scored = gaps["files"]  # already scored (the --json of an earlier run)
    else:
        scored = []
        for f in gaps["files"]:
            scored.append(score_file(f))
            print(f"scored {f['path']}", file=sys.stderr)
    if a.json:
        tmp = f"{a.json}.{os.getpid()}.tmp"
        with open(tmp, "w") as fh:
            json.dump({"files": scored}, fh, indent=1)
        os.replace(tmp, a.json)
    if a.detail:
        print(detail(scored))
    if a.markdown or not (a.json or a.detail):
        print(markdown(scored))
    print(summary(scored), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
