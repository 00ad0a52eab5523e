#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# One run of the identification peer comparison: pneutune's BM_FitFiveFromPlus30/1 (one thread)
# writes its three logs and fits them, then the scipy/numba peer (fit_five_peer.py) fits the same
# logs; prints both fit times, both worst relative errors and the ratio peer/pneutune.
#
# Usage: tests/bench/peer/run_fit_five_peer.sh [peer options, e.g. --start window]
# Environment: PNEUTUNE_BENCH (default build/tests/pneutune_bench), PYTHON (default
# /usr/bin/python3, which has Debian's python3-scipy and python3-numba), NICE (default 19).
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
bench=${PNEUTUNE_BENCH:-$here/../../../build/tests/pneutune_bench}
if [[ -z ${PYTHON:-} ]]; then
  if [[ -x /usr/bin/python3 ]]; then PYTHON=/usr/bin/python3; else PYTHON=python3; fi
fi
niced=(nice -n "${NICE:-19}")
[[ -x $bench ]] || { echo "no benchmark binary at $bench (build the pneutune_bench target)" >&2; exit 2; }

dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT

PNEUTUNE_PEER_LOGS_DIR=$dir "${niced[@]}" "$bench" --benchmark_filter='^BM_FitFiveFromPlus30/1/' \
  --benchmark_format=json >"$dir/pneutune.json"
for i in 0 1 2; do
  [[ -s $dir/fit_five_$i.csv ]] || { echo "the benchmark wrote no $dir/fit_five_$i.csv" >&2; exit 1; }
done
"${niced[@]}" "$PYTHON" "$here/fit_five_peer.py" "$dir" "$@" >"$dir/peer.json"

"$PYTHON" - "$dir/pneutune.json" "$dir/peer.json" <<'PY'
import json, sys
runs = [b for b in json.load(open(sys.argv[1]))["benchmarks"] if b["name"].startswith("BM_FitFiveFromPlus30/1/")]
if len(runs) != 1 or runs[0].get("error_occurred"):
    sys.exit("BM_FitFiveFromPlus30/1 did not run: " + json.dumps(runs))
b = runs[0]
peer = json.loads(open(sys.argv[2]).read().strip().splitlines()[-1])
ratio = peer["peer_seconds"] / b["fit_seconds"]
print(f"pneutune  fit_seconds {b['fit_seconds']:.3f} s   worst_rel_err {100 * b['worst_rel_err']:.4f} %   "
      f"ceres_iterations {int(b['ceres_iterations'])}")
errs = "  ".join(f"{k} {100 * v:+.4f} %" for k, v in peer["rel_err"].items())
print(f"peer      fit_seconds {peer['peer_seconds']:.3f} s   worst_rel_err {100 * peer['worst_rel_err']:.4f} %   "
      f"nfev {peer['nfev']} (+ {peer['njev']} finite-difference Jacobians), y0 {peer['start']}")
print(f"          {errs}   (Fs {100 * peer['Fs_rel_err']:+.4f} %)")
print(f"ratio     peer/pneutune {ratio:.2f}x")
print(json.dumps({"pneutune_fit_seconds": b["fit_seconds"], "pneutune_worst_rel_err": b["worst_rel_err"],
                  "pneutune_ceres_iterations": b["ceres_iterations"], "peer": peer, "ratio_peer_over_pneutune": ratio}))
PY
