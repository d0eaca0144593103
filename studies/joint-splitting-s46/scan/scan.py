"""Summarises run.sh's folders: per joint-strength factor k and seed, the UCS along the laminae,
its joint breaks before the peak (the peak's step from curve.csv, a row every 50 steps), and the
point-load force with its joint breaks. Usage: python3 scan.py OUT (needs numpy)."""
import json, os, sys
import numpy as np
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..', 'band-width-s46'))
from band import peak_step, point_arrays

out = sys.argv[1]
print('k  seed  UCS (MPa)  joint breaks before the peak (tensile, shear) / smooth joints  PL force (kN)  joint breaks in the block')
for k in (1, 3, 10, 30):
    for s in (1, 2):
        u, p = f'{out}/ucs-j{k}-{s}', f'{out}/pl-j{k}-{s}'
        res = json.load(open(f'{u}/result.json'))
        peak = peak_step(u)
        cr = point_arrays(f'{u}/final_cracks.vtu')
        pre = (cr['joint'] == 1) & (cr['step'] < peak)
        joints = res['specimen']['bonds']['joint_bonds']
        pl = json.load(open(f'{p}/result.json'))['point_load']
        pc = point_arrays(f'{p}/final_cracks.vtu')
        print(f"{k:<3}{s:<6}{res['ucs']['ucs'] / 1e6:<11.2f}"
              f"{int(pre.sum())} ({int(np.sum(pre & (cr['mode'] == 0)))}, {int(np.sum(pre & (cr['mode'] == 1)))}) / {joints:<40}"
              f"{pl['peak_force'] / 1e3:<15.3f}{int(np.sum(pc['joint'] == 1))}")
