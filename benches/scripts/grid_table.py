#!/usr/bin/env python3
"""Per-iteration time, set-up and whole-plan time of `nngtl plan` (biased,
seed 1) on the stress grids, for one or more binaries run alternately, best
of 5 runs per cell; the "Many obstacles" tables of
docs/performance.md."""
import json,subprocess,time,sys

# usage: grid_table.py NAME=BIN [NAME=BIN ...]; the grids first made by
# `python3 ../shared/stress.py N /tmp/sN.toml` for N in 50 200 400 800 1600.
bins=dict(a.split('=',1) for a in sys.argv[1:]) or {'nngtl':'target/debug/nngtl'}
R=5
res={}
def run(b,args):
    t=time.perf_counter(); subprocess.run([b]+args,stdout=subprocess.DEVNULL,stderr=subprocess.DEVNULL,check=("--max-iterations" not in args)); return time.perf_counter()-t
for n in [50,200,400,800,1600]:
    for r in range(R):
        for k,b in bins.items():
            w=run(b,['plan',f'/tmp/s{n}.toml','--strategy','biased','--seed','1','--plan-out','/tmp/t.json'])
            d=json.load(open('/tmp/t.json'))['stats']
            pi=d['prefix']['seconds']/d['prefix']['iterations']*1e6
            setup=w-d['prefix']['seconds']-d['suffix']['seconds']
            vb=run(b,['plan',f'/tmp/s{n}.toml','--strategy','biased','--max-iterations','1','--plan-out','/tmp/t.json'])
            vu=run(b,['plan',f'/tmp/s{n}.toml','--strategy','uniform','--max-iterations','1','--plan-out','/tmp/t.json'])
            e=res.setdefault((n,k),{'pi':[],'setup':[],'wall':[],'vg':[]})
            e['pi'].append(pi); e['setup'].append(setup); e['wall'].append(w); e['vg'].append(vb-vu)
for k in bins:
    base=min(res[(50,k)]['pi'])
    for n in [50,200,400,800,1600]:
        e=res[(n,k)]
        print(k,n,'per-it %.1f us ratio %.2f setup %.3f wall %.3f vg %.3f'%(min(e['pi']),min(e['pi'])/base,min(e['setup']),min(e['wall']),min(e['vg'])))
