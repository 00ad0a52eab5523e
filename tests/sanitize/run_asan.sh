#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# Builds the unit-test executables with gcc + AddressSanitizer + UndefinedBehaviorSanitizer
# (PNEUTUNE_SANITIZE=ON, RelWithDebInfo with -g1) and runs them through ctest (issue 7).
#   tests/sanitize/run_asan.sh [build-dir]        (default: <repo>/build-asan)
# Environment:
#   ASAN_JOBS      parallel build and ctest jobs (default 2)
#   ASAN_EXCLUDE   extra ctest -E regex of tests to skip (default: none)
#   ASAN_CLI       1 = also build pneutune-identify and pneutune-tune and run the cli.* tests
#                  (default 0: unit tests only, the cli.* tests are skipped)
#   ASAN_TIMEOUT   per-test timeout [s] (default 600)
# Exit status: 0 if every test passed with no sanitizer report, 1 otherwise, 2 on a build error.
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${1:-$repo/build-asan}"
case "$build" in /*) ;; *) build="$PWD/$build" ;; esac
jobs="${ASAN_JOBS:-2}"
timeout="${ASAN_TIMEOUT:-600}"

t0=$(date +%s)
mkdir -p "$build"
# Eigen assumes the GNU C library's malloc is 16-byte aligned except under __SANITIZE_ADDRESS__, where it
# switches to its own offset allocator. The prebuilt libceres uses plain malloc/free, and the
# inline Eigen functions they share are merged at link time, so a matrix allocated by our code
# and freed inside Ceres is a bad-free (it was seen in Covariance::GetCovarianceBlock). Keep Eigen's choice
# the same as in libceres: ASan's malloc is 16-byte aligned too. MPI stays out of this build:
# the unit tests never start MPI (its paths are tested by cli.optimize_mpi in the main build), and
# a sanitizer report from inside the prebuilt OpenMPI would not be ours to fix.
# -g1 (line tables and function names, no variables) instead of -g: the reports keep every frame
# with its file and line, inlined frames included, and the Jet-heavy files compile 39 % faster
# (src/identify/output_error_model.cpp under ASan: 17.1 s -> 10.4 s; a test file 5.1 -> 4.5 s).
CC=gcc CXX=g++ cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPNEUTUNE_SANITIZE=ON \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" \
  -DPNEUTUNE_WERROR=ON -DPNEUTUNE_BUILD_TESTS=ON -DPNEUTUNE_MPI=OFF \
  -DCMAKE_CXX_FLAGS="${CXXFLAGS:-} -DEIGEN_MALLOC_ALREADY_ALIGNED=1" >"$build/configure.log" 2>&1 ||
  { cat "$build/configure.log" >&2; exit 2; }
# The test executables that exist: tests/CMakeLists.txt makes pneutune_<lib>_tests from
# tests/<lib>/*_test.cpp when there is at least one (globbed after configuring, like CMake did).
shopt -s nullglob
targets=()
for lib in model control metrics sim io identify tune dsp; do
  srcs=("$repo"/tests/$lib/*_test.cpp)
  ((${#srcs[@]})) && targets+=("pneutune_${lib}_tests")
done
if ((${#targets[@]} == 0)); then
  echo "run_asan.sh: no unit tests found under $repo/tests" >&2
  exit 2
fi
[[ "${ASAN_CLI:-0}" == 1 ]] && targets+=(pneutune-identify pneutune-tune)
cmake --build "$build" -j"$jobs" --target "${targets[@]}" || exit 2
t1=$(date +%s)
echo "== asan build (${targets[*]}): $((t1 - t0)) s"

# Leaks are findings too; a report stops the test (-fno-sanitize-recover=all already does so
# for UBSan) and prints the stack.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1:check_initialization_order=1:detect_invalid_pointer_pairs=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
exclude='^(cli|build)\.'
[[ "${ASAN_CLI:-0}" == 1 ]] && exclude='^$'
[[ -n "${ASAN_EXCLUDE:-}" ]] && exclude="$exclude|${ASAN_EXCLUDE}"
rc=0
(cd "$build" && ctest -j"$jobs" --timeout "$timeout" --output-on-failure -E "$exclude") || rc=1
t2=$(date +%s)
echo "== asan ctest: $((t2 - t1)) s (build $((t1 - t0)) s, total $((t2 - t0)) s), rc=$rc"
if [[ -f "$build/Testing/Temporary/LastTest.log" ]] &&
  grep -qE "ERROR: (AddressSanitizer|LeakSanitizer)|runtime error:" "$build/Testing/Temporary/LastTest.log"; then
  echo "== sanitizer reports:"
  grep -E "ERROR: (AddressSanitizer|LeakSanitizer)|runtime error:|SUMMARY:" "$build/Testing/Temporary/LastTest.log" |
    sort | uniq -c | head -40
  rc=1
fi
exit $rc
