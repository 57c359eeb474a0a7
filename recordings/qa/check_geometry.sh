#!/usr/bin/env bash
# The screenshot test of the recordings' geometry in the real web viewer on
# WebGL (headless Chromium, software rendering):
#
#   1. `depth_offsets.py`'s 300 squares: as 2D entities they spread into a
#      band (the viewer's depth offsets, rerun-io/rerun#4787: shown, not a
#      failure), as 3D entities in a 3D view they are one square (must pass);
#   2. the shipped recordings at their last iteration: every goal marker's
#      centre inside the workspace bounds (must pass).
#
# Needs `rerun-sdk==0.36.3` and Pillow (pip), Debian's `chromium`, and
# `npm install playwright-core` in the folder QA_DIR (default `qa`, next to
# the repository's root). Writes the pictures to OUT (default `qa-out`).
#
#   bash recordings/qa/check_geometry.sh [OUT]
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
out="$(mkdir -p "${1:-qa-out}" && cd "${1:-qa-out}" && pwd)"
qa="${QA_DIR:-$root/qa}"
wait_s="${WAIT_S:-25}"
failed=0

shoot() { # RECORDING PICTURE_PREFIX [WHEN...] (default: end; see screenshot.mjs)
    local rrd="$1" prefix="$2"
    shift 2
    rerun "$rrd" --serve-web --bind 127.0.0.1 --port 9876 --web-viewer-port 9090 \
        >"$out/serve.log" 2>&1 &
    local pid=$!
    sleep 4
    (cd "$qa" && node "$root/recordings/qa/screenshot.mjs" "$prefix" "$wait_s" "${@:-end}") \
        >/dev/null 2>&1 || true
    # `rerun` may be a launcher whose viewer is a child: stop both.
    pkill -f -- "--serve-web --bind 127.0.0.1 --port 9876" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
    sleep 2
    if [[ ! -f "$prefix-end.png" ]]; then
        echo "no picture of $rrd (see $out/serve.log)"
        failed=1
        return 1
    fi
}

python3 "$root/recordings/qa/depth_offsets.py" "$out"
for kind in 2d 3d; do
    shoot "$out/squares-$kind.rrd" "$out/squares-$kind" || continue
    if python3 "$root/recordings/qa/lines_up.py" squares "$out/squares-$kind-end.png"; then
        :
    elif [[ $kind == 3d ]]; then
        failed=1
    else
        echo "  (expected: 2D entities are shifted by their depth offsets on WebGL)"
    fi
done

# The workspace views' columns in the 1600 x 1000 page: one strategy takes
# the left 3/5; a comparison one column per strategy. The start is measured
# as the recording opens (nothing covers it), the goals at the end (where
# the finished trees are grey: no yellow state colour passes for a goal).
check() { # RECORDING START_X START_Y X0:X1...
    local rrd="$1" sx="$2" sy="$3" name rc
    shift 3
    name="$(basename "$rrd" .rrd)"
    shoot "$root/$rrd" "$out/$name" start end || return 0
    for span in "$@"; do
        python3 "$root/recordings/qa/lines_up.py" inside "$out/$name-start.png" \
            "${span%:*}" "${span#*:}" "$sx" "$sy" || failed=1
        rc=0
        python3 "$root/recordings/qa/lines_up.py" inside "$out/$name-end.png" \
            "${span%:*}" "${span#*:}" || rc=$?
        # 2: every goal covered by the plan (nothing to measure there).
        [[ $rc == 0 || $rc == 2 ]] || failed=1
    done
}
check recordings/case_study_biased.rrd 0.1 0.1 0:955
check recordings/case_study_compare.rrd 0.1 0.1 0:530 536:1063 1070:1600
check recordings/patrol_compare.rrd 0.5 0.1 0:796 804:1600

if [[ $failed != 0 ]]; then
    echo "FAILED: see the pictures in $out"
    exit 1
fi
echo "ok: the pictures are in $out"
