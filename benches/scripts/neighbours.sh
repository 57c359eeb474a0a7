#!/bin/bash
# usage: benches/scripts/neighbours.sh BIN [ROUNDS]
# The radius against k-nearest rows of docs/long-runs.md ("The k-nearest rule"): patrol with one
# suffix tree at `--refine` 2500 and 20000, and the default patrol at 50000,
# both rules alternately, ROUNDS (3) rounds; then the default patrol at 2500
# and 10000, recorded and not, once per rule; then the timing bench's four
# workloads at 1k / 10k / 100k nodes, both rules alternately. Prints one
# line per run: what, rule, --refine, wall s, peak RSS KB, iterations, cost
# (the recorded rows: file bytes instead of the cost).
BIN=$1; ROUNDS=${2:-3}
root=$(cd "$(dirname "$0")/../.." && pwd)
S=$root/scenarios/patrol.toml
tmp=$(mktemp -d)
sed 's/^lambda = 0.2$/lambda = 0.2\nmax_suffix_trees = 1/' "$S" > "$tmp/patrol1.toml"
run() { # what scenario rule N [extra...]
  local what=$1 sc=$2 rule=$3 N=$4; shift 4
  /usr/bin/time -f "%e %M" -o "$tmp/tm" "$BIN" plan "$sc" --strategy biased --seed 1 --refine "$N" --neighbours "$rule" --plan-out "$tmp/p.json" "$@" > "$tmp/o" 2>&1
  local it cost
  it=$(grep -o '[0-9]* iterations in all' "$tmp/o" | grep -o '^[0-9]*')
  cost=$(grep -o 'cost: [0-9.]*' "$tmp/o" | grep -o '[0-9.]*$')
  if [ -f "$tmp/r.rrd" ]; then cost=$(stat -c %s "$tmp/r.rrd"); rm -f "$tmp/r.rrd"; fi
  echo "$what $rule $N $(cat "$tmp/tm") $it $cost"
}
for r in $(seq "$ROUNDS"); do for rule in radius k-nearest; do
  run one-suffix-tree "$tmp/patrol1.toml" $rule 2500
  run one-suffix-tree "$tmp/patrol1.toml" $rule 20000
  run default "$S" $rule 50000
done; done
for rule in radius k-nearest; do for N in 2500 10000; do
  run default "$S" $rule $N
  run recorded "$S" $rule $N --record "$tmp/r.rrd"
done; done
for r in $(seq "$ROUNDS"); do for rule in radius k-nearest; do
  "$BIN" bench --instances 1 --strategies biased --anytime-iterations 0 --tree-sizes 1000,10000,100000 --neighbours $rule --out "$tmp/tb" 2>/dev/null | grep -E "^time per|nodes:" | sed "s/^/timing $rule /"
done; done
rm -rf "$tmp"
