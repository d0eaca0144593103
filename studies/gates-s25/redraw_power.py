"""What the CI's rock-level R2 gates pass and catch (session 25; standard library only).

Every twin is replaced by a specimen drawn with replacement from the rate studies' specimens
of its orientation at the shipped speeds (the same model as the pipeline's twins), with every
pool scaled by a factor to stand for a model that is too strong or too weak. For each scale
it prints the median and 1% quantile of the R2 about the 1:1 line and the fraction of redraws
at or above the gate. The report computes the unscaled case itself (src/analysis/redraw.rs).

Run from the repository root: python3 studies/gates-s25/redraw_power.py
"""
import csv
import json
import random

GATES = {"ucs": -0.25, "pl": -6.0}
SPEEDS = {"ucs": 0.0125, "pl": 0.005}
SCALES = [1.0, 1.25, 0.8, 1.5, 0.5, 2.0, 0.1]
DRAWS = 50_000


def lab_values(test):
    path, col = {"pl": ("lab-data/point_load.csv", "force_kn"),
                 "ucs": ("lab-data/ucs.csv", "ucs_mpa")}[test]
    lab = {"parallel": [], "perpendicular": []}
    for row in csv.DictReader(open(path)):
        lab[row["orientation"]].append(float(row[col]))
    return lab


def pool(test, orientation):
    peaks = []
    for line in open(f"studies/session21-calibration/rate-{test}-{orientation}.jsonl"):
        d = json.loads(line)
        if abs(d["value"] - SPEEDS[test]) < 1e-12:
            peaks += d["peaks"]
    return peaks


def r2(lab, sim):
    values = [v for o in lab for v in lab[o]]
    mean = sum(values) / len(values)
    ss_tot = sum((v - mean) ** 2 for v in values)
    ss_res = sum((y - s) ** 2 for o in lab for y, s in zip(lab[o], sim[o]))
    return 1 - ss_res / ss_tot


def main():
    for test in ("ucs", "pl"):
        lab = lab_values(test)
        base = {o: pool(test, o) for o in lab}
        for scale in SCALES:
            rng = random.Random(3)
            pools = {o: [v * scale for v in base[o]] for o in lab}
            rs = sorted(r2(lab, {o: [rng.choice(pools[o]) for _ in lab[o]] for o in lab})
                        for _ in range(DRAWS))
            passed = sum(r >= GATES[test] for r in rs) / DRAWS
            print(f"{test} pools x{scale}: {len(base['parallel'])} + {len(base['perpendicular'])} "
                  f"specimens, median {rs[DRAWS // 2]:.2f}, 1% quantile {rs[DRAWS // 100]:.2f}, "
                  f"passes the gate {GATES[test]} in {passed:.3f}")


if __name__ == "__main__":
    main()
