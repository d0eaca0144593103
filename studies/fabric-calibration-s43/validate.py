#!/usr/bin/env python3
"""Run 2's calibrated fabric model on specimens the calibration never saw.

Run from the project root: python3 studies/fabric-calibration-s43/validate.py
The calibration's specimens come from seeds derived from the master seed
(calibrate::calibration_seeds); the sweep's are seeds 1, 2, ... So these UCS specimens are
fresh packings, and the same packings as the shipped model's lines in
studies/resolution-ucs-*.jsonl at 0.495 mm: the anisotropies are paired per packing.
"""
import csv
import json
import math
import statistics as st

D = "studies/fabric-calibration-s43/peaks-only"


def t975(df):
    table = {1: 12.71, 2: 4.30, 3: 3.18, 4: 2.78, 5: 2.57, 6: 2.45, 7: 2.36, 8: 2.31, 9: 2.26,
             10: 2.23, 15: 2.13, 20: 2.09, 30: 2.04}
    return table.get(df) or table[min(table, key=lambda k: abs(k - df))]


def peaks(path, value=0.495):
    out = {}
    for line in open(path):
        d = json.loads(line)
        if abs(d["value"] - value) < 1e-9:
            out.update(zip(d["seeds"], d["peaks"]))
    return out


lab = [(r["orientation"], float(r["ucs_mpa"])) for r in csv.DictReader(open("lab-data/ucs.csv"))]


def r2_of_means(par, perp):
    ybar = sum(v for _, v in lab) / len(lab)
    sst = sum((v - ybar) ** 2 for _, v in lab)
    sse = sum((v - (par if o == "parallel" else perp)) ** 2 for o, v in lab)
    return 1 - sse / sst


def mean_ci(xs):
    m = st.mean(xs)
    h = t975(len(xs) - 1) * st.stdev(xs) / math.sqrt(len(xs)) if len(xs) > 1 else float("nan")
    return m, h


fab = {o: peaks(f"{D}/ucs-{o}.jsonl") for o in ("parallel", "perpendicular")}
ship = {o: peaks(f"studies/resolution-ucs-{o}.jsonl") for o in ("parallel", "perpendicular")}
labm = {o: st.mean(v for k, v in lab if k == o) for o in ("parallel", "perpendicular")}
means = {}
for o in ("parallel", "perpendicular"):
    m, h = mean_ci(list(fab[o].values()))
    means[o] = m
    sm = st.mean(ship[o].values())
    print(f"UCS {o}: fabric (run 2) {m:.2f} +- {h:.2f} MPa (95%; {len(fab[o])} fresh specimens), "
          f"{100 * (m / labm[o] - 1):+.1f}% from the lab's {labm[o]:.2f}; shipped {sm:.2f} "
          f"({len(ship[o])}), {100 * (sm / labm[o] - 1):+.1f}%")
common = sorted(set(fab["parallel"]) & set(fab["perpendicular"]))
la = [math.log(fab["perpendicular"][s] / fab["parallel"][s]) for s in common]
ls = [math.log(ship["perpendicular"][s] / ship["parallel"][s]) for s in common]
for name, xs in (("fabric (run 2)", la), ("shipped", ls)):
    m, h = mean_ci(xs)
    print(f"anisotropy per packing, {name}: {math.exp(m):.2f} (95% {math.exp(m - h):.2f} to "
          f"{math.exp(m + h):.2f}; {len(xs)} packings); lab {labm['perpendicular'] / labm['parallel']:.2f}")
ship_means = {o: st.mean(ship[o].values()) for o in ship}
print(f"R2 of the two orientation means against the lab's {len(lab)} UCS specimens: fabric (run 2) "
      f"{r2_of_means(means['parallel'], means['perpendicular']):.3f}, shipped "
      f"{r2_of_means(ship_means['parallel'], ship_means['perpendicular']):.3f}, ceiling (the lab's "
      f"own means) {r2_of_means(labm['parallel'], labm['perpendicular']):.3f}")

# The point load on fresh blocks (seeds 1-8 at the pipeline's 0.005 m/s), against the lab's
# means and the shipped model's blocks of the same seeds (studies/rate-pl-*.jsonl).
lab_pl = [(r["orientation"], float(r["force_kn"])) for r in csv.DictReader(open("lab-data/point_load.csv"))]


def pl_peaks(path, value=0.005):
    out = {}
    for line in open(path):
        d = json.loads(line)
        if d["param"] == "speed" and abs(d["value"] - value) < 1e-12:
            out.update(zip(d["seeds"], d["peaks"]))
    return out


pl_means = {}
for o in ("parallel", "perpendicular"):
    try:
        f = pl_peaks(f"{D}/pl-{o}.jsonl")
    except FileNotFoundError:
        print(f"point load {o}: not run yet")
        continue
    s = pl_peaks(f"studies/rate-pl-{o}.jsonl")
    s = {k: s[k] for k in f}
    lo = st.mean(v for k, v in lab_pl if k == o)
    ratio = [math.log(f[k] / s[k]) for k in f]
    m, h = mean_ci(ratio)
    pl_means[o] = (st.mean(f.values()), lo)
    print(f"point load {o}: fabric (run 2) mean {st.mean(f.values()):.3f} kN (median "
          f"{st.median(f.values()):.3f}; {len(f)} fresh blocks), lab {lo:.3f}; shipped on the same "
          f"blocks {st.mean(s.values()):.3f} (median {st.median(s.values()):.3f}); fabric over "
          f"shipped per block {math.exp(m):.2f} (95% {math.exp(m - h):.2f} to {math.exp(m + h):.2f})")
if len(pl_means) == 2:
    print(f"point-load anisotropy of the means: fabric (run 2) "
          f"{pl_means['perpendicular'][0] / pl_means['parallel'][0]:.2f}, lab "
          f"{pl_means['perpendicular'][1] / pl_means['parallel'][1]:.2f}")

# Run 2's resolution study: its UCS at 0.35 mm (the same seeds give other packings than at
# 0.495 mm, so not paired), against its 0.495 mm specimens above. The verdict against the 10%
# criterion, with its interval, is the project's own: `studies --config {D}/pipeline.toml`.
for o in ("parallel", "perpendicular"):
    fine = peaks(f"{D}/ucs-{o}.jsonl", 0.35)
    if not fine:
        print(f"UCS {o} at 0.35 mm: not run yet")
        continue
    m = st.mean(fine.values())
    print(f"UCS {o} at 0.35 mm: {m:.2f} MPa ({len(fine)} specimens), "
          f"{100 * (m / means[o] - 1):+.1f}% from its {means[o]:.2f} at 0.495 mm "
          f"({len(fab[o])}); the verdict: `studies --config {D}/pipeline.toml`")

# The anisotropy per packing at 0.35 mm and its change per doubling (independent packings at
# the two sizes, so the two means' standard errors add).
fine = {o: peaks(f"{D}/ucs-{o}.jsonl", 0.35) for o in ("parallel", "perpendicular")}
common35 = sorted(set(fine["parallel"]) & set(fine["perpendicular"]))
if len(common35) > 1:
    l35 = [math.log(fine["perpendicular"][s] / fine["parallel"][s]) for s in common35]
    m0, h0 = mean_ci(la)
    m1, h1 = mean_ci(l35)
    se = math.hypot(h0 / t975(len(la) - 1), h1 / t975(len(l35) - 1))
    d = m1 - m0
    print(f"anisotropy per packing, fabric (run 2) at 0.35 mm: {math.exp(m1):.2f} (95% "
          f"{math.exp(m1 - h1):.2f} to {math.exp(m1 + h1):.2f}; {len(l35)} packings); per doubling "
          f"{100 * (math.exp(d) - 1):+.1f}% (95% {100 * (math.exp(d - 2.01 * se) - 1):+.1f}% to "
          f"{100 * (math.exp(d + 2.01 * se) - 1):+.1f}%)")

# The paired sweeps (the same specimens at both values): each pair's change and the spread of
# the log ratios, which sets how many pairs a verdict needs. The verdicts: `studies --config`.
for name, base, half in (("rate", 0.00625, 0.003125), ("timestep", 0.7, 0.35)):
    for o in ("parallel", "perpendicular"):
        try:
            a, b = peaks(f"{D}/{name}-ucs-{o}.jsonl", base), peaks(f"{D}/{name}-ucs-{o}.jsonl", half)
        except FileNotFoundError:
            print(f"UCS {name} {o}: not run yet")
            continue
        pairs = sorted(set(a) & set(b))
        if len(pairs) < 2:
            print(f"UCS {name} {o}: fewer than two pairs")
            continue
        r = [math.log(b[s] / a[s]) for s in pairs]
        print(f"UCS {name} {o}, {base} -> {half}: pairs "
              + ", ".join(f"{100 * (math.exp(x) - 1):+.1f}%" for x in r)
              + f"; per-pair SD of the log ratio {st.stdev(r):.3f} ({len(r)} pairs)")
