#!/usr/bin/env python3
"""The settled fill of each fill against the default, paired by replicate (docs/flume.md).

Reads docs/data/settle_medium_45_30.csv (dem-bench flume --settle-only on medium 45/30):
for each fill, the mean change of each figure against the default fill of the same
replicate, in %, with its standard error, over the replicates both have.
"""
import csv
import os
import statistics as st

HERE = os.path.dirname(os.path.abspath(__file__))
FIGS = ['settle_steps', 'height_m', 'bulk_density_kg_m3', 'mass_in_box_kg']

rows = {}
with open(os.path.join(HERE, 'settle_medium_45_30.csv')) as f:
    for r in csv.DictReader(line for line in f if not line.startswith('#')):
        rows.setdefault(r['fill'], {})[int(r['replicate'])] = {k: float(r[k]) for k in FIGS}
base = rows.pop('default')
print('default: ' + ', '.join(
    f'{k} {st.mean(b[k] for b in base.values()):.5g} +- {st.stdev([b[k] for b in base.values()]):.2g} (sd)'
    for k in FIGS) + f' over {len(base)} replicates')
for fill, reps in rows.items():
    common = sorted(set(reps) & set(base))
    out = []
    for k in FIGS:
        d = [100 * (reps[r][k] / base[r][k] - 1) for r in common]
        se = st.stdev(d) / len(d) ** 0.5 if len(d) > 1 else float('nan')
        out.append(f'{k} {st.mean(d):+.1f} +- {se:.1f} %')
    print(f'{fill} ({len(common)} replicates): ' + ', '.join(out))
