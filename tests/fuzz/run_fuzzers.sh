#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Builds the libFuzzer harnesses with clang and runs each for a bounded time (issue 7).
#   tests/fuzz/run_fuzzers.sh [build-dir]        (default: <repo>/build-fuzz)
# Environment:
#   FUZZ_SECONDS   time per fuzzer [s] (default 60)
#   FUZZ_JOBS      parallel build jobs (default 2)
#   FUZZERS        space-separated subset to run (default: every fuzz_* target that was built)
# Seeds (tests/fuzz/seeds/<fuzzer>/, tests/data/bad/, tests/data/*.csv, data/plants/*.json,
# data/gains/*.json) are copied to <build-dir>/fuzz-corpus/<fuzzer>/, which the run then grows
# and later runs reuse; the source tree is never written.
# Findings are saved in <build-dir>/fuzz-artifacts/<fuzzer>/; reproduce one with
#   <build-dir>/tests/fuzz/<fuzzer> <artifact>
# Once fixed, copy the artifact to tests/fuzz/regressions/<fuzzer>/: every run replays those first.
# Exit status: 0 if no fuzzer found anything, 1 on any finding, 2 on a build/usage error.
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${1:-$repo/build-fuzz}"
case "$build" in /*) ;; *) build="$PWD/$build" ;; esac
seconds="${FUZZ_SECONDS:-60}"
jobs="${FUZZ_JOBS:-2}"
if ! [[ "$seconds" =~ ^[0-9]+$ && "$seconds" -gt 0 ]]; then
  echo "run_fuzzers.sh: FUZZ_SECONDS must be a positive integer, got '$seconds'" >&2
  exit 2
fi

cc="$(command -v clang || command -v clang-14 || true)"
cxx="$(command -v clang++ || command -v clang++-14 || true)"
if [[ -z "$cc" || -z "$cxx" ]]; then
  echo "run_fuzzers.sh: clang/clang++ not found (libFuzzer needs clang)" >&2
  exit 2
fi

t0=$(date +%s)
mkdir -p "$build"
cmake -S "$repo" -B "$build" -DCMAKE_C_COMPILER="$cc" -DCMAKE_CXX_COMPILER="$cxx" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPNEUTUNE_BUILD_TESTS=ON -DPNEUTUNE_FUZZ=ON -DPNEUTUNE_WERROR=ON \
  >"$build/configure.log" 2>&1 || { cat "$build/configure.log" >&2; exit 2; }
cmake --build "$build" -j"$jobs" --target pneutune_fuzzers || exit 2
t1=$(date +%s)
echo "== fuzz build: $((t1 - t0)) s"

if [[ -z "${FUZZERS:-}" ]]; then
  FUZZERS=""
  for f in fuzz_log_csv fuzz_plant_json fuzz_gains_json; do
    [[ -x "$build/tests/fuzz/$f" ]] && FUZZERS="$FUZZERS $f"
  done
fi

shopt -s nullglob
seeds_for() {
  echo "$repo"/tests/fuzz/seeds/"$1"/*
  case "$1" in
    fuzz_log_csv) echo "$repo"/tests/data/bad/*.csv "$repo"/tests/data/*.csv ;;
    fuzz_plant_json) echo "$repo"/tests/data/bad/plant-*.json "$repo"/data/plants/*.json ;;
    fuzz_gains_json) echo "$repo"/tests/data/bad/gains-*.json "$repo"/data/gains/*.json ;;
  esac
}
dict_for() {
  case "$1" in
    fuzz_log_csv) echo "$repo/tests/fuzz/dict/csv.dict" ;;
    *) echo "$repo/tests/fuzz/dict/json.dict" ;;
  esac
}

status=0
summary=""
for f in $FUZZERS; do
  corpus="$build/fuzz-corpus/$f"
  artifacts="$build/fuzz-artifacts/$f"
  mkdir -p "$corpus" "$artifacts"
  # Inputs of past findings (tests/fuzz/regressions/<fuzzer>/) must pass before fuzzing starts.
  regressions=("$repo"/tests/fuzz/regressions/$f/*)
  if ((${#regressions[@]})); then
    if ! "$build/tests/fuzz/$f" "${regressions[@]}" >"$build/fuzz-$f-regressions.log" 2>&1; then
      status=1
      echo "$f: an input of a known finding fails (tests/fuzz/regressions/$f), see $build/fuzz-$f-regressions.log"
      grep -m5 -E "FUZZ FINDING|ERROR: (AddressSanitizer|LeakSanitizer)|runtime error|SUMMARY" \
        "$build/fuzz-$f-regressions.log" >&2 || true
    else
      # Only once they pass: a failing one in the corpus would stop the fuzzer at start-up.
      for r in "${regressions[@]}"; do cp -f "$r" "$corpus/regression-$(basename "$r")"; done
    fi
  fi
  for s in $(seeds_for "$f"); do cp -f "$s" "$corpus/seed-$(basename "$s")"; done
  log="$build/fuzz-$f.log"
  echo "== $f: ${seconds} s, corpus $corpus ($(ls "$corpus" | wc -l) inputs)"
  rc=0
  # -timeout: one input taking > 10 s (64 KiB at most) is a hang, i.e. a finding.
  "$build/tests/fuzz/$f" -max_total_time="$seconds" -rss_limit_mb=2048 -max_len=65536 -timeout=10 \
    -dict="$(dict_for "$f")" -print_final_stats=1 -artifact_prefix="$artifacts/" "$corpus" \
    >"$log" 2>&1 || rc=$?
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  n_corpus=$(ls "$corpus" | wc -l)
  line="$f: rc=$rc executions=${execs:-?} exec/s=${rate:-?} corpus=$n_corpus"
  if [[ $rc -ne 0 ]]; then
    status=1
    line="$line FINDING (see $log, artifacts in $artifacts)"
    grep -m5 -E "FUZZ FINDING|ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error|SUMMARY" "$log" >&2 || true
  fi
  echo "$line"
  summary="$summary$line"$'\n'
done
t2=$(date +%s)
echo "== summary (fuzz runs: $((t2 - t1)) s)"
printf '%s' "$summary"
exit $status
