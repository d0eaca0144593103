"""The UCS against the disc size over every size measured: a least-squares line of log(peak) on
log(smallest radius) through every specimen, its slope b (UCS ~ rmin^b) with its standard
error, and the change per doubling of the discs that slope gives, (1/sqrt 2)^b - 1, with its
95% interval (t on n - 2 degrees of freedom). A slope that does not depend on the size range is
a power law, not a convergence: a converging model's changes shrink from step to step.

Usage: python3 studies/resolution-025-s46/powerlaw.py   (from the checkout's root)
"""
import json, math

FILES = {
    'perpendicular (shipped model)': ['studies/resolution-ucs-perpendicular.jsonl',
                                      'studies/resolution-025-s46/resolution-ucs-perpendicular.jsonl'],
    'parallel (shipped model)': ['studies/resolution-ucs-parallel.jsonl'],
    'isotropic matrix (no laminae)': ['studies/resolution-ucs-isotropic.jsonl'],
}
T975 = {10: 2.228, 20: 2.086, 30: 2.042, 40: 2.021, 60: 2.000, 80: 1.990, 120: 1.980}


def t975(df):
    for k in sorted(T975):
        if df <= k:
            return T975[k]
    return 1.96


def pools(files):
    seen, out = set(), {}
    for f in files:
        for line in open(f):
            d = json.loads(line)
            for s, p in zip(d['seeds'], d['peaks']):
                if (d['value'], s) in seen:
                    continue  # a line copied into a study folder from the shipped file
                seen.add((d['value'], s))
                out.setdefault(d['value'], []).append(p)
    return out


for name, files in FILES.items():
    by_size = pools(files)
    x = [math.log(r) for r, ps in by_size.items() for _ in ps]
    y = [math.log(p) for ps in by_size.values() for p in ps]
    n = len(x)
    mx, my = sum(x) / n, sum(y) / n
    sxx = sum((a - mx) ** 2 for a in x)
    b = sum((a - mx) * (c - my) for a, c in zip(x, y)) / sxx
    resid = [c - my - b * (a - mx) for a, c in zip(x, y)]
    s2 = sum(e * e for e in resid) / (n - 2)
    se = math.sqrt(s2 / sxx)
    t = t975(n - 2)
    per = lambda slope: (1 / math.sqrt(2)) ** slope - 1
    ordered = sorted(by_size.items(), reverse=True)
    sizes = ', '.join(f'{r} mm {sum(ps) / len(ps):.2f} MPa ({len(ps)})' for r, ps in ordered)
    steps = []
    for (r0, p0), (r1, p1) in zip(ordered, ordered[1:]):
        m0, m1 = sum(p0) / len(p0), sum(p1) / len(p1)
        steps.append(f'{r0} -> {r1} mm {100 * (m1 / m0 - 1):+.1f}%')
    print(f'{name}: {sizes}')
    print(f'  step by step (means): {"; ".join(steps)}')
    print(f'  UCS ~ rmin^b, b = {b:.3f} +- {se:.3f} (SE, {n} specimens): per doubling of the discs '
          f'{100 * per(b):+.1f}% (95% {100 * per(b + t * se):+.1f}% to {100 * per(b - t * se):+.1f}%)')
