#!/bin/bash
# usage: benches/scripts/same_plans.sh BIN_A BIN_B
# Whether two nngtl builds give the same plan files (time fields aside) on
# the shipped scenarios, three stress grids (made first with
# `python3 ../shared/stress.py N /tmp/sN.toml`, N = 50, 400, 1600) and 20
# generated scenarios, uniform / biased / nn, seeds 1 and 2.
A=$1; B=$2; d=0; n=0
root=$(cd "$(dirname "$0")/../.." && pwd)
out=$(mktemp -d)
[ -d /tmp/gen ] || $A generate /tmp/gen --count 20 --seed 5 >/dev/null 2>&1
same() {
python3 - "$1" "$2" <<'PY'
import json,sys
a=json.load(open(sys.argv[1]));b=json.load(open(sys.argv[2]))
def strip(x):
  if isinstance(x,dict): return {k:strip(v) for k,v in x.items() if 'second' not in k and 'time' not in k}
  if isinstance(x,list): return [strip(v) for v in x]
  return x
print('same' if strip(a)==strip(b) else 'DIFF')
PY
}
for sc in $root/scenarios/*.toml /tmp/s50.toml /tmp/s400.toml /tmp/s1600.toml /tmp/gen/*.toml; do
  for st in uniform biased nn; do
    case "$sc" in /tmp/s1600*|/tmp/s400*) [ $st = biased ] || continue;; esac
    case "$sc" in /tmp/gen/*) [ $st = nn ] && continue;; esac
    for seed in 1 2; do
      n=$((n+1))
      $A plan $sc --strategy $st --seed $seed --plan-out $out/a.json >$out/a.log 2>&1; ra=$?
      $B plan $sc --strategy $st --seed $seed --plan-out $out/b.json >$out/b.log 2>&1; rb=$?
      if [ $ra != $rb ]; then echo "RC DIFF $sc $st $seed"; d=$((d+1)); continue; fi
      [ $ra = 0 ] || continue
      r=$(same $out/a.json $out/b.json)
      [ "$r" = same ] || { echo "DIFF $sc $st $seed"; d=$((d+1)); }
    done
  done
done
echo "runs $n differ $d"
