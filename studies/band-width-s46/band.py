"""Where a parallel UCS specimen's matrix cracks lie relative to its lamination planes.

Reads the folders `simulate ucs --orientation parallel --vtk --out DIR` writes (result.json,
curve.csv, final_particles.vtu, final_bonds.vtu, final_cracks.vtu) and prints, per group of
folders, by the distance of a crack (or a contact's branch midpoint) to the nearest plane:
- the matrix cracks before the peak per flat-joint contact, relative to the whole specimen's;
- the share of flat-joint contacts whose branch lies within 60 degrees of the planes' normal
  (the contacts a lateral expansion opens, where the tensile matrix cracks form);
- their ratio: the pre-peak crack rate of those contacts, relative to the whole specimen's;
- the band per face: the width of material that would carry no crack, the deficit of that
  rate under the far field's (bins from 1.5 mm) summed over the bins nearer than 1.5 mm.

Usage: python3 band.py LABEL=DIR,DIR,... [LABEL=DIR,...]   (needs numpy)
Only planes normal to x (loading parallel to the laminae) are handled: the offset is read
from result.json's specimen record, the spacing is the shipped 7.5 mm.
"""
import csv, json, sys
import xml.etree.ElementTree as ET
import numpy as np

SPACING = 7.5e-3
BIN_MM = 0.125
BINS_MM = np.arange(0.0, 3.75 + 1e-9, BIN_MM)


def point_arrays(path, lines=False):
    root = ET.parse(path).getroot()
    data = {}
    for section in ('PointData', 'CellData'):
        for node in root.iter(section):
            for da in node.iter('DataArray'):
                data[da.get('Name')] = np.array(da.text.split(), dtype=float)
    pts = root.find('.//Points/DataArray')
    data['points'] = np.array(pts.text.split(), dtype=float).reshape(-1, 3)[:, :2]
    if lines:
        conn = next(da for da in root.iter('DataArray') if da.get('Name') == 'connectivity')
        data['connectivity'] = np.array(conn.text.split(), dtype=int).reshape(-1, 2)
    return data


def to_plane(x, offset):
    u = np.mod(-x - offset, SPACING)
    return np.minimum(u, SPACING - u) * 1e3


def peak_step(d):
    """The step of a UCS run's peak: curve.csv has a row every 50 steps (the shipped
    [ucs_test] record_every)."""
    stress = [float(r[1]) for r in list(csv.reader(open(f'{d}/curve.csv')))[1:]]
    return 50 * int(np.argmax(stress))


def specimen(d):
    res = json.load(open(f'{d}/result.json'))
    offset = res['specimen']['lamination_offset']
    cracks = point_arrays(f'{d}/final_cracks.vtu')
    particles = point_arrays(f'{d}/final_particles.vtu')
    discs = particles['points']
    bonds = point_arrays(f'{d}/final_bonds.vtu', lines=True)
    fj = bonds['model'] == 2
    a, b = discs[bonds['connectivity'][fj, 0]], discs[bonds['connectivity'][fj, 1]]
    branch = b - a
    across = np.abs(branch[:, 0]) / np.hypot(branch[:, 0], branch[:, 1]) > 0.5
    pre = (cracks['step'] < peak_step(d)) & (cracks['joint'] == 0)
    return dict(
        crack=np.histogram(to_plane(cracks['points'][pre, 0], offset), BINS_MM)[0],
        contact=np.histogram(to_plane(0.5 * (a + b)[:, 0], offset), BINS_MM)[0],
        across=np.histogram(to_plane(0.5 * (a + b)[across, 0], offset), BINS_MM)[0],
        rmean=float(np.mean(particles['radius'])),
        ucs=res['ucs']['ucs'] / 1e6,
        bonds=res['specimen']['bonds'],
    )


def main(groups):
    print('distance to plane (mm):  ' + ' '.join(f'{x:4.2f}' for x in BINS_MM[:-1]))
    for label, dirs in groups:
        rows = [specimen(d) for d in dirs]
        crack = sum(r['crack'] for r in rows)
        contact = sum(r['contact'] for r in rows)
        across = sum(r['across'] for r in rows)
        rate = (crack / contact) / (crack.sum() / contact.sum())
        share = (across / contact) / (across.sum() / contact.sum())
        b = rows[0]['bonds']
        print(f'{label}: {len(rows)} specimens, mean radius {rows[0]["rmean"]*1e3:.3f} mm, '
              f'smooth joints {b["joint_bonds"]} of {b["joint_bonds"] + b["matrix_bonds"]} bonds, '
              f'UCS {np.mean([r["ucs"] for r in rows]):.2f} MPa, '
              f'{crack.sum() / len(rows):.0f} matrix cracks before the peak per specimen')
        print('  crack rate per contact:  ' + ' '.join(f'{v:4.2f}' for v in rate))
        print('  share across-oriented:   ' + ' '.join(f'{v:4.2f}' for v in share))
        per = rate / share
        print('  rate per such contact:   ' + ' '.join(f'{v:4.2f}' for v in per))
        d_mean = 2e3 * rows[0]['rmean']
        deficit = band(crack, across)
        each = [band(r['crack'], r['across']) for r in rows]
        se = np.std(each, ddof=1) / np.sqrt(len(each))
        print(f'  band per face: {deficit:.3f} mm (specimens {np.mean(each):.3f} +- {se:.3f} SE) = '
              f'{deficit / d_mean:.3f} mean disc diameters ({d_mean:.3f} mm)')


def band(crack, across):
    """The width (mm) of material that would carry no crack, per face: the deficit of the
    opened contacts' crack rate (cracks per across-oriented contact; its scale cancels) under
    the far field's (1.5 mm and beyond), summed over the bins nearer than 1.5 mm."""
    per = crack / across
    far = per[BINS_MM[:-1] >= 1.5].mean()
    near = BINS_MM[:-1] < 1.5
    return float(np.sum(1.0 - per[near] / far) * BIN_MM)


if __name__ == '__main__':
    groups = []
    for arg in sys.argv[1:]:
        label, dirs = arg.split('=', 1)
        groups.append((label, dirs.split(',')))
    main(groups)
