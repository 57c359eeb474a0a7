#!/bin/bash
# usage: benches/scripts/long_runs.sh BEFORE_BIN AFTER_BIN
# The long-runs table of docs/long-runs.md: patrol with one suffix tree (`--refine`
# 2500 and 20000, both builds alternately, 3 runs each), then the AFTER build
# on the default patrol at `--refine` 2500, 10000 and 50000, unrecorded and
# recorded (wall s, peak RSS KB, file bytes). Prints one line per run.
BEFORE=$1; AFTER=$2
root=$(cd "$(dirname "$0")/../.." && pwd)
S=$root/scenarios/patrol.toml
tmp=$(mktemp -d)
sed 's/^lambda = 0.2$/lambda = 0.2\nmax_suffix_trees = 1/' "$S" > "$tmp/patrol1.toml"
for r in 1 2 3; do for b in before after; do for N in 2500 20000; do
  bin=$BEFORE; [ $b = after ] && bin=$AFTER
  /usr/bin/time -f "%e %M" -o "$tmp/tm" "$bin" plan "$tmp/patrol1.toml" --strategy biased --seed 1 --refine $N --plan-out "$tmp/p.json" -q >/dev/null 2>&1
  echo "one-suffix-tree $b $N $(cat "$tmp/tm")"
done; done; done
for N in 2500 10000 50000; do
  /usr/bin/time -f "%e %M" -o "$tmp/tm" "$AFTER" plan "$S" --strategy biased --seed 1 --refine $N --plan-out "$tmp/p.json" -q >/dev/null 2>&1
  echo "default plain $N $(cat "$tmp/tm")"
  /usr/bin/time -f "%e %M" -o "$tmp/tm" "$AFTER" plan "$S" --strategy biased --seed 1 --refine $N --record "$tmp/r.rrd" --plan-out "$tmp/p.json" -q >/dev/null 2>&1
  echo "default record $N $(cat "$tmp/tm") $(stat -c %s "$tmp/r.rrd")"
  rm -f "$tmp/r.rrd"
done
rm -rf "$tmp"
