#!/usr/bin/env bash
# The live delay, ping to map (docs/benchmarks.md): `cavemap sim` with all four devices on
# pseudo-terminals at real time and cavemapd on the configuration it writes, twice in one run:
# first with the former behaviour (a snapshot at most every 250 ms, every ping waiting for the
# next sample of every source), then with the defaults. Prints, from each daemon's STATUS, a
# ping's receive time to the publication that made its cells visible (map.delay_ms), the pose
# pipeline's part (pose.rays.wait_ms) and the ratio of the two runs' p99.
#
#   tests/bench/live_delay.sh [SECONDS=90] [WORLD=pool]
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
seconds=${1:-90} world=${2:-pool}
bin=$here/build/bin
dir=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$dir"
}
trap cleanup EXIT

# One run: the sim, a daemon on its config with the overrides given as JSON, STATUS at the end.
run() {  # name, overrides (JSON merged into the config's top-level sections)
  local name=$1 overrides=$2 d=$dir/$1
  mkdir -p "$d"
  "$bin/cavemap" sim --world "$world" --survey short --pty-dir "$d/pty" --speed 1 \
    --config-out "$d/sim.json" --linger 600 > "$d/sim.log" 2>&1 &
  local sim=$!
  pids+=("$sim")
  for _ in $(seq 100); do [ -s "$d/sim.json" ] && break; sleep 0.1; done
  node -e '
const fs = require("fs"); const c = JSON.parse(fs.readFileSync(process.argv[1]));
const o = JSON.parse(process.argv[2]);
for (const k of Object.keys(o)) c[k] = Object.assign(c[k] || {}, o[k]);
c.acquisition_log = Object.assign(c.acquisition_log || {}, { directory: process.argv[3] });
c.api = Object.assign(c.api || {}, { http: { port: 0 } });
fs.writeFileSync(process.argv[4], JSON.stringify(c));' "$d/sim.json" "$overrides" "$d/logs" "$d/cfg.json"
  "$bin/cavemapd" --config "$d/cfg.json" --state-dir "$d/state" --api-port 0 > "$d/cavemapd.log" 2>&1 &
  local daemon=$!
  pids+=("$daemon")
  for _ in $(seq 100); do [ -s "$d/state/api.port" ] && break; sleep 0.1; done
  sleep "$seconds"
  "$bin/cavemap" status --json --port "$(cat "$d/state/api.port")" > "$d/status.json"
  kill "$daemon" "$sim" 2>/dev/null || true
  wait "$daemon" "$sim" 2>/dev/null || true
  cp "$d/status.json" "$dir/$name.json"
}

run before '{"map":{"publish_interval_ms":250},"pose":{"hold_tolerance":0}}'
run now '{}'
node -e '
const fs = require("fs");
const b = JSON.parse(fs.readFileSync(process.argv[1])), n = JSON.parse(fs.readFileSync(process.argv[2]));
const fig = (s) => ({ ping_to_visible: s.map.delay_ms.ping_to_visible, pose_wait: s.pose.rays.wait_ms,
  rays_placed: s.pose.rays.placed, held_by_source: s.pose.rays.held_by_source,
  publications: s.map.publications });
const f = { world: process.argv[3], seconds: Number(process.argv[4]), before: fig(b), now: fig(n) };
f.p99_ratio_now_to_before = f.now.ping_to_visible.p99_ms / f.before.ping_to_visible.p99_ms;
f.p50_ratio_now_to_before = f.now.ping_to_visible.p50_ms / f.before.ping_to_visible.p50_ms;
console.log(JSON.stringify(f, null, 1));' "$dir/before.json" "$dir/now.json" "$world" "$seconds"
