#!/usr/bin/env bash
# Remakes the example recordings and pictures of this folder from the shipped
# scenarios. Deterministic: the same build gives the same logical content.
set -euo pipefail
cd "$(dirname "$0")/.."
run() { cargo run --quiet -- "$@"; }
run plan scenarios/case_study.toml --strategy biased --seed 1 --refine 300 \
    --record recordings/case_study_biased.rrd --png recordings/case_study_biased.png --quiet
run compare scenarios/case_study.toml --strategies uniform,biased,nn --seed 1 \
    --record recordings/case_study_compare.rrd
run render recordings/case_study_compare.rrd --strategy nn --png recordings/case_study_nn.png
run compare scenarios/patrol.toml --strategies uniform,biased --seed 2 \
    --record recordings/patrol_compare.rrd
run render recordings/patrol_compare.rrd --strategy biased --png recordings/patrol_biased.png
run compare scenarios/corridor.toml --strategies uniform,biased --seed 3 \
    --record recordings/corridor_compare.rrd
run compare scenarios/office.toml --seed 1 --record recordings/office_compare.rrd
