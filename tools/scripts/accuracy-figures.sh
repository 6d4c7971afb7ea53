#!/usr/bin/env bash
# The figures of docs/accuracy.md: `cavemap demo` (a simulated survey through a real cavemapd)
# for each world at several noise levels, one line of a Markdown table per run.
#
#   tools/scripts/accuracy-figures.sh [BUILD_DIR] [OUT_DIR]
#
# Environment: WORLDS ("pool cave"), SURVEY (short), ECHO ("0 1 2"; echo noise levels),
# POSITION ("1"; position noise scales), SEEDS ("1"), POOL_SPEED (4), CAVE_SPEED (6).
# The last three columns are after wall filling (`cavemap fill` with its defaults, run by the
# demo). Needs jq. Each run takes the survey's duration / speed plus about 20 s.
set -euo pipefail
build=${1:-build}
out=${2:-accuracy-runs}
mkdir -p "$out"
echo "| world | survey | echo noise | position noise | seed | coverage | precision | occupied cells | rays | map memory | coverage filled | precision filled | cells filled |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
for world in ${WORLDS:-pool cave}; do
  speed=${POOL_SPEED:-4}
  [ "$world" = cave ] && speed=${CAVE_SPEED:-6}
  for seed in ${SEEDS:-1}; do
    for pn in ${POSITION:-1}; do
      for en in ${ECHO:-0 1 2}; do
        dir="$out/$world-${SURVEY:-short}-e$en-p$pn-s$seed"
        "$build/bin/cavemap" demo --world "$world" --survey "${SURVEY:-short}" --speed "$speed" \
          --seed "$seed" --noise "$en" --position-noise "$pn" --out "$dir" --quiet >"$dir.out" 2>&1 ||
          { echo "| $world | ${SURVEY:-short} | $en | $pn | $seed | failed: see $dir.out |"; continue; }
        jq -r '"| \(.world) | \(.survey) | \(.noise) | \(.position_noise) | \(.seed) | " +
               "\(.accuracy.coverage * 1000 | round / 10) % | \(.accuracy.precision * 1000 | round / 10) % | " +
               "\(.accuracy.occupied_cells) | \(.rays.integrated) | " +
               "\(.map.memory_bytes / 1048576 * 10 | round / 10) MiB | " +
               "\(.accuracy_filled.coverage * 1000 | round / 10) % | " +
               "\(.accuracy_filled.precision * 1000 | round / 10) % | \(.accuracy_filled.cells_filled) |"' \
          "$dir/summary.json"
      done
    done
  done
done
