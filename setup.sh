#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# pneutune set-up: installs what is missing (Debian packages), configures, builds, and then
#   ./setup.sh main [OUT]   runs the main job (identify → tune → export on data/logs/) into OUT
#   ./setup.sh test         builds and runs every test (what CI runs)
#   ./setup.sh logs         regenerates the synthetic logs in data/logs/
set -euo pipefail
cd "$(dirname "$0")"
mode=${1:-test}
build=${PNEUTUNE_BUILD_DIR:-build}
jobs=$(nproc 2>/dev/null || echo 2)

deps=(cmake g++ make libeigen3-dev libceres-dev libnlopt-cxx-dev libcli11-dev nlohmann-json3-dev
      libgtest-dev libbenchmark-dev gnuplot-nox libopenmpi-dev openmpi-bin)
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
targets=()
[ "$mode" != test ] && targets=(--target pneutune-identify pneutune-tune)
cmake --build "$build" -j "$jobs" "${targets[@]}"

case "$mode" in
  test)
    ctest --test-dir "$build" --output-on-failure -j "$jobs" --timeout 900
    ;;
  main)
    out=${2:-out}
    mkdir -p "$out"
    id="$build/pneutune-identify"; tu="$build/pneutune-tune"
    logs=(data/logs/lab-step-*.csv)
    log_args=(); for l in "${logs[@]}"; do log_args+=(--log "$l"); done
    t0=$(date +%s)
    echo "== 1/5 identify: fit friction + valve to ${#logs[@]} logs (from the Table 2 values)"
    "$id" fit --plant data/plants/paper-table2.json "${log_args[@]}" --out "$out/plant-fitted.json" \
      --report "$out/fit-report.txt" --plot "$out/fit-plots" --quiet
    echo "== 2/5 tune: PPC-SMC robustly over the fit's uncertainty (the fitted plant and 3 plants drawn from"
    echo "   its covariance, 16 scenarios) under --require settle=0.4,band=50um, PI-D and PDD2 on the"
    echo "   fitted plant (NLopt, seed 1)"
    # Robust: --robust fit:1x3 samples the fitted parameters' standard errors and correlation (the
    # fit section), so the gains must hold on plants the logs cannot tell from the fitted one. Four
    # times the scenarios of a nominal tuning, in 800 instead of 1200 evaluations, for time.
    # Under stated requirements (--require): the PPC-SMC funnel is set from them, so the exported
    # p(t) bounds the error inside the ±50 µm band from 0.4 s after each step on; compare judges
    # every controller against the same requirements on the fitted plant, its 20 draws and the lab.
    req="settle=0.4,band=50um"
    "$tu" optimize --plant "$out/plant-fitted.json" --controller ppc-smc --init data/gains/default-ppc-smc.json \
      --robust fit:1x3 --require "$req" --global-evals 600 --local-evals 200 --seed 1 \
      --out "$out/gains-ppc-smc.json" --progress-interval 5
    for c in pi-d pdd2; do
      "$tu" optimize --plant "$out/plant-fitted.json" --controller "$c" --init "data/gains/start-$c.json" \
        --budget fast --seed 1 --out "$out/gains-$c.json" --progress-interval 5
    done
    echo "== 3/5 compare on the fitted plant (the model the gains were tuned on)"
    "$tu" compare --plant "$out/plant-fitted.json" --gains "$out/gains-ppc-smc.json" --gains "$out/gains-pi-d.json" \
      --gains "$out/gains-pdd2.json" --label "PPC-SMC (robust)" --label PI-D --label PDD2 --out-dir "$out" --name compare-fitted \
      --title "Tuned on the fitted plant, run on the fitted plant" --plants fit:1x20 --require "$req" --quiet
    echo "== 4/5 compare on the true lab stage (gains and model copy from the fit; what the hardware would see)"
    "$tu" compare --plant data/plants/lab-stage-true.json --model "$out/plant-fitted.json" \
      --gains "$out/gains-ppc-smc.json" --gains "$out/gains-pi-d.json" --gains "$out/gains-pdd2.json" \
      --label "PPC-SMC (robust)" --label PI-D --label PDD2 --out-dir "$out" --name compare-lab \
      --title "Tuned on the fitted plant, run on the true lab stage" --require "$req" --quiet
    "$tu" simulate --plant data/plants/lab-stage-true.json --model data/plants/paper-table2.json \
      --gains data/gains/default-ppc-smc.json --out "$out/before-identification.csv" \
      --metrics "$out/before-identification-metrics.json" --quiet || true
    echo "== 5/5 export the tuned PPC-SMC gains and the model copy's constants (the fitted plant) for the DSP"
    "$tu" export --gains "$out/gains-ppc-smc.json" --plant "$out/plant-fitted.json" --header "$out/gains.h" --c-source "$out/dsp"
    echo
    echo "== summary ($(( $(date +%s) - t0 )) s)"
    grep -E "^fit:|worst fit" "$out/fit-report.txt" | head -2 || true
    echo "identified vs the lab stage's true values:"
    "$id" diff --plant "$out/plant-fitted.json" --reference data/plants/lab-stage-true.json
    echo
    cat "$out/compare-lab.md"
    echo
    cat "$out/compare-fitted_robust.md"
    echo
    echo "the exported PPC-SMC funnel (out/gains.h): error within ±sigma·p(t) of the reference:"
    grep -E "define PNEUTUNE_(P0|P_INF|LAMBDA|SIGMA_L|SIGMA_R) " "$out/gains.h" || true
    echo
    echo "before identification (default gains, Table 2 model copy) on the lab stage:"
    grep -E '"(settled|settling_time_s|steady_state_error_m|mae_m|itae_m_s2|max_abs_u_V)"' \
      "$out/before-identification-metrics.json" | tr -d ' ,' | tr '\n' ' '; echo
    echo
    echo "files in $out/: plant-fitted.json, fit-report.txt, fit-plots/, gains-{ppc-smc,pi-d,pdd2}.json, gains.h,"
    echo "  compare-fitted.{md,csv,png}, compare-fitted_robust.{md,csv}, compare-lab.{md,csv,png}"
    ;;
  logs)
    cmake -DTUNE="$build/pneutune-tune" -DSRC=. -DOUT=data/logs -P data/logs/regenerate.cmake
    ls -l data/logs/*.csv
    ;;
  *)
    echo "usage: ./setup.sh [test | main [OUT] | logs]" >&2; exit 2 ;;
esac
