#!/usr/bin/env bash
# pneutune set-up: installs what is missing (Debian packages), configures, builds, and then
#   ./setup.sh main [OUT]   runs the main job (identify → tune → export on data/logs/) into OUT
#   ./setup.sh test         builds and runs every test (what CI runs)
set -euo pipefail
cd "$(dirname "$0")"
mode=${1:-test}
build=${PNEUTUNE_BUILD_DIR:-build}
jobs=$(nproc 2>/dev/null || echo 2)

deps=(cmake g++ make libeigen3-dev libceres-dev libnlopt-cxx-dev libcli11-dev nlohmann-json3-dev
      libgtest-dev libbenchmark-dev gnuplot-nox)
missing=()
for d in "${deps[@]}"; do
  dpkg-query -W -f='${Status}' "$d" 2>/dev/null | grep -q "install ok installed" || missing+=("$d")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}" >/dev/null
fi

werror=OFF; [ "${CI:-}" = "true" ] && werror=ON
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DPNEUTUNE_WERROR=$werror >/dev/null
cmake --build "$build" -j "$jobs"

case "$mode" in
  test)
    ctest --test-dir "$build" --output-on-failure -j "$jobs" --timeout 900
    ;;
  main)
    out=${2:-out}
    "$build"/pneutune-identify replay --plant data/plants/paper-table2.json --input data/logs/lab-step-p5mm.csv \
      --out "$out/replay.csv"
    ;;
  *)
    echo "usage: ./setup.sh [test|main [OUT]]" >&2; exit 2 ;;
esac
