# The shipped calibration's search precision, computed after the fact from its evaluated points
# (sensitivities.txt, the `[values] -> [sims] objective` lines) as calibrate::search_precision
# does for a calibration run from session 24 on: a linear fit of every target's log on the
# knobs' logs over the distinct points within twice the difference step (0.5) of the best one,
# its scatter propagated to the knobs' least-squares values. python3 precision.py (needs numpy).
import re, numpy as np
pts = []
for l in open('sensitivities.txt'):
    m = re.match(r'\[(.*?)\] -> \[(.*?)\] objective ([0-9.]+)', l)
    if m:
        pts.append((np.array([float(x) for x in m.group(1).split(',')]),
                    np.array([float(x) for x in m.group(2).split(',')]), float(m.group(3))))
knobs = ['matrix tensile', 'matrix cohesion', 'joint tensile', 'joint cohesion']
names = ['E par', 'E perp', 'UCS par', 'UCS perp', 'PL par', 'PL perp']
best = min(pts, key=lambda p: p[2]); xb = np.log(best[0])
X = np.array([np.log(p[0]) for p in pts]); Y = np.log(np.array([p[1] for p in pts]))
radius = 2 * 0.5
m = np.abs(X - xb).max(axis=1) <= radius
k = int(m.sum()); dof = k - len(knobs) - 1
A = np.hstack([np.ones((k, 1)), X[m] - xb])
coef, *_ = np.linalg.lstsq(A, Y[m], rcond=None)
J = coef[1:].T
res = Y[m] - A @ coef
sd = np.sqrt((res ** 2).sum(axis=0) / dof)
G = np.linalg.inv(J.T @ J) @ J.T
se = np.sqrt(np.diag(G @ np.diag(sd ** 2) @ G.T))
print('best point (objective %.5f): %s' % (best[2], ', '.join('%s %.4g' % (n, v) for n, v in zip(knobs, best[0]))))
print('%d of %d points within exp(+-%.1f), %d degrees of freedom' % (k, len(pts), radius, dof))
print('scatter about the surface (log):', ', '.join('%s %.3f' % (n, s) for n, s in zip(names, sd)))
print('search SE of each knob (log, about relative):', ', '.join('%s %.1f%%' % (n, 100 * s) for n, s in zip(knobs, se)))
