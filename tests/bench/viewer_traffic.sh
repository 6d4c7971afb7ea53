#!/usr/bin/env bash
# The live viewer's update traffic during a simulated survey (docs/benchmarks.md): `cavemap sim`
# and cavemapd as the demo runs them, a page in headless Chromium that watches for HOLD seconds,
# and, over the same seconds, how much the acquisition log grew (the comparison: the raw data).
#
#   tests/bench/viewer_traffic.sh [WORLD=cave] [SPEED=1] [HOLD=120]
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
world=${1:-cave} speed=${2:-1} hold=${3:-120}
bin=$here/build/bin
dir=$(mktemp -d)
trap 'kill $daemon $sim 2>/dev/null || true; wait 2>/dev/null || true; rm -rf "$dir"' EXIT
"$bin/cavemap" sim --world "$world" --survey short --pty-dir "$dir/pty" --speed "$speed" \
  --config-out "$dir/sim.json" --linger 600 > "$dir/sim.log" 2>&1 &
sim=$!
for _ in $(seq 100); do [ -s "$dir/sim.json" ] && break; sleep 0.1; done
sleep 0.3
api=$((20000 + RANDOM % 20000))
node -e '
const fs = require("fs"); const c = JSON.parse(fs.readFileSync(process.argv[1]));
c.acquisition_log = { directory: process.argv[2] }; c.api = { port: Number(process.argv[3]), http: { port: 0 } };
fs.writeFileSync(process.argv[4], JSON.stringify(c));' "$dir/sim.json" "$dir/logs" "$api" "$dir/cfg.json"
"$bin/cavemapd" --config "$dir/cfg.json" --state-dir "$dir/state" > "$dir/cavemapd.log" 2>&1 &
daemon=$!
status() { "$bin/cavemap" status --json --port "$api" 2>/dev/null || true; }
port=0
for _ in $(seq 200); do
  port=$(status | node -e 'let s="";process.stdin.on("data",d=>s+=d).on("end",()=>{try{const j=JSON.parse(s);console.log(j.viewer.http.port||0)}catch(e){console.log(0)}})')
  [ "$port" != 0 ] && break
  sleep 0.2
done
sleep 20  # a map to look at
status > "$dir/before.json"
node "$here/tests/node/viewer_page.mjs" "http://127.0.0.1:$port/" "$dir/shot.png" 60000 --hold "$hold" > "$dir/page.json"
status > "$dir/after.json"
node -e '
const fs = require("fs");
const r = JSON.parse(fs.readFileSync(process.argv[1], "utf8").trim().split("\n").pop());
const a = JSON.parse(fs.readFileSync(process.argv[2])), b = JSON.parse(fs.readFileSync(process.argv[3]));
const seconds = r.hold.seconds + 1.5 + r.wait_ms / 1000;  // what the two STATUS replies span
const rate = (f) => (f(b) - f(a)) / seconds;
const logRate = rate((s) => s.log.bytes_written);
console.log(JSON.stringify({ world: process.argv[4], speed: Number(process.argv[5]), hold: r.hold,
  server_bytes_per_s: rate((s) => s.viewer.http.bytes_sent),
  map_frame_bytes_per_s: rate((s) => s.viewer.http.map_frame_bytes),
  slices_per_s: rate((s) => s.viewer.http.slices),
  log_bytes_per_s: logRate, ratio_page_to_log: r.hold.bytes_per_s / logRate }));' \
  "$dir/page.json" "$dir/before.json" "$dir/after.json" "$world" "$speed"
