#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# The closed loop on another standard library: builds the closed-loop parts of the core library
# (models, controllers, experiment, metrics, the plant and gains readers, the CSV writer) and
# tests/libcxx/simulate_as_log.cpp with clang++ and LLVM's libc++, regenerates the shipped logs
# with it through data/logs/regenerate.cmake and checks them bit for bit against data/logs/ (the
# same check as the ctest cli.data_logs_reproducible, which uses libstdc++). The noise stream
# (include/pneutune/sim/gaussian_noise.h) is what makes this hold.
#   tests/libcxx/run_libcxx.sh [build-dir]        (default: <repo>/build-libcxx)
# Only these parts: Debian's Ceres and NLopt are built against libstdc++, and the log and
# experiment readers use std::from_chars for doubles, which libc++ 14 lacks.
#
# Debian's libc++-14-dev depends on libunwind-14-dev, which conflicts with libunwind-dev, which
# glog (and so Ceres's CMake package) needs: installing it would break the main build. So the two
# -dev packages (headers) are fetched with `apt-get download` and unpacked into the build folder;
# only the runtime libraries (libc++1-14, libc++abi1-14, libunwind-14, no conflicts) are installed.
# Exit status: 0 reproduced, 1 a log differs, 2 a setup or build error.
set -euo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${1:-$repo/build-libcxx}"
case "$build" in /*) ;; *) build="$PWD/$build" ;; esac
t0=$(date +%s)
mkdir -p "$build"

command -v clang++ >/dev/null || { echo "run_libcxx.sh: clang++ not found" >&2; exit 2; }
missing=()
for pkg in libc++1-14 libc++abi1-14 libunwind-14; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if ((${#missing[@]})); then
  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}"; } >"$build/apt.log" 2>&1 ||
    { cat "$build/apt.log" >&2; exit 2; }
fi
root="$build/libcxx-root"
v1="$root/usr/lib/llvm-14/include/c++/v1"
if [[ ! -f "$v1/vector" || ! -f "$v1/cxxabi.h" ]]; then
  rm -rf "$root" "$build/debs" && mkdir -p "$root" "$build/debs"
  # (a fresh machine may have no package lists yet: update once and retry)
  (cd "$build/debs" && apt-get download libc++-14-dev libc++abi-14-dev) >"$build/download.log" 2>&1 ||
    { apt-get update -qq && (cd "$build/debs" && apt-get download libc++-14-dev libc++abi-14-dev); } \
      >>"$build/download.log" 2>&1 || { cat "$build/download.log" >&2; exit 2; }
  for deb in "$build"/debs/*.deb; do dpkg -x "$deb" "$root"; done
fi

cxx=(clang++ -std=c++20 -O2 -DNDEBUG -Wall -Wextra -Wpedantic -Wshadow -Werror -nostdinc++ -isystem "$v1"
     -I"$repo/include" -isystem /usr/include/eigen3)
srcs=(closed_loop experiment metrics gains gains_json params_json plant_validity json_fields csv_writer atomic_file)
objs=()
pids=()
for s in "${srcs[@]}" simulate_as_log; do
  # found by name, wherever under src/ the part that holds it lives
  src="$(find "$repo/src" -name "$s.cpp" | head -n 1)"
  [[ "$s" == simulate_as_log ]] && src="$repo/tests/libcxx/$s.cpp"
  [[ -f "$src" ]] || { echo "run_libcxx.sh: $s.cpp not found under $repo/src" >&2; exit 2; }
  "${cxx[@]}" -c "$src" -o "$build/$s.o" &
  pids+=($!)
  objs+=("$build/$s.o")
  # two compiles at a time
  if ((${#pids[@]} >= 2)); then wait "${pids[0]}" || exit 2; pids=("${pids[@]:1}"); fi
done
for p in "${pids[@]}"; do wait "$p" || exit 2; done
# libc++ and libc++abi by their runtime sonames (the unversioned .so of the -dev package is a
# linker script that also pulls -lunwind, which would resolve to the other libunwind).
clang++ -nostdlib++ "${objs[@]}" -o "$build/simulate_as_log" -l:libc++.so.1 -l:libc++abi.so.1 -lm -pthread ||
  exit 2
# (ldd's output is kept first: with pipefail, `ldd | grep -q` fails when grep stops reading early.)
libs="$(ldd "$build/simulate_as_log")"
if ! grep -q "libc++.so.1" <<<"$libs" || grep -q "libstdc++" <<<"$libs"; then
  echo "run_libcxx.sh: simulate_as_log is not linked against libc++ alone:" >&2
  ldd "$build/simulate_as_log" >&2
  exit 2
fi
t1=$(date +%s)
echo "== libc++ build (clang++ -stdlib=libc++, ${#objs[@]} objects): $((t1 - t0)) s"

rc=0
cmake -DTUNE="$build/simulate_as_log" -DSRC="$repo" -DWORK="$build/logs" \
  -P "$repo/tests/cli/data_logs_reproducible.cmake" || rc=1
echo "== libc++ logs: $(($(date +%s) - t1)) s, rc=$rc"
exit $rc
