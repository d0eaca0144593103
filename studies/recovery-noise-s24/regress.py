# Local response surface of a calibration search: python3 regress.py OUTCOME.json (needs numpy).
# OUTCOME.json: the synthetic recovery of tests/calibration.rs with its every point, written by
#   SHALE_DEM_RECOVERY_OUT=OUTCOME.json cargo test --release --test calibration [-- --ignored eight]
import json, sys, numpy as np
d = json.load(open(sys.argv[1]))
radius = float(sys.argv[2]) if len(sys.argv) > 2 else 1.2
truth = np.array(d['truth']); T = np.log(np.array(d['targets']))
tr = [e for e in d['outcome']['trace'] if np.isfinite(e['objective']) and all(s is not None and s > 0 for s in e['sims'])]
best = d['outcome']['best']
xb = np.log(np.array(best['values']))
print('best', ['%+.2f%%' % (100*(v/t-1)) for v, t in zip(best['values'], truth)], 'obj %.5f' % best['objective'], 'points', len(tr))
X = np.array([np.log(np.array(e['values'],dtype=float)) for e in tr]); Y = np.log(np.array([e['sims'] for e in tr], dtype=float))
for rad in [0.6, 0.8, 1.0, 1.2, 1.6, 2.5]:
    dist = np.abs(X - xb).max(axis=1)
    m = dist <= rad
    if m.sum() < 6: continue
    A = np.hstack([np.ones((m.sum(), 1)), X[m] - xb])
    coef, *_ = np.linalg.lstsq(A, Y[m], rcond=None)
    c = coef[0]; J = coef[1:].T  # 6 x 4
    dx, *_ = np.linalg.lstsq(J, T - c, rcond=None)
    xs = np.exp(xb + dx)
    res = Y[m] - A @ coef
    print('radius %.1f n %d' % (rad, m.sum()), ['%+.2f%%' % (100*(v/t-1)) for v, t in zip(xs, truth)], 'fit rms %.4f' % np.sqrt((res**2).mean()))
m = np.abs(X - xb).max(axis=1) <= 2.5
A = np.hstack([np.ones((m.sum(), 1)), X[m] - xb])
coef, *_ = np.linalg.lstsq(A, Y[m], rcond=None)
J = coef[1:].T
names = ['E par','E perp','UCS par','UCS perp','PL par','PL perp']
print('regression sensitivities d ln target / d ln knob (emod, joint kn, cohesion, joint tensile)')
for n_, row in zip(names, J): print('%-9s' % n_, ' '.join('%+.3f' % v for v in row))
res = Y[m] - A @ coef
print('residual sd per target', ' '.join('%.3f' % v for v in res.std(axis=0, ddof=5)))
u, s, vt = np.linalg.svd(J); print('singular values', s); print('weakest direction', vt[-1])
sd = res.std(axis=0, ddof=5); sd = np.maximum(sd, 1e-3)
W = np.diag(1/sd)
c = coef[0]
dx, *_ = np.linalg.lstsq(W @ J, W @ (T - c), rcond=None)
print('weighted GN from regression', ['%+.2f%%' % (100*(v/t-1)) for v, t in zip(np.exp(xb+dx), truth)])
cov = np.linalg.inv(J.T @ np.diag(1/sd**2) @ J)
print('predicted param sd (weighted) %', 100*np.sqrt(np.diag(cov)))
cov_u = np.linalg.inv(J.T @ J) @ J.T @ np.diag(sd**2) @ J @ np.linalg.inv(J.T @ J)
print('predicted param sd (unweighted) %', 100*np.sqrt(np.diag(cov_u)))
pred_truth = c + J @ (np.log(truth) - xb)
print('targets (the truth realization) minus the local surface at the truth, in log:', ' '.join('%+.3f' % v for v in (T - pred_truth)))
print('in units of the residual sd:', ' '.join('%+.1f' % v for v in (T - pred_truth) / sd))
