#!/usr/bin/env bash
# fuzz.sh BUILD_DIR SECONDS — runs every libFuzzer target in BUILD_DIR/bin (built by
# `make fuzz`) for SECONDS each, on its seeds (fuzz/corpus/NAME), its kept crashes
# (fuzz/regressions/NAME) and, for the .dat reader, the real SR4000 frames in
# ../shared/data/sr4000 when they are there (read, never copied). The corpus each run grows
# is kept in BUILD_DIR/fuzz-corpus/NAME for the next run. Exits 1 when any target crashed,
# leaked, ran out of memory or timed out; the input is in BUILD_DIR/fuzz-corpus/NAME.artifacts/
# and belongs in fuzz/regressions/NAME once fixed.
set -euo pipefail
build=$1 seconds=$2
root=$(cd "$(dirname "$0")/.." && pwd)
shared=${TOFARM_SHARED_DIR:-$root/../shared}
failed=0
for fuzzer in "$build"/bin/*_fuzzer; do
  name=$(basename "$fuzzer" _fuzzer)
  seeds=("$root/fuzz/corpus/$name" "$root/fuzz/regressions/$name")
  if [ "$name" = sr4000_dat ]; then
    for d in "$shared"/data/sr4000/Y*; do
      [ -d "$d" ] && seeds+=("$d")
    done
  fi
  bash "$root/scripts/run_fuzzer.sh" "$fuzzer" "$seconds" "$build/fuzz-corpus/$name" "${seeds[@]}" ||
    failed=1
done
exit $failed
