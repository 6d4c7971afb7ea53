#!/bin/sh
# run_fuzzer.sh BINARY CORPUS SECONDS: fuzz for SECONDS starting from the corpus kept in the
# tree (tests/fuzz/corpus/<target>), then merge what the run found back into it, minimised.
#
# - While fuzzing, new inputs go to a scratch folder (./work-<target>/new); the tree's corpus is
#   only read. Any crash, leak, sanitizer report, timeout or out-of-memory fails the test; the
#   reproducer is left in ./work-<target>.
# - Then libFuzzer's -merge=1 adds to CORPUS only those new inputs that reach code the corpus
#   does not (named by their SHA-1), so the corpus grows by what is worth keeping, never by
#   near-duplicates, and the next run starts where this one got to. The hand-written seeds are
#   never removed. Commit the new files (git status shows them); CAVEMAP_FUZZ_MERGE=0 leaves the
#   tree alone, and a read-only tree is left alone with a note.
set -eu
bin=$1 corpus=$2 seconds=$3
name=$(basename "$bin")
work=$(pwd)/work-$name
rm -rf "$work" && mkdir -p "$work/new"
options="-rss_limit_mb=2048 -timeout=10 -max_len=8192"
seeds=
[ -d "$corpus" ] && seeds=$corpus
# shellcheck disable=SC2086 # $options is a list of flags
"$bin" -max_total_time="$seconds" $options -print_final_stats=1 -artifact_prefix="$work/" \
  "$work/new" $seeds

found=$(find "$work/new" -type f | wc -l)
if [ "$found" -eq 0 ]; then
  echo "run_fuzzer: no new inputs"
  exit 0
fi
if [ "${CAVEMAP_FUZZ_MERGE:-1}" = 0 ]; then
  echo "run_fuzzer: $found new inputs left in $work/new (CAVEMAP_FUZZ_MERGE=0)"
  exit 0
fi
mkdir -p "$corpus" 2>/dev/null || true
if [ ! -w "$corpus" ]; then
  echo "run_fuzzer: $corpus is not writable: $found new inputs left in $work/new"
  exit 0
fi
before=$(find "$corpus" -type f | wc -l)
# shellcheck disable=SC2086
if ! "$bin" -merge=1 $options "$corpus" "$work/new" > "$work/merge.log" 2>&1; then
  cat "$work/merge.log"
  echo "run_fuzzer: merging the new inputs into $corpus failed" >&2
  exit 1
fi
after=$(find "$corpus" -type f | wc -l)
echo "run_fuzzer: $found new inputs, $((after - before)) of them kept: $corpus has $after inputs"
