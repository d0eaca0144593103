#!/usr/bin/env python3
"""Session 42's strength-fabric study, stated from its JSON lines (run from the project root:
`python3 studies/fabric-s42/shares.py`).

For each model and disc size: the mean UCS per orientation; each orientation's share of the
isotropic matrix's UCS on the same packings (a seed packs the same specimen whatever the
laminae or the fabric; the isotropic rows are the shipped studies'), as the geometric mean of
the paired ratios with its 95% t interval; the anisotropy (perpendicular over parallel) per
seed, paired the same way; and, from 0.495 to 0.35 mm, the change of each (new packings: the
two standard errors add, t on the smaller sample's degrees of freedom, as `studies::anisotropy`
does). Last, the R2 of each model's two orientation means against the lab's seven UCS
specimens (the ceiling, the lab's own means, is 0.764)."""
import csv
import json
import math

# Two-sided 97.5% t quantiles by degrees of freedom.
T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306,
        9: 2.262, 10: 2.228, 11: 2.201, 12: 2.179, 13: 2.160, 14: 2.145, 15: 2.131}


def t975(df):
    return T975.get(df, 1.96 + 2.5 / max(df, 1))


def peaks(path, value):
    out = {}
    try:
        with open(path) as f:
            for line in f:
                d = json.loads(line)
                if abs(d["value"] - value) < 1e-9:
                    out.update(zip(d["seeds"], d["peaks"]))
    except FileNotFoundError:
        pass
    return out


def log_stats(xs):
    n = len(xs)
    m = sum(xs) / n
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (n - 1)) if n > 1 else float("nan")
    return n, m, sd / math.sqrt(n) if n > 1 else float("nan")


def paired(a, b):
    """Geometric mean of b/a over the seeds both hold: (n, log mean, log se)."""
    ks = sorted(set(a) & set(b))
    return log_stats([math.log(b[k] / a[k]) for k in ks]) if ks else (0, float("nan"), float("nan"))


def fmt(n, m, se):
    h = t975(n - 1) * se
    return f"{math.exp(m):.3f} (95% {math.exp(m - h):.3f} to {math.exp(m + h):.3f}; {n})"


def change(a, b):
    (na, ma, sa), (nb, mb, sb) = a, b
    d = mb - ma
    h = t975(min(na, nb) - 1) * math.hypot(sa, sb)
    return f"{100 * (math.exp(d) - 1):+.1f}% (95% {100 * (math.exp(d - h) - 1):+.1f}% to {100 * (math.exp(d + h) - 1):+.1f}%)"


ISO = {0.495: "studies/resolution-ucs-isotropic.jsonl",
       0.35: "studies/resolution-035-s36/resolution-ucs-isotropic.jsonl"}
MODELS = [
    ("shipped (planes, no fabric)", "studies/resolution-ucs-{o}.jsonl"),
    ("planes + fabric r = 0.4", "studies/fabric-s42/ucs-{o}-r0.4.jsonl"),
    ("fabric r = 0.4 alone", "studies/fabric-s42/ucs-{o}-fabric-only-r0.4.jsonl"),
    ("planes + fabric r = 0.4, strengths x 1.437", "studies/fabric-s42/ucs-{o}-r0.4-similar.jsonl"),
    ("planes + fabric r = 0.6", "studies/fabric-s42/ucs-{o}-r0.6.jsonl"),
]

lab = [(r["orientation"], float(r["ucs_mpa"])) for r in csv.DictReader(open("lab-data/ucs.csv"))]


def r2_of_means(par, perp):
    ybar = sum(v for _, v in lab) / len(lab)
    sst = sum((v - ybar) ** 2 for _, v in lab)
    sse = sum((v - (par if o == "parallel" else perp)) ** 2 for o, v in lab)
    return 1 - sse / sst


for name, pattern in MODELS:
    print(f"## {name}")
    by_size = {}
    for size in (0.495, 0.35):
        iso = peaks(ISO[size], size)
        par = peaks(pattern.format(o="parallel"), size)
        perp = peaks(pattern.format(o="perpendicular"), size)
        if not par or not perp:
            continue
        mean = lambda d: sum(d.values()) / len(d)
        s_par, s_perp, aniso = paired(iso, par), paired(iso, perp), paired(par, perp)
        by_size[size] = (s_par, s_perp, aniso, par, perp)
        print(f"{size} mm: UCS parallel {mean(par):.2f} MPa ({len(par)}), perpendicular "
              f"{mean(perp):.2f} MPa ({len(perp)}); R2 of these two means {r2_of_means(mean(par), mean(perp)):.3f}")
        if s_par[0]:
            print(f"  share of the isotropic matrix: parallel {fmt(*s_par)}, perpendicular {fmt(*s_perp)}")
        print(f"  anisotropy per seed: {fmt(*aniso)}")
    if 0.495 in by_size and 0.35 in by_size:
        a, b = by_size[0.495], by_size[0.35]
        lg = lambda d: log_stats([math.log(v) for v in d.values()])
        print(f"  0.495 -> 0.35 mm: UCS parallel {change(lg(a[3]), lg(b[3]))}, perpendicular "
              f"{change(lg(a[4]), lg(b[4]))}; anisotropy {change(a[2], b[2])}")
        if a[0][0] and b[0][0]:
            print(f"  shares: parallel {change(a[0], b[0])}, perpendicular {change(a[1], b[1])}")
    print()

# The point load of the similarity step against the shipped model's blocks (the same 16 seeds
# per orientation, 0.005 m/s) and the lab's means (lab-data/point_load.csv).
print("## point load, planes + fabric r = 0.4, strengths x 1.437")
lab_pl = [(r["orientation"], float(r["force_kn"])) for r in csv.DictReader(open("lab-data/point_load.csv"))]
means = {}
for o in ("parallel", "perpendicular"):
    shipped = peaks(f"studies/rate-pl-{o}.jsonl", 0.005)
    step = peaks(f"studies/fabric-s42/pl-{o}-r0.4-similar.jsonl", 0.005)
    lab_o = [v for k, v in lab_pl if k == o]
    med = lambda d: sorted(d)[len(d) // 2 - 1: len(d) // 2 + 1]
    means[o] = [sum(d) / len(d) for d in (lab_o, list(shipped.values()), list(step.values()))]
    print(f"{o}: lab {means[o][0]:.3f} kN ({len(lab_o)}); shipped mean {means[o][1]:.3f} "
          f"(median {sum(med(sorted(shipped.values()))) / 2:.3f}; {len(shipped)}); step mean "
          f"{means[o][2]:.3f} (median {sum(med(sorted(step.values()))) / 2:.3f}; {len(step)})")
print("perpendicular over parallel: lab {:.2f}, shipped {:.2f}, step {:.2f}".format(
    *[means["perpendicular"][k] / means["parallel"][k] for k in range(3)]))
