#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""A plain Python peer for BM_FitFiveFromPlus30 (tests/bench/fit_bench.cpp).

Fits sigma2, Fc, Fs (carried as dF = Fs - Fc), T_air and K_air from +30 % on the three closed-loop
logs the benchmark writes (fit_five_{0,1,2}.csv, columns t,u,y), the rest of the plant at Table 2.
Written from the model description (README.md, "The model", eq. 13), not from pneutune's code:

  (m + T) v' = 4 S_d p - k y - F_r,     F_r = sigma0 z + sigma1 z' + sigma2 v
  T_air p'   = K_air u_eff - p,          u_eff = clip(u, u_min, u_max) + u_bias
  z' = v - sigma0 |v| z / g(v, h),       g = Fc + ((1 - h) Fs - Fc) exp(-(|v|/vs)^n)
  h' = (h_ss - h) / tau_h,               h_ss = K_f min(|v|, vb)^(2/3), K_f = (1 - Fc/Fs) vb^(-2/3)
  tau_h = tau_h0 at rest (|v| < v_zero), else tau_hp if h <= h_ss, else tau_hn
  |v| = sqrt(v^2 + eps^2), eps = 1e-3 v_zero

integrated by classic fixed-step RK4, one step per log sample (0.1 ms) with u_k held over
[t_k, t_k+1); the simulated y at sample k depends on u_0 ... u_(k-1). Single shooting: each log is
simulated from rest (v = z = h = 0, valve cold p = 0) at y0, and the residual is y_sim - y_meas.
y0 (--start): "fit" (default) fits each log's y0 with the five parameters, as pneutune fits its
logs' start positions (started from the mean of the first 5 ms); "window" holds y0 at that mean;
"first" holds it at the first sample. A held y0 is off by the noise averaged over those samples
(0.1 to 2 um), a constant error in every residual that biases the fit (dF by 1 to 2 % here).
scipy.optimize.least_squares: default trf, 2-point finite-difference Jacobian, x_scale = the start
values (1 um for y0), default tolerances.

Prints one JSON line: wall time of the fit (numba compiled beforehand), nfev, njev, the relative
error of sigma2, Fc, dF, T_air, K_air against Table 2 and the worst of them.
"""

import argparse
import json
import math
import os
import sys
import time

import numpy as np
from numba import njit
from scipy.optimize import least_squares

# Table 2 (pneutune's data/plants/paper-table2.json), SI units.
M, S_D, K_SPRING = 15.0, 198e-6, 0.01
T_AIR, K_AIR, U_BIAS, U_MIN, U_MAX = 0.08, 4.2e4, 0.0, -5.0, 5.0
SIGMA0, SIGMA1, SIGMA2, FC, FS = 1.5e4, 0.01, 174.0, 0.4, 0.41
VS, N_EXP, VB, T_INERTIA = 0.01, 0.5, 0.005, 0.0
TAU_HP, TAU_HN, TAU_H0, V_ZERO = 0.01, 0.2, 20.0, 1e-6
EPS2 = (1e-3 * V_ZERO) ** 2
INERTIA = M + T_INERTIA

NAMES = ("sigma2", "Fc", "dF", "T_air", "K_air")
TRUTH = np.array([SIGMA2, FC, FS - FC, T_AIR, K_AIR])
START_WINDOW = 5e-3  # s: the rest position is the mean of y over the first 5 ms


@njit(cache=False)
def rhs(y, v, p, z, h, u_eff, sigma2, fc, fs, t_air, k_air):
    """Right-hand side of eq. (13) at state (y, v, p, z, h) with the valve input u_eff held."""
    av = math.sqrt(v * v + EPS2)
    g = fc + ((1.0 - h) * fs - fc) * math.exp(-((av / VS) ** N_EXP))
    zd = v - SIGMA0 * av * z / g
    f_r = SIGMA0 * z + SIGMA1 * zd + sigma2 * v
    vd = (4.0 * S_D * p - K_SPRING * y - f_r) / INERTIA
    pd = (k_air * u_eff - p) / t_air
    h_ss = (1.0 - fc / fs) * (min(av, VB) / VB) ** (2.0 / 3.0)
    if abs(v) < V_ZERO:
        tau = TAU_H0
    elif h <= h_ss:
        tau = TAU_HP
    else:
        tau = TAU_HN
    hd = (h_ss - h) / tau
    return v, vd, pd, zd, hd


@njit(cache=False)
def simulate(t, u, y0, theta, out):
    """RK4 over the log from rest at y0; out[k] = simulated y(t_k). theta = sigma2, Fc, dF, T_air, K_air."""
    sigma2, fc, fs, t_air, k_air = theta[0], theta[1], theta[1] + theta[2], theta[3], theta[4]
    y, v, p, z, h = y0, 0.0, 0.0, 0.0, 0.0
    n = t.shape[0]
    for k in range(n):
        out[k] = y
        if k + 1 == n:
            break
        dt = t[k + 1] - t[k]
        ue = min(max(u[k], U_MIN), U_MAX) + U_BIAS
        a1, b1, c1, d1, e1 = rhs(y, v, p, z, h, ue, sigma2, fc, fs, t_air, k_air)
        a2, b2, c2, d2, e2 = rhs(y + 0.5 * dt * a1, v + 0.5 * dt * b1, p + 0.5 * dt * c1, z + 0.5 * dt * d1,
                                 h + 0.5 * dt * e1, ue, sigma2, fc, fs, t_air, k_air)
        a3, b3, c3, d3, e3 = rhs(y + 0.5 * dt * a2, v + 0.5 * dt * b2, p + 0.5 * dt * c2, z + 0.5 * dt * d2,
                                 h + 0.5 * dt * e2, ue, sigma2, fc, fs, t_air, k_air)
        a4, b4, c4, d4, e4 = rhs(y + dt * a3, v + dt * b3, p + dt * c3, z + dt * d3, h + dt * e3, ue, sigma2, fc,
                                 fs, t_air, k_air)
        s = dt / 6.0
        y += s * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        v += s * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
        p += s * (c1 + 2.0 * c2 + 2.0 * c3 + c4)
        z += s * (d1 + 2.0 * d2 + 2.0 * d3 + d4)
        h += s * (e1 + 2.0 * e2 + 2.0 * e3 + e4)


def load(path):
    d = np.loadtxt(path, delimiter=",", skiprows=1)
    t, u, y = (np.ascontiguousarray(d[:, i]) for i in range(3))
    y0 = float(np.mean(y[t - t[0] <= START_WINDOW]))
    return t, u, y, y0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("logs_dir", help="directory with fit_five_{0,1,2}.csv")
    ap.add_argument("--start", choices=("fit", "window", "first"), default="fit",
                    help="y0 of each log: fitted (default), mean of the first 5 ms, or the first sample")
    args = ap.parse_args()
    logs = [load(os.path.join(args.logs_dir, f"fit_five_{i}.csv")) for i in range(3)]
    total = sum(len(l[0]) for l in logs)
    buf = np.empty(total)
    meas = np.concatenate([l[2] for l in logs])
    y0_window = np.array([l[3] for l in logs])
    y0_first = np.array([l[2][0] for l in logs])

    def simulate_all(theta, y0s):
        off = 0
        for (t, u, _, _), y0 in zip(logs, y0s):
            simulate(t, u, y0, theta, buf[off:off + len(t)])
            off += len(t)
        r = buf - meas
        if not np.all(np.isfinite(r)):
            r = np.full(total, 1.0)  # a diverged simulation: 1 m per sample
        return r

    x0 = TRUTH * 1.3  # sigma2, Fc, Fs, T_air, K_air all +30 %: dF = 1.3 (Fs - Fc) too
    if args.start == "fit":
        def residual(x):
            return simulate_all(x[:5], x[5:])

        x_start = np.concatenate([x0, y0_window])
        x_scale = np.concatenate([np.abs(x0), np.full(3, 1e-6)])
    else:
        y0_held = y0_window if args.start == "window" else y0_first

        def residual(x):
            return simulate_all(x, y0_held)

        x_start, x_scale = x0, np.abs(x0)
    # Compile (and check the model at the truth, from the true start y0 = 0) before the clock starts.
    r_truth = simulate_all(TRUTH.copy(), np.zeros(3))
    residual(x_start)
    t0 = time.perf_counter()
    sol = least_squares(residual, x_start, jac="2-point", method="trf", x_scale=x_scale)
    seconds = time.perf_counter() - t0
    rel = sol.x[:5] / TRUTH - 1.0
    fs = sol.x[1] + sol.x[2]
    out = {
        "peer_seconds": seconds,
        "nfev": int(sol.nfev),
        "njev": int(sol.njev) if sol.njev is not None else None,
        "status": int(sol.status),
        "start": args.start,
        "worst_rel_err": float(np.max(np.abs(rel))),
        "rel_err": {k: float(e) for k, e in zip(NAMES, rel)},
        "Fs_rel_err": float(fs / FS - 1.0),
        "y0_m": [float(v) for v in (sol.x[5:] if args.start == "fit" else y0_held)],
        "rms_residual_at_truth_m": float(np.sqrt(np.mean(r_truth**2))),
        "rms_residual_at_fit_m": float(np.sqrt(np.mean(sol.fun**2))),
        "samples": int(total),
    }
    print(json.dumps(out))
    return 0 if sol.success else 1


if __name__ == "__main__":
    sys.exit(main())
