"""Session 47: the fabric alone (r = 0.4, no plane in a specimen) with the matrix strengths
stated at 0.495 mm and scaled by (0.495 / rmin)^0.27. Prints, per orientation, each disc size's
pool (mean, SD), the change per doubling of the discs (ratio of the geometric means; 95%
interval, t on the smaller pool's degrees of freedom, as session 42's shares.py), the
anisotropy per packing at each size, and the UCS's elasticity to the strengths: the same
packings at 0.35 mm with and without the scaling (session 42's unscaled lines), paired by seed.

Usage: python3 studies/fabric-scaled-s47/summary.py   (from the checkout's root)
"""
import json, math, os, statistics as st

D = 'studies/fabric-scaled-s47'
S42 = 'studies/fabric-s42/ucs-{}-fabric-only-r0.4.jsonl'
FACTOR = (0.495 / 0.35) ** 0.27
# two-sided 95% t quantiles
T = [12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179,
     2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060,
     2.056, 2.052, 2.048, 2.045, 2.042]


def t975(df):
    return T[df - 1] if df <= len(T) else 2.0


def pools(path):
    """{value: {seed: peak}}; a seed run twice at one value must agree to the bit."""
    if not os.path.exists(path):
        return {}
    out = {}
    for line in open(path):
        d = json.loads(line)
        for s, p in zip(d['seeds'], d['peaks']):
            prev = out.setdefault(d['value'], {}).setdefault(s, p)
            assert prev == p, (path, d['value'], s, prev, p)
    return out


def interval(logs_a, logs_b):
    """exp of the difference of mean logs (b over a), and its 95% interval."""
    na, nb = len(logs_a), len(logs_b)
    diff = st.mean(logs_b) - st.mean(logs_a)
    se = math.hypot(st.stdev(logs_a) / math.sqrt(na), st.stdev(logs_b) / math.sqrt(nb))
    h = t975(min(na, nb) - 1) * se
    return [100 * (math.exp(x) - 1) for x in (diff, diff - h, diff + h)]


def merged(*paths, only=None):
    """The pools of several files (of the value `only`, else every value); a seed in two files
    must agree to the bit."""
    out = {}
    for path in paths:
        for v, seeds in pools(path).items():
            if only is not None and v != only:
                continue
            for s, p in seeds.items():
                prev = out.setdefault(v, {}).setdefault(s, p)
                assert prev == p, (path, v, s, prev, p)
    return out


def report(p, unscaled_035):
    for v in sorted(p, reverse=True):
        xs = list(p[v].values())
        if len(xs) < 2:
            print(f'  {v} mm: {xs[0]:.2f} MPa, 1 specimen')
            continue
        print(f'  {v} mm: {st.mean(xs):.2f} MPa, SD {st.stdev(xs):.2f}, {len(xs)} specimens '
              f'(seeds {min(p[v])}-{max(p[v])}); SD of the logs {st.stdev(map(math.log, xs)):.3f}')
    if len(p.get(0.495, {})) > 1 and len(p.get(0.35, {})) > 1:
        c, lo, hi = interval([math.log(x) for x in p[0.495].values()],
                             [math.log(x) for x in p[0.35].values()])
        inside = 'within 10%' if -10 < lo and hi < 10 else (
            'outside 10%' if lo > 10 or hi < -10 else 'cannot tell')
        print(f'  per doubling: {c:+.1f}% (95% {lo:+.1f}% to {hi:+.1f}%): {inside}')
    if unscaled_035 is None:
        return
    pairs = [math.log(p[0.35][s] / unscaled_035[s]) for s in sorted(unscaled_035)
             if s in p.get(0.35, {})]
    if len(pairs) > 1:
        e = [x / math.log(FACTOR) for x in pairs]
        h = t975(len(e) - 1) * st.stdev(e) / math.sqrt(len(e))
        print(f'  elasticity to the strengths (x {FACTOR:.4f} at 0.35 mm, {len(e)} packings): '
              f'{st.mean(e):.3f} (95% {st.mean(e) - h:.3f} to {st.mean(e) + h:.3f})')


# At 0.495 mm the two models are one (the factor is 1; seed 1 reproduces session 42's peak to
# the bit), so both share the 0.495 mm pool: session 42's seeds 1-8, this folder's and unscaled/'s.
runs, unscaled_runs = {}, {}
for o in ('parallel', 'perpendicular'):
    at_0495 = merged(S42.format(o), f'{D}/ucs-{o}.jsonl', f'{D}/unscaled/ucs-{o}.jsonl', only=0.495)
    unscaled = merged(S42.format(o), f'{D}/unscaled/ucs-{o}.jsonl', only=0.35)
    unscaled_runs[o] = {**unscaled, **at_0495}
    runs[o] = {**pools(f'{D}/ucs-{o}.jsonl'), **at_0495}
    print(f'{o}, strengths scaled (q = 0.27):')
    report(runs[o], unscaled.get(0.35, {}))
    print(f'{o}, unscaled (q = 0; session 42 and unscaled/):')
    report(unscaled_runs[o], None)

for name, r in (('scaled', runs), ('unscaled', unscaled_runs)):
    par, perp = r['parallel'], r['perpendicular']
    for v in sorted(set(par) & set(perp), reverse=True):
        seeds = sorted(set(par[v]) & set(perp[v]))
        if len(seeds) < 2:
            continue
        logs = [math.log(perp[v][s] / par[v][s]) for s in seeds]
        h = t975(len(logs) - 1) * st.stdev(logs) / math.sqrt(len(logs))
        m = st.mean(logs)
        print(f'{name}: anisotropy per packing at {v} mm ({len(seeds)}): {math.exp(m):.3f} '
              f'({math.exp(m - h):.3f} to {math.exp(m + h):.3f})')
