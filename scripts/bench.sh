#!/usr/bin/env bash
# Runs every benchmark program in bench/ and prints its figures with their baselines.
set -euo pipefail
build=${1:-build}
status=0
for b in "$build"/bin/*_bench; do
  [ -x "$b" ] || continue
  echo "=== $(basename "$b")"
  "$b" || status=1
done
exit $status
