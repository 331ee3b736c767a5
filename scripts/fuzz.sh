#!/usr/bin/env bash
# Runs each cargo-fuzz target for MINUTES minutes (default 10), one after the other, at low
# priority, and prints the executions and crashes of each.
#
#   scripts/fuzz.sh 10
#
# Needs the nightly toolchain and cargo-fuzz (`cargo install cargo-fuzz --locked`). The
# committed seeds are in fuzz/corpus/<target>/; new corpus entries found while fuzzing go to
# fuzz/target/corpus/<target>/ (not committed), crashes to fuzz/artifacts/<target>/.
set -euo pipefail
minutes="${1:-10}"
seconds=$((minutes * 60))
cd "$(dirname "$0")/../fuzz"
status=0
for target in model_loader derive_emit; do
    work="target/corpus/$target"
    mkdir -p "$work" "artifacts/$target"
    log="target/fuzz-$target.log"
    echo "== $target: $minutes min (log: fuzz/$log)"
    if nice -n 19 cargo +nightly fuzz run "$target" "$work" "corpus/$target" -- \
        -max_total_time="$seconds" -max_len=4096 -timeout=30 -rss_limit_mb=2048 \
        -print_final_stats=1 >"$log" 2>&1; then
        result="no crash"
    else
        result="CRASH (see fuzz/artifacts/$target/)"
        status=1
    fi
    execs=$(grep -E '^stat::number_of_executed_units' "$log" | awk '{print $2}' | tail -1)
    echo "$target: ${execs:-?} executions, $result"
done
exit $status
