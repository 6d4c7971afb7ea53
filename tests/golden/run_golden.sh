#!/bin/sh
# run_golden.sh CAVEMAP DRIVER CASE.raw: decode a recorded capture with `cavemap decode` and
# compare the JSON lines with CASE.expected.jsonl. CASE.options.json, if present, is passed as
# --options. With CAVEMAP_REGEN_GOLDEN=1 the expected file is rewritten instead: review and
# explain every changed line in the commit (gpsd's regress-driver -b policy).
set -eu
cavemap=$1 driver=$2 raw=$3
base=${raw%.raw}
expected=$base.expected.jsonl
opts=
[ -f "$base.options.json" ] && opts=$(cat "$base.options.json")
actual=$(mktemp)
trap 'rm -f "$actual"' EXIT
if [ -n "$opts" ]; then
  "$cavemap" decode --driver "$driver" --options "$opts" "$raw" > "$actual"
else
  "$cavemap" decode --driver "$driver" "$raw" > "$actual"
fi
if [ "${CAVEMAP_REGEN_GOLDEN:-0}" = 1 ]; then
  cp "$actual" "$expected"
  echo "regenerated $expected"
  exit 0
fi
if [ ! -f "$expected" ]; then
  echo "missing $expected (run with CAVEMAP_REGEN_GOLDEN=1 to create it, then review it)" >&2
  exit 1
fi
diff -u "$expected" "$actual"
