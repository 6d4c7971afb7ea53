#!/bin/sh
# run_fuzzer.sh BINARY CORPUS SECONDS: fuzz for SECONDS, starting from a scratch copy of the
# committed seed corpus (so the corpus in git changes only on purpose). Any crash, leak,
# sanitizer report, timeout or out-of-memory fails the test; the reproducer is left in ./work.
set -eu
bin=$1 corpus=$2 seconds=$3
name=$(basename "$bin")
work=$(pwd)/work-$name
rm -rf "$work" && mkdir -p "$work"
[ -d "$corpus" ] && cp -r "$corpus"/. "$work"/
exec "$bin" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -max_len=8192 \
  -print_final_stats=1 -artifact_prefix="$work/" "$work"
