// SPDX-License-Identifier: MIT
// The per-sample arithmetic of pneutune's controllers (control/ppc_smc.h, pi_d.h, pdd2.h,
// coprime_inner_loop.h, pseudo_differentiator.h and the friction copy of
// model/lugre_film_friction.h), in the order the C++ templates perform it, so that in double the
// result is the C++ controller's bit for bit. Every constant that the C++ constructors compute
// (ZOH matrices, valve and friction step coefficients, filter coefficients, a1, a2, ...) is
// computed there and written below with round-trip digits by the exporter: this file recomputes
// none of them. ctest (tests/dsp) replays C++ closed loops through this very file and requires
// equal bits at every sample.
//
// Build: C99, no FMA contraction (-ffp-contract=off; the default of gcc and clang in -std=c99
// mode). Contraction changes roundings, so u would no longer be the simulator's bit for bit.
// Only <math.h> (exp, expm1, log, sqrt, cbrt, fabs and their f versions) and <string.h> (memcpy for
// the bit reduction of the cube root) are used. The libm calls can be replaced (e.g. by counting
// wrappers, or a DSP library) by defining PNEUTUNE_EXP, PNEUTUNE_EXPM1, PNEUTUNE_LOG,
// PNEUTUNE_SQRT or PNEUTUNE_CBRT before this file is compiled.
//
// The file comes out of the source tree as src/io/dsp/pneutune_controller.c with the line marked
// @PNEUTUNE_CONSTANTS@ replaced by the constants.

#include "pneutune_controller.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

#if PNEUTUNE_SINGLE_PRECISION
#define PNEUTUNE_LIT(d, f) f
#define PR(x) x##f
#ifndef PNEUTUNE_EXP
#define PNEUTUNE_EXP expf
#endif
#ifndef PNEUTUNE_EXPM1
#define PNEUTUNE_EXPM1 expm1f
#endif
#ifndef PNEUTUNE_LOG
#define PNEUTUNE_LOG logf
#endif
#ifndef PNEUTUNE_SQRT
#define PNEUTUNE_SQRT sqrtf
#endif
#ifndef PNEUTUNE_CBRT
#define PNEUTUNE_CBRT cbrtf
#endif
#define PNEUTUNE_FABS fabsf
#else
#define PNEUTUNE_LIT(d, f) d
#define PR(x) x
#ifndef PNEUTUNE_EXP
#define PNEUTUNE_EXP exp
#endif
#ifndef PNEUTUNE_EXPM1
#define PNEUTUNE_EXPM1 expm1
#endif
#ifndef PNEUTUNE_LOG
#define PNEUTUNE_LOG log
#endif
#ifndef PNEUTUNE_SQRT
#define PNEUTUNE_SQRT sqrt
#endif
#ifndef PNEUTUNE_CBRT
#define PNEUTUNE_CBRT cbrt
#endif
#define PNEUTUNE_FABS fabs
#endif

typedef pneutune_real real;

/* @PNEUTUNE_CONSTANTS@ */

#if PNEUTUNE_CTRL_PPC_SMC + PNEUTUNE_CTRL_PI_D + PNEUTUNE_CTRL_PDD2 != 1
#error "pneutune_controller.h must select exactly one controller"
#endif

#if !PNEUTUNE_CTRL_PDD2

// e^x of model/exp_near_zero.h: the series to x^8 (Estrin) for |x| <= 1/32, else libm.
static real exp_near_zero(real x) {
  real x2, x4, b, c, d;
  if (!(PNEUTUNE_FABS(x) <= PR(1.0) / 32)) return PNEUTUNE_EXP(x);
  x2 = x * x;
  x4 = x2 * x2;
  b = PR(1.0) / 2 + x * (PR(1.0) / 6);
  c = PR(1.0) / 24 + x * (PR(1.0) / 120);
  d = PR(1.0) / 720 + x * (PR(1.0) / 5040);
  return PR(1.0) + (x + x2 * ((b + x2 * c) + x4 * (d + x2 * (PR(1.0) / 40320))));
}

// The cube root of model/cube_root.h: x = m*2^(3q+r) taken apart by bit arithmetic, the degree-5
// polynomial in m, one Halley step, the exact scale 2^q. Zero, subnormal, negative and non-finite
// x go to libm, as there.
static real cube_root(real x) {
#if PNEUTUNE_SINGLE_PRECISION
  uint32_t bits, mbits, sbits;
  int biased, e, q, r;
  float m, w, p, y0, t, y1, scale;
  memcpy(&bits, &x, sizeof bits);
  biased = (int)(bits >> 23);  // sign bit included: negative x fails below
  if (biased < 1 || biased > 254) return PNEUTUNE_CBRT(x);
  e = biased - 127;
  q = (e + 129) / 3 - 43;  // floor(e/3): e + 129 > 0, so / truncates downwards
  r = e - 3 * q;
  mbits = (bits & 0x007fffffu) | 0x3f800000u;
  memcpy(&m, &mbits, sizeof m);
  w = m * k_pow2[r];
  p = k_cbrt_poly[0] +
      m * (k_cbrt_poly[1] +
           m * (k_cbrt_poly[2] + m * (k_cbrt_poly[3] + m * (k_cbrt_poly[4] + m * k_cbrt_poly[5]))));
  y0 = p * k_cbrt_pow2[r];
  t = y0 * y0 * y0;
  y1 = y0 - y0 * (t - w) / (PR(2.0) * t + w);
  sbits = (uint32_t)(127 + q) << 23;  // |q| <= 42: 2^q is a normal float
  memcpy(&scale, &sbits, sizeof scale);
  return y1 * scale;
#else
  uint64_t bits, mbits, sbits;
  int biased, e, q, r;
  double m, w, p, y0, t, y1, scale;
  memcpy(&bits, &x, sizeof bits);
  biased = (int)(bits >> 52);  // sign bit included: negative x fails below
  if (biased < 1 || biased > 2046) return PNEUTUNE_CBRT(x);
  e = biased - 1023;
  q = (e + 1026) / 3 - 342;  // floor(e/3): e + 1026 > 0, so / truncates downwards
  r = e - 3 * q;
  mbits = (bits & UINT64_C(0x000fffffffffffff)) | UINT64_C(0x3ff0000000000000);
  memcpy(&m, &mbits, sizeof m);
  w = m * k_pow2[r];
  p = k_cbrt_poly[0] +
      m * (k_cbrt_poly[1] +
           m * (k_cbrt_poly[2] + m * (k_cbrt_poly[3] + m * (k_cbrt_poly[4] + m * k_cbrt_poly[5]))));
  y0 = p * k_cbrt_pow2[r];
  t = y0 * y0 * y0;
  y1 = y0 - y0 * (t - w) / (2.0 * t + w);
  sbits = (uint64_t)(1023 + q) << 52;  // |q| <= 341: 2^q is a normal double
  memcpy(&scale, &sbits, sizeof scale);
  return y1 * scale;
#endif
}

// The velocity terms of the friction copy at one speed (VelocityTerms of lugre_film_friction.h).
typedef struct {
  real abs_v, inv_abs_v, E, h_ss;
} velocity_terms;

// |v|_eps = sqrt(v^2 + eps^2), |v| itself above 2^27*eps (AbsV).
static real abs_v(real v) {
  if (v > k_abs_shortcut) return v;
  if (v < -k_abs_shortcut) return -v;
  return PNEUTUNE_SQRT(v * v + k_eps2);
}

// Terms: (|v|/vs)^n, the Stribeck factor exp(-(|v|/vs)^n) and h_ss = h_max*min(|v|/vb, 1)^(2/3).
static velocity_terms terms(real av) {
  velocity_terms o;
  real x, s;
  o.abs_v = av;
  o.inv_abs_v = PR(1.0) / av;
  x = av * k_inv_vs;
#if PNEUTUNE_CTRL_N_IS_HALF
  s = PNEUTUNE_SQRT(x);
#else
  s = PNEUTUNE_EXP(k_n * PNEUTUNE_LOG(x));
#endif
  if (av >= k_vb) {
    o.h_ss = k_h_max;
  } else {
    const real rr = av * k_inv_vb;
    o.h_ss = k_h_max * cube_root(rr * rr);
  }
  o.E = exp_near_zero(-s);
  return o;
}

// g(v, h) = Fc + ((1 - h)*Fs - Fc)*exp(-(|v|/vs)^n), as Fc + (dF - h*Fs)*E.
static real stribeck_g(const velocity_terms* t, real h) { return k_Fc + (k_dF - h * k_Fs) * t->E; }

// Evaluate of coprime_inner_loop.h: the nominal model advanced exactly over one sample with w
// held (ZOH, eqs. 14-15), the friction copy advanced at the midpoint velocity, p_ref at the end
// of the sample (eq. 16) and the u that the sampled valve model needs to reach it.
// The sums are those of Eigen 3.4's fixed-size products on x86-64 SSE2: the rows 0 and 1 of
// Phi*x0 accumulate left to right (packet multiply-adds), row 2 and the row-times-vector dot of
// the midpoint velocity are reduced as a0 + (a1 + a2) (scalar unrolled reduction).
static real evaluate(const pneutune_model_copy* s, real w, pneutune_model_copy* next) {
  velocity_terms at_mid;
  real v_mid, h_ss, e_half, dh, h_mid, g, lambda, q, decay, phi, xdd, h_end, lambda_end, zdot_end, force;
  next->w_f = ((k_full_phi[0][0] * s->w_f + k_full_phi[0][1] * s->x) + k_full_phi[0][2] * s->xd) +
              k_full_gamma[0] * w;
  next->x = ((k_full_phi[1][0] * s->w_f + k_full_phi[1][1] * s->x) + k_full_phi[1][2] * s->xd) +
            k_full_gamma[1] * w;
  next->xd = (k_full_phi[2][0] * s->w_f + (k_full_phi[2][1] * s->x + k_full_phi[2][2] * s->xd)) +
             k_full_gamma[2] * w;
  v_mid = (k_half_phi2[0] * s->w_f + (k_half_phi2[1] * s->x + k_half_phi2[2] * s->xd)) + k_half_gamma2 * w;
  at_mid = terms(abs_v(v_mid));

  // LuGreFilmFriction::Step: the film's exact decay over two half steps, then the bristles'
  // exact first-order lag at (v_mid, h_mid).
  h_ss = at_mid.h_ss;
  if (PNEUTUNE_FABS(v_mid) > k_blend_cutoff) {
    e_half = s->h <= h_ss ? k_film_half_p : k_film_half_n;
  } else {
    // FilmRate: the rest rate blended geometrically into the moving one below 8.5*v_zero.
    const real one_minus_w = -PNEUTUNE_EXPM1(-k_blend_scale * v_mid * v_mid);
    const real rate = k_rate_0 * PNEUTUNE_EXP(one_minus_w * (s->h <= h_ss ? k_log_ratio_p : k_log_ratio_n));
    e_half = exp_near_zero(rate * k_neg_half_dt);
  }
  dh = (s->h - h_ss) * e_half;
  h_mid = h_ss + dh;
  next->h = h_ss + dh * e_half;
  g = stribeck_g(&at_mid, h_mid);
  lambda = k_sigma0 * at_mid.abs_v / g;
  q = lambda * k_dt;
  // LagCoefficients of model/scalar.h (psi is not needed here).
  if (q < PR(1e-2)) {
    phi =
        PR(1.0) + q * (-PR(1.0) / 2 +
                       q * (PR(1.0) / 6 + q * (-PR(1.0) / 24 + q * (PR(1.0) / 120 + q * (-PR(1.0) / 720)))));
    decay = PR(1.0) - q * phi;
  } else {
    const real inv_q = g * k_inv_sigma0_dt * at_mid.inv_abs_v;
    if (q < PR(0.5)) {
      const real em1 = PNEUTUNE_EXPM1(-q);
      decay = em1 + PR(1.0);
      phi = -em1 * inv_q;
    } else {
      decay = PNEUTUNE_EXP(-q);
      phi = (PR(1.0) - decay) * inv_q;
    }
  }
  next->z = s->z * decay + (v_mid * k_dt) * phi;

  // p_ref(t_k+1) = ((m + T)*x'' + F_r + k*x)/(4*S_d) with F_r = sigma0*z + sigma1*z' + sigma2*v and
  // z' at the step end from the update just taken (lambda frozen at the midpoint speed).
  xdd = (-k_a1 * next->xd - k_a2 * next->x) + next->w_f;
  h_end = PR(0.5) * (s->h + next->h);
  lambda_end = k_sigma0 * at_mid.abs_v / stribeck_g(&at_mid, h_end);
  zdot_end = v_mid - lambda_end * next->z;
  force = (k_sigma0 * next->z + k_sigma1 * zdot_end) + k_sigma2 * next->xd;
  next->p = ((k_inertia * xdd + force) + k_k * next->x) / k_four_S_d;
#if PNEUTUNE_CTRL_VALVE_IDEAL
  return next->p / k_K_air - k_u_bias;
#else
  return (next->p - k_valve_decay * s->p) / k_input_gain - k_u_bias;
#endif
}

// CoprimeInnerLoop::Step: u = D(w) for this sample; on a clip, with anti-windup, the copy is
// re-advanced with the w_eff whose D(w_eff) is the clipped u (Newton on the nearly affine map).
static real inner_step(pneutune_ctrl* c, real w) {
  pneutune_model_copy next;
  const real u_dem = evaluate(&c->copy, w, &next);
  real u = u_dem;
  c->u_demand = u_dem;
  c->saturated = 0;
  if (!(u_dem >= k_u_min && u_dem <= k_u_max)) {
    const int nan_demand = !(u_dem == u_dem);
    c->saturated = 1;
    u = (u_dem > k_u_max) ? k_u_max : k_u_min;
    if (nan_demand) u = PR(0.0);  // a NaN demand commands nothing; the copy restarts from w = 0
    if (PNEUTUNE_CTRL_ANTI_WINDUP || nan_demand) {
      real w_eff = nan_demand ? PR(0.0) : w;
      real err = nan_demand ? evaluate(&c->copy, w_eff, &next) - u : u_dem - u;
      real uc, p_ss;
      int it;
      for (it = 0; it < 4; ++it) {
        w_eff = w_eff - err / k_du_dw;
        err = evaluate(&c->copy, w_eff, &next) - u;
        if (PNEUTUNE_FABS(err) < PR(1e-12)) break;
      }
      // ServoValve::Step on EffectiveInput(u): the copy's pressure follows the clipped u.
      uc = u;
      if (uc < k_u_min) uc = k_u_min;
      if (uc > k_u_max) uc = k_u_max;
      p_ss = k_K_air * (uc + k_u_bias);
#if PNEUTUNE_CTRL_VALVE_IDEAL
      next.p = p_ss;
#else
      next.p = p_ss + (c->copy.p - p_ss) * k_valve_decay;
#endif
    }
  }
  c->copy = next;
  return u;
}

// PseudoDifferentiator::Update (Tustin): the velocity estimate of the sample.
static real differentiate(pneutune_ctrl* c, real y) {
  c->d_x = k_c_keep * c->d_x + k_c_in * (y + c->d_y_prev);
  c->d_y_prev = y;
  return k_h_d * (y - c->d_x);
}

void pneutune_ctrl_reset(pneutune_ctrl* c, real y0) {
  memset(c, 0, sizeof *c);
  c->d_x = y0;
  c->d_y_prev = y0;
  c->copy.x = y0;
  c->copy.p = ((k_inertia * PR(0.0) + PR(0.0)) + k_k * y0) / k_four_S_d;  // holds the spring at y0
  c->copy.w_f = k_a2 * y0;
  c->y_n = y0;
#if PNEUTUNE_CTRL_PPC_SMC
  c->t_envelope = k_t_envelope;
#endif
}

#endif  // !PNEUTUNE_CTRL_PDD2

#if PNEUTUNE_CTRL_PPC_SMC

// The law (40) of PpcSmc::Law with the transform of eqs. (23)-(33) (ComputePpcTransform), the
// envelope p(t) of eq. (5) and f(t) = g_d*(1 - e^(-t/T_LPF)) of eq. (22).
real pneutune_ctrl_step(pneutune_ctrl* c, real t, real r, real r_dot, real r_ddot, real y) {
  const real ydot = differentiate(c, y);
  const real tau = t - c->t_envelope;
  real p = k_p0, pd = PR(0.0), pdd = PR(0.0);
  real e, ed, h, D, hd, lo, hi, B, et, etd, e_over_a, x_f, f, r_star, w;
  (void)r_ddot;  // the law bounds r'' by rdd_max
  if (!(tau < PR(0.0))) {
    const real dd = k_p0_minus_p_inf * PNEUTUNE_EXP(-k_lambda * tau);
    p = dd + k_p_inf;
    pd = -k_lambda * dd;
    pdd = k_lambda_sq * dd;
  }
  e = r - y;
  ed = r_dot - ydot;
  h = e / p;
  c->clamped = 0;
  if (!(h > k_h_lo)) {
    h = k_h_lo;
    c->clamped = 1;
  } else if (!(h < k_h_hi)) {
    h = k_h_hi;
    c->clamped = 1;
  }
  e = h * p;
  hd = ed / p - e * (pd / (p * p));
  D = ((PR(2.0) * pd * pd) * e - (p * pdd) * e - (PR(2.0) * p * pd) * ed) / (p * p * p);
  lo = h + k_sigma_L;
  hi = k_sigma_R - h;
  B = lo * hi;
  et = PR(0.5) * PNEUTUNE_LOG(lo / hi);
  etd = k_half_sigma_sum * hd / B;
  e_over_a = p * D + p * hd * hd * (PR(2.0) * h + k_sigma_L_minus_R) / B;
  c->s = etd + k_K * et;

  x_f = t / k_T_LPF;
  f = x_f > PR(40.0) ? k_g_d : k_g_d * (-PNEUTUNE_EXPM1(-x_f));
  if (!(f > k_g_s)) {
    r_star = PR(0.0);
  } else {
    real sat = c->s / k_b0;
    const real gain = k_rdd_max + k_a1 * PNEUTUNE_FABS(ydot) + k_a2 * PNEUTUNE_FABS(y) + k_reach +
                      (k_K * p) * PNEUTUNE_FABS(hd);
    if (sat > PR(1.0)) sat = PR(1.0);
    if (sat < PR(-1.0)) sat = PR(-1.0);
    r_star = sat / k_g_s * gain + e_over_a / f;
  }
  c->r_star = r_star;
  c->y_n = c->copy.x;
  w = k_g_d * (r_star - y + c->copy.x);  // eq. (20)
  return inner_step(c, w);
}

#elif PNEUTUNE_CTRL_PI_D

// PiD::Step: PI on the error, D on the measured output, conditional integration while the
// valve is clipped in the direction the error pushes.
real pneutune_ctrl_step(pneutune_ctrl* c, real t, real r, real r_dot, real r_ddot, real y) {
  const real ydot = differentiate(c, y);
  const real e = r - y;
  const int e_sign = (e > PR(0.0)) ? 1 : ((e < PR(0.0)) ? -1 : 0);
  real u;
  (void)t;
  (void)r_dot;
  (void)r_ddot;
  if (!(PNEUTUNE_CTRL_ANTI_WINDUP && c->saturated_sign != 0 && c->saturated_sign == e_sign)) {
    c->integral = c->integral + k_Ki_dt * e;
  }
  c->r_star = k_Kp * e + c->integral - k_Kd * ydot;
  c->y_n = c->copy.x;
  u = inner_step(c, k_g_d * (c->r_star - y + c->copy.x));
  c->saturated_sign = c->saturated ? ((c->u_demand > PR(0.0)) ? 1 : -1) : 0;
  return u;
}

#else  // PNEUTUNE_CTRL_PDD2

void pneutune_ctrl_reset(pneutune_ctrl* c, real y0) {
  memset(c, 0, sizeof *c);
  c->f_x1 = y0;
  c->f_y_prev = y0;
  c->y_n = y0;
}

// PdD2::Step with StateVariableFilter2::Update (Tustin): u = Kp*e + Kd*e' + Kdd*e'' on the valve.
real pneutune_ctrl_step(pneutune_ctrl* c, real t, real r, real r_dot, real r_ddot, real y) {
  const real uu = y + c->f_y_prev;
  const real x1 = (k_m11 * c->f_x1 + k_m12 * c->f_x2) + k_g1 * uu;
  const real x2 = (k_m21 * c->f_x1 + k_m22 * c->f_x2) + k_g2 * uu;
  real ydot, yddot, u;
  (void)t;
  c->f_x1 = x1;
  c->f_x2 = x2;
  c->f_y_prev = y;
  ydot = x2;
  yddot = k_w_sq * (y - x1) - k_two_w * x2;
  c->u_demand = k_Kp * (r - y) + k_Kd * (r_dot - ydot) + k_Kdd * (r_ddot - yddot);
  u = c->u_demand;
  if (!(u >= k_u_min)) u = k_u_min;  // also catches NaN
  if (u > k_u_max) u = k_u_max;
  c->saturated = !(u == c->u_demand);
  c->r_star = PR(0.0);
  c->y_n = y;
  return u;
}

#endif
