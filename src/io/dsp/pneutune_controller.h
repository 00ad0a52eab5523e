// SPDX-License-Identifier: MIT
// pneutune's position controller as C99 for the DSP firmware: the controller the simulator runs
// (control/ppc_smc.h, pi_d.h, pdd2.h), written by `pneutune-tune export --c-source DIR` together
// with pneutune_controller.c, whose constants were computed by the C++ controller for one gain set,
// one model copy (plant file) and one sample period.
//
// Use: one caller-owned pneutune_ctrl per axis; pneutune_ctrl_reset once with the stage at rest at
// y0, then pneutune_ctrl_step once per sample, at the sample period the file was exported for
// (PNEUTUNE_CTRL_DT in pneutune_controller.c), with t the time since the reset [s], the reference
// r [m], its derivatives r_dot [m/s] and r_ddot [m/s^2], and the measured position y [m]. It
// returns the valve command u [V] to hold until the next sample; it is already clipped to the DAC
// range. No heap, no globals, no I/O: two controllers are two structs.
//
// Precision: double unless PNEUTUNE_SINGLE_PRECISION is 1 (then float, and the libm calls are the
// f functions). In double, and with floating-point contraction off (no fused multiply-add: gcc and
// clang in -std=c99 mode already keep it off), u is bit for bit the C++ controller's u.
//
// The file comes out of the source tree as src/io/dsp/pneutune_controller.h with the line
// below replaced by the controller's switches.

#ifndef PNEUTUNE_CONTROLLER_H
#define PNEUTUNE_CONTROLLER_H

/* @PNEUTUNE_CONFIG@ */

#ifndef PNEUTUNE_SINGLE_PRECISION
#define PNEUTUNE_SINGLE_PRECISION 0
#endif

#if PNEUTUNE_SINGLE_PRECISION
typedef float pneutune_real;
#else
typedef double pneutune_real;
#endif

// The inner loop's nominal model and model copy (paper eqs. 14-16): what y_n and p_ref are
// advanced on. One sample ahead of the controller's output.
typedef struct pneutune_model_copy {
  pneutune_real w_f;  // filter state w~ [m/s^2] (eq. 14)
  pneutune_real x;    // nominal position x_n = y_n [m]
  pneutune_real xd;   // nominal velocity [m/s]
  pneutune_real z;    // friction copy: bristle deflection [m]
  pneutune_real h;    // friction copy: film thickness [-]
  pneutune_real p;    // model pressure, consistent with the applied u [Pa]
} pneutune_model_copy;

typedef struct pneutune_ctrl {
#if PNEUTUNE_CTRL_PDD2
  pneutune_real f_x1, f_x2, f_y_prev;  // state-variable filter: filtered y [m], its rate [m/s], last y
#else
  pneutune_real d_x, d_y_prev;  // pseudo-differentiator: low-passed y [m], last y [m]
  pneutune_model_copy copy;
#endif
#if PNEUTUNE_CTRL_PI_D
  pneutune_real integral;  // Ki * integral of e dt [m]
  int saturated_sign;      // sign of the clipped u at the previous sample, 0 if not clipped
#endif
#if PNEUTUNE_CTRL_PPC_SMC
  // When the envelope p(t) starts decaying (the reference step), in the time of
  // pneutune_ctrl_step [s]. Reset sets the exported value; the caller may move it after the reset.
  pneutune_real t_envelope;
  pneutune_real s;  // last sample: switching surface s (eq. 24) [1/s]
  int clamped;      // last sample: h = e/p was clamped inside the envelope (an envelope violation)
#endif
  // What the last step computed, for logging (the C++ ControllerOutput).
  pneutune_real u_demand;  // command before the clip [V]
  pneutune_real r_star;    // virtual reference r* [m] (PDD2: 0)
  pneutune_real y_n;       // nominal output y_n of the inner loop [m] (PDD2: the measured y)
  int saturated;           // the demand was clipped
} pneutune_ctrl;

// The controller at rest at position y0 [m] (stage, valve and friction copy at rest there).
void pneutune_ctrl_reset(pneutune_ctrl* c, pneutune_real y0);

// One sample: returns the valve command u [V] for [t, t + dt).
pneutune_real pneutune_ctrl_step(pneutune_ctrl* c, pneutune_real t, pneutune_real r, pneutune_real r_dot,
                                 pneutune_real r_ddot, pneutune_real y);

#endif
