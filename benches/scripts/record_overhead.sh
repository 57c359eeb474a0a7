#!/bin/bash
# usage: benches/scripts/record_overhead.sh BEFORE_BIN AFTER_BIN [ROUNDS] [PLAN OPTIONS...]
# The recording overhead of docs/recording.md ("Recording overhead on long
# runs"): the default patrol, biased, seed 1, at
# `--refine` 2500 and 10000; each round runs AFTER unrecorded, BEFORE
# recorded and AFTER recorded, one after the other (ROUNDS rounds, default
# 5), so that the three see the machine in the same state. Prints every run
# (wall s, peak RSS KB, file bytes), then the medians and the overheads
# (recorded / unrecorded). Extra options go to every `plan` (e.g.
# `--neighbours k-nearest`).
BEFORE=$1; AFTER=$2; ROUNDS=${3:-5}; shift 3 2>/dev/null || shift $#
root=$(cd "$(dirname "$0")/../.." && pwd)
S=$root/scenarios/patrol.toml
tmp=$(mktemp -d)
run() { # label bin N [--record]
  local label=$1 bin=$2 N=$3; shift 3
  /usr/bin/time -f "%e %M" -o "$tmp/tm" "$bin" plan "$S" --strategy biased --seed 1 \
    --refine "$N" --plan-out "$tmp/p.json" -q "$@" "${EXTRA[@]}" >/dev/null 2>&1
  local bytes=0
  [ -f "$tmp/r.rrd" ] && bytes=$(stat -c %s "$tmp/r.rrd")
  echo "$N $label $(cat "$tmp/tm") $bytes"
  rm -f "$tmp/r.rrd"
}
EXTRA=("$@")
for N in 2500 10000; do
  for r in $(seq "$ROUNDS"); do
    run plain "$AFTER" "$N"
    run before "$BEFORE" "$N" --record "$tmp/r.rrd"
    run after "$AFTER" "$N" --record "$tmp/r.rrd"
  done
done | tee "$tmp/runs.txt"
python3 - "$tmp/runs.txt" <<'EOF'
import statistics, sys
runs = {}
for line in open(sys.argv[1]):
    n, label, wall, rss, size = line.split()
    runs.setdefault((int(n), label), []).append((float(wall), int(rss), int(size)))
for n in sorted({k[0] for k in runs}):
    med = {l: statistics.median(w for w, _, _ in v) for (m, l), v in runs.items() if m == n}
    plain = med.get("plain")
    for l in ("before", "after"):
        v = runs.get((n, l), [])
        if not v or not plain:
            continue
        walls = " / ".join(f"{w:.2f}" for w, _, _ in v)
        rss = max(r for _, r, _ in v) // 1024
        print(f"--refine {n} {l}: {walls} s (median {med[l]:.2f}), plain median {plain:.2f} s: "
              f"{med[l] / plain:.2f}x; peak RSS {rss} MB; {v[-1][2]:,} bytes")
EOF
rm -rf "$tmp"
