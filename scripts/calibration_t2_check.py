#!/usr/bin/env python3
"""Calibration check of T2 against T3 (docs/calibration.md): for the 40 best-scoring runs of a
stage-2 sweep (Table 2 misfit, penalized when not period-1), simulate 100, 130 and 160 ms and
report whether 130 ms is the fastest (an interior optimum, Fig. 4) next to the misfit and the
period-1 residual at 130 ms.  Usage: scripts/calibration_t2_check.py out/cal2/results.json
Needs python3 and a built tree (build/apps/sprawl)."""
import os
root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
import json, subprocess, sys
from concurrent.futures import ThreadPoolExecutor
d=json.load(open(sys.argv[1]))
m=json.load(open(os.path.join(root,'data/measured/paper_table2.json')))['experiments'][0]['observations']
facs=[c['name'] for c in d['columns'] if c['role']=='factor']
def mis(r): return sum(((r[k]-o['value'])/o['sigma'])**2 for k,o in m.items())
rows=[r for r in d['rows'] if r['status']=='ok']
rows.sort(key=lambda r: mis(r)+ 3*max(0,r['period1_residual']-0.05)/0.05)
cands=rows[:40]
def sim(sets, T):
    args=[os.path.join(root,'build/apps/sprawl'),'simulate','--duration','5','--set','simulation.transient=3','--set',f'gait.stride_period={T}']
    for k,v in sets.items(): args+=['--set',f'{k}={v}']
    r=subprocess.run(args,capture_output=True,text=True)
    return json.loads(r.stdout) if r.returncode==0 else None
def ev(r):
    sets={f:r[f] for f in facs}
    out={T: sim(sets,T) for T in (0.10,0.13,0.16)}
    return r, out
with ThreadPoolExecutor(2) as ex: res=list(ex.map(ev,cands))
for r,out in res:
    if not all(out.values()): continue
    v={T:(o['speed'] if o['status']=='ok' else 0) for T,o in out.items()}
    o=out[0.13]
    interior = v[0.13]>v[0.10] and v[0.13]>v[0.16]
    print('%s mis=%.1f p1=%s res=%.2f v100=%.3f v130=%.3f v160=%.3f run=%d' % ('INTERIOR' if interior else '        ', mis(o) if o['status']=='ok' else 99, o['period1'], o['period1_residual'], v[0.10], v[0.13], v[0.16], r['run_index']))
