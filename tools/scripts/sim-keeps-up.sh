#!/usr/bin/env bash
# Whether the simulated sonar head keeps up with the survey speed: `cavemap sim` with a real
# cavemapd on its devices, for a fixed wall-clock window at each speed, then the head's own
# count of pings commanded, sent, late and lost (`cavemap sim --stats`, SeanetHeadStats).
# One line of a Markdown table per speed.
#
#   tools/scripts/sim-keeps-up.sh [BUILD_DIR] [OUT_DIR]
#
# Environment: WORLD (cave), SURVEY (short), SPEEDS ("1 6 12 24"), WINDOW (90; seconds of wall
# clock per speed, less if the survey ends first). Needs jq.
set -euo pipefail
build=$(cd "${1:-build}" && pwd)
out=${2:-sim-keeps-up}
mkdir -p "$out"
out=$(cd "$out" && pwd)
world=${WORLD:-cave}
survey=${SURVEY:-short}
window=${WINDOW:-90}
stats=()  # older builds have no --stats: their line shows the pings sent alone
"$build/bin/cavemap" sim --help 2>/dev/null | grep -q -- --stats && stats=(--stats)
echo "| world | speed | wall s | pings commanded | sent | late | lost | lost % | render ms (mean / max) | load |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for speed in ${SPEEDS:-1 6 12 24}; do
  dir="$out/$world-$speed"
  rm -rf "$dir" && mkdir -p "$dir"
  "$build/bin/cavemap" sim --world "$world" --survey "$survey" --speed "$speed" \
    --pty-dir "$dir/pty" --config-out "$dir/cavemapd.json" ${stats[@]+"${stats[@]}" "$dir/stats.json"} \
    --linger 1 >"$dir/sim.log" 2>&1 &
  sim=$!
  for _ in $(seq 100); do [ -e "$dir/pty/sonar" ] && [ -s "$dir/cavemapd.json" ] && break; sleep 0.1; done
  "$build/bin/cavemapd" --config "$dir/cavemapd.json" --state-dir "$dir/state" --api-port 0 \
    >"$dir/cavemapd.log" 2>&1 &
  daemon=$!
  start=$(date +%s.%N)
  for _ in $(seq "$window"); do kill -0 "$sim" 2>/dev/null || break; sleep 1; done
  kill -INT "$sim" 2>/dev/null || true
  wait "$sim" || true
  wall=$(echo "$(date +%s.%N) - $start" | bc)
  kill -TERM "$daemon" 2>/dev/null || true
  wait "$daemon" || true
  load=$(cut -d' ' -f1 /proc/loadavg)
  if [ ! -s "$dir/stats.json" ]; then  # a cavemap without --stats: the pings it sent
    sent=$(grep -o '[0-9]* pings' "$dir/sim.log" | tail -1 | cut -d' ' -f1)
    echo "| $world | ${speed}x | $(printf %.0f "$wall") | | ${sent:-?} | | | | | $load |"
    continue
  fi
  jq -r --arg w "$world" --arg s "$speed" --arg t "$(printf %.0f "$wall")" --arg l "$load" \
    '.sonar | "| \($w) | \($s)x | \($t) | \(.pings_commanded) | \(.pings_sent) | \(.pings_late) | " +
     "\(.pings_lost) | \(.lost_fraction * 1000 | round / 10) | " +
     "\(.render_mean_ms * 100 | round / 100) / \(.render_max_ms * 10 | round / 10) | \($l) |"' \
    "$dir/stats.json"
done
