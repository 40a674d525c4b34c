#!/usr/bin/env bash
# run_fuzzer.sh FUZZER SECONDS WORK_DIR SEED_DIR... — runs one libFuzzer target for SECONDS
# on its seeds. New inputs go to WORK_DIR (created; the seed folders are only read), a crash,
# leak or time-out is written to WORK_DIR.artifacts/ and fails the run. Prints the fuzzer's
# final figures: executions, coverage (cov: edges, ft: features), corpus size.
set -euo pipefail
fuzzer=$1 seconds=$2 work=$3
shift 3
seeds=()
for d in "$@"; do
  [ -d "$d" ] && seeds+=("$d")
done
rm -rf "$work.artifacts"
mkdir -p "$work" "$work.artifacts"
log="$work.log"
status=0
# -timeout: one input taking over 10 s is a hang; -rss_limit_mb: over 2.5 GB is a failure.
"$fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2560 -print_final_stats=1 \
  -artifact_prefix="$work.artifacts/" "$work" "${seeds[@]}" >"$log" 2>&1 || status=$?
name=$(basename "$fuzzer")
execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
cov=$(grep -o 'cov: [0-9]* ft: [0-9]* corp: [0-9]*/[^ ]*' "$log" | tail -1 || true)
echo "$name: ${execs:-?} executions in ${seconds} s, ${cov:-no coverage line}, exit $status"
if [ "$status" -ne 0 ] || ls "$work.artifacts"/* >/dev/null 2>&1; then
  echo "$name: FAILED; the log is $log, inputs in $work.artifacts/" >&2
  tail -40 "$log" >&2
  exit 1
fi
