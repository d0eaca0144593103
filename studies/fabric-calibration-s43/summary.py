#!/usr/bin/env python3
"""Every figure of studies/fabric-calibration-s43/README.md from the calibrated files.

Run from the project root: python3 studies/fabric-calibration-s43/summary.py
The shipped file's record is of its 0.7 mm fit (session 34); both runs here are at 0.495 mm.
"""
import math
import os
import tomllib

D = "studies/fabric-calibration-s43"
FILES = [
    ("shipped (session 34, 0.7 mm, six targets)", "calibrated.toml"),
    ("run 1: fabric, six targets", f"{D}/calibrated.toml"),
    ("run 2: fabric, the four peaks", f"{D}/peaks-only/calibrated.toml"),
    ("the shipped model on run 2's specimens and objective", f"{D}/shipped-peaks/calibrated.toml"),
]


def main():
    for label, path in FILES:
        if not os.path.exists(path):
            print(f"{label}: {path} not written yet")
            continue
        with open(path, "rb") as f:
            d = tomllib.load(f)
        rec = d["record"]
        prov = d["provenance"]
        print(f"## {label} ({path}; {prov['simulations']} simulations, {prov['wall_s']:.0f} s, "
              f"git {prov['git_commit']})")
        for p in rec["parameters"]:
            se = f"search SE {100 * p['search_se']:.1f}%" if "search_se" in p else "no search SE"
            print(f"  {p['name']:44s} {p['calibrated']:10.4f} {p['unit']}  ({se})")
        t = {x["name"]: x for x in rec["targets"]}
        sq_all = sq_peaks = 0.0
        for name, x in t.items():
            r = math.log(x["achieved"] / x["target"])
            sq_all += r * r
            if not name.startswith("E "):
                sq_peaks += r * r
            flag = "reported only" if x.get("reported_only") else ("hit" if x["hit"] else "missed")
            print(f"  {name:24s} sim {x['achieved']:8.3f}  lab {x['target']:8.3f} {x['unit']:4s} "
                  f"{100 * (x['achieved'] / x['target'] - 1):+6.1f}%  {flag}")
        ua = t["UCS perpendicular"]["achieved"] / t["UCS parallel"]["achieved"]
        ul = t["UCS perpendicular"]["target"] / t["UCS parallel"]["target"]
        pa = t["PL force perpendicular"]["achieved"] / t["PL force parallel"]["achieved"]
        pl = t["PL force perpendicular"]["target"] / t["PL force parallel"]["target"]
        print(f"  sum of squared log misses: all six {sq_all:.4f}, the four peaks {sq_peaks:.4f}")
        print(f"  anisotropy: UCS {ua:.2f} (lab {ul:.2f}), point load {pa:.2f} (lab {pl:.2f})")
        its = [i["objective"] for i in rec.get("iterations", [])]
        print(f"  objective by iteration: {', '.join(f'{v:.4f}' for v in its)}")


if __name__ == "__main__":
    main()
