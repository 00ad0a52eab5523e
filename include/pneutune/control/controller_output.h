// SPDX-License-Identifier: MIT
#pragma once
// What every controller reports for one sample (the closed loop traces and scores it).

namespace pneutune {

/// One controller sample: what was sent and why.
template <typename T>
struct ControllerOutput {
  T u;             ///< command to the DAC, within [u_min, u_max] [V]
  T u_demand;      ///< the command before the clip [V]
  T r_star;        ///< virtual reference r* fed to the inner loop [m] (PDD2: 0)
  T s;             ///< switching surface s [1/s] (PPC-SMC only, others 0)
  T y_n;           ///< nominal output y_n of the inner loop [m] (PDD2: the measured y)
  T e_lo, e_hi;    ///< envelope on e: −σ_L·p < e < σ_R·p [m] (PPC-SMC only, others ∓inf)
  bool saturated;  ///< the demand was clipped
  bool clamped;    ///< h was clamped inside the envelope (PPC-SMC only)
};

}  // namespace pneutune
