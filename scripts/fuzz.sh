#!/usr/bin/env bash
# Run every cargo-fuzz target of fuzz/ for N executions (default 10⁷) on the
# committed seed corpus and record the figures for docs/reliability.md.
#
#   scripts/fuzz.sh [RUNS] [TARGET...]
#
# SBW_FUZZ_MAX_SECONDS=N stops each target after N seconds (libFuzzer's
# -max_total_time): the figures then record the runs done, and the report
# marks the target "stopped early".
#
# Needs the nightly toolchain and cargo-fuzz (`cargo install cargo-fuzz`).
# New inputs libFuzzer finds go to target/fuzz-corpus/<target> (the
# committed seeds in fuzz/corpus/ stay as they are); a crash leaves its
# input in fuzz/artifacts/<target>/ and makes the script fail: turn it into
# a regression test before fixing it.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
runs=${1:-10000000}
shift || true
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  mapfile -t targets < <(cd fuzz && cargo +nightly fuzz list)
fi
out=target/reliability
mkdir -p "$out"
status=0
for t in "${targets[@]}"; do
  work=target/fuzz-corpus/$t
  mkdir -p "$work" "fuzz/corpus/$t"
  log="$out/fuzz-$t.log"
  echo "==> fuzz $t ($runs runs)"
  start=$(date +%s.%N)
  set +e
  (cd fuzz && cargo +nightly fuzz run "$t" "../$work" "corpus/$t" -- -runs="$runs" -print_final_stats=1 \
    ${SBW_FUZZ_MAX_SECONDS:+-max_total_time="$SBW_FUZZ_MAX_SECONDS"}) > "$log" 2>&1
  rc=$?
  set -e
  end=$(date +%s.%N)
  done_line=$(grep -E '^Done [0-9]+ runs in [0-9]+ second' "$log" | tail -1 || true)
  # libFuzzer's final stats (-print_final_stats): also written when a run
  # is interrupted or crashes, which prints no Done line.
  executed=$(grep -E '^stat::number_of_executed_units:' "$log" | tail -1 | awk '{print $2}' || true)
  eps=$(grep -E '^stat::average_exec_per_sec:' "$log" | tail -1 | awk '{print $2}' || true)
  secs=$(echo "$end - $start" | bc)
  cov=$(grep -E '^#[0-9]+.*cov: [0-9]+' "$log" | tail -1 | sed -E 's/.*cov: ([0-9]+).*/\1/' || true)
  corpus=$(ls "$work" | wc -l)
  echo "    rc $rc; ${done_line:-no Done line}; ${executed:-?} runs; ${eps:-?} exec/s; coverage ${cov:-?}; corpus $corpus"
  # One figure file per target, so targets can be run with different counts.
  printf '{"target": "%s", "runs_requested": %s, "runs": %s, "wall_seconds": %s, "exec_per_sec": %s, "exit_code": %s, "coverage": %s, "corpus": %s}\n' \
    "$t" "$runs" "${executed:-0}" "$secs" "${eps:-null}" "$rc" "${cov:-null}" "$corpus" > "$out/fuzz-$t.json"
  [ $rc -eq 0 ] || status=1
done
echo "figures: $out/fuzz-<target>.json"
exit $status
