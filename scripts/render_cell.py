#!/usr/bin/python3
"""Renders a split-bottom snapshot (.vtp written by wetdem_split_bottom) to a PNG: a view from
above and an (r, z) section, coloured by the azimuthal angular velocity over that of the rotating
wall, so the shear band between the moving and the resting material shows.

usage: scripts/render_cell.py OUTPUT_FOLDER [PNG] [--omega RAD_PER_S]
"""
import argparse
import math
import re
import sys
from pathlib import Path


def read_vtp(path):
    text = Path(path).read_text()
    arrays = {}
    for m in re.finditer(r'<DataArray([^>]*)>(.*?)</DataArray>', text, re.S):
        attrs, body = m.group(1), m.group(2)
        name = re.search(r'Name="([^"]*)"', attrs)
        comps = re.search(r'NumberOfComponents="(\d+)"', attrs)
        values = [float(v) for v in body.split()]
        n = int(comps.group(1)) if comps else 1
        key = name.group(1) if name else 'points'
        arrays[key] = [values[i:i + n] for i in range(0, len(values), n)] if n > 1 else values
    return arrays


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('folder')
    ap.add_argument('png', nargs='?')
    ap.add_argument('--omega', type=float, default=2 * math.pi * 0.19)
    a = ap.parse_args()
    shots = sorted(Path(a.folder).glob('particles_*.vtp'))
    if not shots:
        sys.exit(f'render_cell.py: no particles_*.vtp in {a.folder}')
    d = read_vtp(shots[-1])
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    xs, ys, zs, ratio, rs = [], [], [], [], []
    glued = d.get('glued', [0] * len(d['radius']))
    for (x, y, z), (vx, vy, vz), r, g in zip(d['Points'] if 'Points' in d else d['points'],
                                             d['velocity'], d['radius'], glued):
        if g:
            continue
        rho = math.hypot(x, y)
        omega = (x * vy - y * vx) / (rho * rho)
        xs.append(x * 1e3), ys.append(y * 1e3), zs.append(z * 1e3), rs.append(rho * 1e3)
        ratio.append(omega / a.omega)
    fig, (top, side) = plt.subplots(1, 2, figsize=(12, 5))
    order = sorted(range(len(zs)), key=lambda k: zs[k])
    sc = top.scatter([xs[k] for k in order], [ys[k] for k in order], c=[ratio[k] for k in order],
                     s=4, cmap='viridis', vmin=0, vmax=1)
    top.set_aspect('equal')
    top.set_xlabel('x [mm]'), top.set_ylabel('y [mm]')
    top.set_title('from above (top layer shows)')
    side.scatter(rs, zs, c=ratio, s=4, cmap='viridis', vmin=0, vmax=1)
    side.set_xlabel('r [mm]'), side.set_ylabel('z [mm]')
    side.set_title('(r, z) section, all azimuths')
    fig.colorbar(sc, ax=[top, side], label='angular velocity / wall angular velocity')
    fig.suptitle(f'split-bottom cell, {shots[-1].name}')
    out = a.png or str(Path(a.folder) / 'cell.png')
    fig.savefig(out, dpi=110)
    print(out)


if __name__ == '__main__':
    main()
