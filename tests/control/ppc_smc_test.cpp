// SPDX-License-Identifier: MIT
// PPC-SMC (paper §2.3, §4.2, eqs. 23–41): the re-derived ė̃ and ë̃ against finite differences of
// ẽ (and the paper's printed C(t), D(t) shown to fail the same check), the clamp at the envelope,
// the start-up hold, and the closed loop with the Table 2 gains (both documented readings):
// settling, |u| (well inside the ±5 V clip), the envelope, steps of ±1 … ±8 mm, saturation
// recovery, and a 20 % wrong model copy.

#include "pneutune/control/ppc_smc.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "pneutune/io/gains_json.h"
#include "pneutune/sim/closed_loop.h"

namespace pneutune {
namespace {

constexpr double kSigmaL = 0.6, kSigmaR = 0.5;  // unequal, so the (σ_L − σ_R) terms are exercised

// A smooth error signal and the Table 2 envelope (time from its start).
double E(double t) { return 4e-3 * std::sin(7.0 * t + 0.3) * std::exp(-0.8 * t) + 1e-3 * t; }
double Ed(double t, double h = 1e-6) { return (E(t + h) - E(t - h)) / (2 * h); }
double Edd(double t, double h = 1e-4) { return (E(t + h) - 2 * E(t) + E(t - h)) / (h * h); }
EnvelopeValue<double> Env(double t) { return Envelope(0.02, 0.01, 1.0, t); }

double Et(double t) { return ComputePpcTransform(E(t), Ed(t), 0.0, Env(t), kSigmaL, kSigmaR).et; }

TEST(PpcTransform, DerivativesMatchFiniteDifferences) {
  // ė̃ and ë̃ (with e, ė, ë given exactly enough) against central differences of ẽ(t).
  // Truncation: δ²/6·|ẽ'''| and δ²/12·|ẽ''''|; with δ = 1e-3 s and time scales ≥ 1/7 s that is
  // ~1e-5 relative. Rounding of ẽ (~1e-16) over δ² adds 1e-10. Tolerance: 1e-4 relative.
  const double delta = 1e-3;
  for (double t : {0.05, 0.3, 0.7, 1.2, 2.0}) {
    // ë exact enough: E is smooth and Edd's own δ = 1e-4 leaves 1e-8·|e''''| ≈ 1e-6 relative.
    const PpcTransform<double> tr = ComputePpcTransform(E(t), Ed(t), Edd(t), Env(t), kSigmaL, kSigmaR);
    ASSERT_FALSE(tr.clamped) << t;
    const double fd1 = (Et(t + delta) - Et(t - delta)) / (2 * delta);
    const double fd2 = (Et(t + delta) - 2 * Et(t) + Et(t - delta)) / (delta * delta);
    EXPECT_NEAR(tr.etd, fd1, 1e-4 * std::abs(fd1) + 1e-9) << "t = " << t;
    EXPECT_NEAR(tr.etdd, fd2, 1e-4 * std::abs(fd2) + 1e-7) << "t = " << t;
    // The forms the law uses: ë̃ = Ã·ë + Ẽ, Ẽ/Ã, and K|ė̃|/Ã = K·p·|ḣ| (K = 1).
    EXPECT_NEAR(tr.A_tilde * Edd(t) + tr.E_tilde, tr.etdd, 1e-10 * std::abs(tr.etdd) + 1e-12);
    EXPECT_NEAR(tr.E_tilde / tr.A_tilde, tr.E_over_A, 1e-12 * std::abs(tr.E_over_A) + 1e-18);
    EXPECT_NEAR(std::abs(tr.etd) / tr.A_tilde, Env(t).p * std::abs(tr.hd), 1e-15);
  }
}

TEST(PpcTransform, PaperPrintedFormsFailTheSameCheck) {
  // The paper prints C = (2h·ḣ + (σ_L − σ_R)·ḣ)(σ_L + σ_R) (one factor ḣ short) and divides D by
  // p² instead of p³. Rebuilt with those, ë̃ misses the finite difference by far more than the
  // tolerance above — so the check really tells the two apart.
  const double delta = 1e-3, t = 0.3;
  const PpcTransform<double> tr = ComputePpcTransform(E(t), Ed(t), Edd(t), Env(t), kSigmaL, kSigmaR);
  const double fd2 = (Et(t + delta) - 2 * Et(t) + Et(t - delta)) / (delta * delta);
  const EnvelopeValue<double> env = Env(t);
  const double e = E(t), ed = Ed(t), edd = Edd(t), p = env.p;
  const double h = e / p, sum = kSigmaL + kSigmaR;
  const double B = (h + kSigmaL) * (kSigmaR - h), A = sum * B;
  const double D_paper = (2 * e * env.pd * env.pd - e * p * env.pdd - 2 * ed * p * env.pd) / (p * p);
  const double hdd_paper = edd / p + D_paper;
  const double C_paper = (2 * h * tr.hd + (kSigmaL - kSigmaR) * tr.hd) * sum;
  const double etdd_paper = (hdd_paper * A + C_paper) / (2 * B * B);
  EXPECT_GT(std::abs(etdd_paper - fd2), 100 * 1e-4 * std::abs(fd2)) << etdd_paper << " vs " << fd2;
  EXPECT_NEAR(tr.etdd, fd2, 1e-4 * std::abs(fd2));
}

TEST(PpcTransform, ClampsAtTheEnvelopeAndStaysFinite) {
  const EnvelopeValue<double> env = Envelope(0.02, 0.01, 1.0, 0.5);
  for (double e :
       {0.9 * kSigmaR * env.p, kSigmaR * env.p, 2.0 * env.p, -kSigmaL * env.p, -5.0 * env.p, 1e300}) {
    const PpcTransform<double> tr = ComputePpcTransform(e, 0.01, 0.0, env, kSigmaL, kSigmaR);
    EXPECT_EQ(tr.clamped, !(e < kSigmaR * env.p && e > -kSigmaL * env.p)) << e;
    for (double v : {tr.h, tr.hd, tr.et, tr.etd, tr.B, tr.A_tilde, tr.E_over_A})
      EXPECT_TRUE(std::isfinite(v)) << e;
    EXPECT_GT(tr.h, -kSigmaL);
    EXPECT_LT(tr.h, kSigmaR);
  }
}

TEST(PpcSmcLaw, JetDerivativeMatchesFiniteDifferences) {
  // The law is written once on T: with ceres::Jet the derivative of r* with respect to the
  // measured y and its rate matches central differences (steps 1e-9 m and 1e-7 m/s: truncation
  // and rounding both below 1e-6 relative here, inside the boundary layer where r* is smooth).
  using J = ceres::Jet<double, 2>;
  const PlantParams<double> p;
  const PpcSmc<double> cd(PpcSmcGains{}, p, 1e-4, 1.0);
  const PpcSmc<J> cj(PpcSmcGains{}, CastParams<J>(p), 1e-4, 1.0);
  const double t = 1.1, r = 1e-3, y = 0.6e-3, ydot = 2e-3;
  ControllerOutput<J> oj{};
  cj.Law(t, J(r), J(0.0), J(y, 0), J(ydot, 1), oj);
  auto rs = [&](double yy, double vv) {
    ControllerOutput<double> o{};
    cd.Law(t, r, 0.0, yy, vv, o);
    return o.r_star;
  };
  ASSERT_LT(std::abs(oj.s.a / 20.0), 1.0);  // inside the boundary layer (b0 = 20)
  EXPECT_EQ(oj.r_star.a, rs(y, ydot));
  const double dy = (rs(y + 1e-9, ydot) - rs(y - 1e-9, ydot)) / 2e-9;
  const double dv = (rs(y, ydot + 1e-7) - rs(y, ydot - 1e-7)) / 2e-7;
  EXPECT_NEAR(oj.r_star.v[0], dy, 1e-6 * std::abs(dy));
  EXPECT_NEAR(oj.r_star.v[1], dv, 1e-6 * std::abs(dv));
}

TEST(PpcSmcLaw, HoldsRStarUntilFExceedsGs) {
  // f(t) = g_d(1 − e^(−t/T_LPF)) > g_s = 99 from t = T_LPF·ln(g_d/(g_d − g_s)) = 46.05 ms.
  const PlantParams<double> p;
  const PpcSmc<double> c(PpcSmcGains{}, p, 1e-4, 1.0);
  const double t_start = 0.01 * std::log(100.0);
  ControllerOutput<double> out{};
  c.Law(t_start - 1e-4, 1e-3, 0.0, 0.0, 0.0, out);
  EXPECT_EQ(out.r_star, 0.0);
  c.Law(t_start + 1e-4, 1e-3, 0.0, 0.0, 0.0, out);
  EXPECT_GT(out.r_star, 0.0);
  // Positive error, at rest: s = K·ẽ > 0 and r* pushes y up.
  EXPECT_GT(out.s, 0.0);
}

TEST(PseudoDifferentiator, RampAndSine) {
  // A ramp of slope 0.1 m/s: the estimate converges to 0.1 (time constant 1/h_d = 10 ms, so
  // after 0.2 s the transient is e^(−20) ≈ 2e-9 of it).
  const double dt = 1e-4, hd = 100.0;
  const PseudoDifferentiator<double> d(hd, dt);
  auto s = d.Rest(0.0);
  double v = 0.0;
  for (int k = 1; k <= 2000; ++k) v = d.Update(s, 0.1 * k * dt);
  EXPECT_NEAR(v, 0.1, 1e-8);
  // A sine at ω = h_d: |H| = ω·h_d/√(ω² + h_d²) = h_d/√2 per unit amplitude. Tustin warps the
  // frequency by (2/dt)·tan(ω·dt/2)/ω − 1 ≈ (ω·dt)²/12 = 1e-4: tolerance 1e-3 relative.
  auto s2 = d.Rest(0.0);
  double peak = 0.0;
  for (int k = 1; k <= 20000; ++k) {
    const double out = d.Update(s2, std::sin(hd * k * dt));
    if (k > 10000) peak = std::max(peak, std::abs(out));
  }
  EXPECT_NEAR(peak, hd / std::sqrt(2.0), 1e-3 * hd);
}

TEST(StateVariableFilter2, ParabolaGivesVelocityAndAcceleration) {
  // y = ½·a·t² with a = 2 m/s²: after the transient (critically damped, time constant
  // 1/ω = 3.3 ms; after 0.1 s, e^(−30)·30² ≈ 1e-10) ÿ_est = a and ẏ_est lags a·t by the filter's
  // delay 2/ω: ẏ_est = a·(t − 2/ω).
  const double dt = 1e-4, w = 300.0, a = 2.0;
  const StateVariableFilter2<double> f(w, dt);
  auto s = f.Rest(0.0);
  StateVariableFilter2<double>::Output o{};
  const int n = 1000;
  for (int k = 1; k <= n; ++k) o = f.Update(s, 0.5 * a * (k * dt) * (k * dt));
  EXPECT_NEAR(o.yddot, a, 1e-6);
  EXPECT_NEAR(o.ydot, a * (n * dt - 2.0 / w), 1e-6);
}

// ---- closed loop on the Table 2 plant

GainsFile Load(const char* name) {
  return ReadGainsFile(std::string(PNEUTUNE_SOURCE_DIR) + "/data/gains/" + name);
}

ClosedLoopResult RunStep(const ControllerSpec& spec, double step, const PlantParams<double>& model = {},
                         VectorTrace* trace = nullptr) {
  Experiment x;  // paper §5: 0.1 ms, 3 s, step at 1 s, 1 µm RMS LVDT noise, seed 1
  x.step = step;
  return RunClosedLoop(PlantParams<double>{}, model, spec, x, trace);
}

void ExpectGood(const ClosedLoopResult& r, const char* what) {
  const Metrics& m = r.metrics;
  EXPECT_FALSE(r.diverged) << what << ": " << r.message;
  EXPECT_TRUE(m.settled) << what;
  EXPECT_FALSE(m.envelope_violated) << what << ", min margin " << m.envelope_min_margin_m;
  EXPECT_EQ(m.envelope_clamped_samples, 0u) << what;
}

TEST(PpcSmcClosedLoop, PaperTable2GainsSettleUnderTheirReading) {
  // Printed values, r̈_max and the "+1" read in mm/s² (data/gains/paper-table2-ppc-smc.json).
  const ClosedLoopResult r = RunStep(Load("paper-table2-ppc-smc.json").spec, 1e-3);
  ExpectGood(r, "paper Table 2, mm/s^2 reading");
  // Measured 0.442 s; the paper's hardware 0.27 s. |u| stays ≈ 0.2 V.
  EXPECT_LT(r.metrics.settling_time_s, 0.6);
  EXPECT_LT(r.metrics.max_abs_u_V, 0.4);
  // Steady state: 1 µm noise through the loop; mean |e| well below the paper's 2 µm.
  EXPECT_LT(r.metrics.steady_state_error_m, 2e-6);
}

TEST(PpcSmcClosedLoop, PaperTable2GainsInSiEndInALimitCycle) {
  // The printed values read entirely in SI: noise keeps u clipped (~9.8 mm
  // peak-to-peak at h_d = 100 rad/s, data/gains/README.md). The run must stay finite and flagged
  // as not settled.
  PpcSmcGains g = PpcSmcGains::PaperTable2();
  g.accel_unit = "m/s^2";
  const ClosedLoopResult r = RunStep(ControllerSpec{g}, 1e-3);
  EXPECT_FALSE(r.diverged) << r.message;
  EXPECT_FALSE(r.metrics.settled);
  EXPECT_GT(r.metrics.steady_peak_to_peak_m, 1e-3);
  EXPECT_GT(r.metrics.time_in_saturation_s, 1.0);
  EXPECT_TRUE(std::isfinite(r.metrics.itae_m_s2));
}

TEST(PpcSmcClosedLoop, DefaultGainsSettleFastAndInsideTheEnvelope) {
  const ClosedLoopResult r = RunStep(Load("default-ppc-smc.json").spec, 1e-3);
  ExpectGood(r, "default (SI, b0 = 20)");
  // Measured 0.240 s, |u| 1.88 V (data/gains/README.md).
  EXPECT_LT(r.metrics.settling_time_s, 0.3);
  EXPECT_LT(r.metrics.max_abs_u_V, 2.5);
  EXPECT_LT(r.metrics.steady_state_error_m, 1e-6);
}

TEST(PpcSmcClosedLoop, StepsFrom1To8MmInBothDirections) {
  // Both readings; every run stays finite, settles, keeps |u| ≤ 5 V and holds the envelope.
  // The envelope starts at σ·p0 = 12 mm, so ±8 mm leaves h = 0.4 at the step.
  for (const char* file : {"default-ppc-smc.json", "paper-table2-ppc-smc.json"}) {
    const ControllerSpec spec = Load(file).spec;
    for (int mm = 1; mm <= 8; ++mm) {
      for (int sign : {1, -1}) {
        const double step = sign * mm * 1e-3;
        const ClosedLoopResult r = RunStep(spec, step);
        const std::string what = std::string(file) + " step " + std::to_string(sign * mm) + " mm";
        ExpectGood(r, what.c_str());
        EXPECT_LT(r.metrics.steady_state_error_m, 2e-6) << what;
      }
    }
  }
}

TEST(PpcSmcClosedLoop, ReportsUpToWhichAmplitudeTheEnvelopeHolds) {
  // Beyond 8 mm. At the step h = A/p0 against σ_R = 0.6: the envelope can hold only for
  // A < σ_R·p0 = 12 mm (found: up to 11.9 mm, both readings). Right after the step the bound
  // shrinks at σ_R·λ·(p0 − p∞) = 6 mm/s while the stage needs a few ms (valve lag) to start, so
  // the margin dips below σ_R·p0 − A: by ~0.04 mm with the default gains, by up to ~0.2 mm with
  // the paper's reading (its reaching term is 1000× smaller, the start slower). A 12 mm step
  // starts on the edge: flagged, clamped, settled, never NaN.
  for (const char* file : {"default-ppc-smc.json", "paper-table2-ppc-smc.json"}) {
    const ControllerSpec spec = Load(file).spec;
    double held_up_to = 0.0;
    for (double mm : {9.0, 10.0, 11.0, 11.5, 11.9, 12.0, 13.0}) {
      const ClosedLoopResult r = RunStep(spec, mm * 1e-3);
      const Metrics& m = r.metrics;
      const std::string what = std::string(file) + " " + std::to_string(mm) + " mm";
      EXPECT_FALSE(r.diverged) << what << ": " << r.message;
      EXPECT_TRUE(std::isfinite(m.itae_m_s2) && std::isfinite(m.max_abs_u_V)) << what;
      EXPECT_TRUE(m.settled) << what;
      if (mm < 12.0) {
        EXPECT_FALSE(m.envelope_violated) << what;
        const double at_step = 0.6 * 0.02 - mm * 1e-3;
        EXPECT_LE(m.envelope_min_margin_m, at_step) << what;
        if (std::string(file) == "default-ppc-smc.json") {
          EXPECT_GT(m.envelope_min_margin_m, at_step - 0.05e-3) << what;
        }
        if (!m.envelope_violated) held_up_to = mm;
      } else {
        EXPECT_TRUE(m.envelope_violated) << what;
        EXPECT_GT(m.envelope_clamped_samples, 0u) << what;
      }
    }
    EXPECT_EQ(held_up_to, 11.9) << file;
    RecordProperty(std::string(file) + " envelope_held_up_to_mm", std::to_string(held_up_to));
  }
}

TEST(PpcSmcClosedLoop, SaturatingStepRecoversWithoutWindup) {
  // 8 mm with b0 = 20 demands ≈ 8·1.9 = 15 V: the valve saturates for tens of ms.
  VectorTrace trace;
  const ClosedLoopResult r = RunStep(Load("default-ppc-smc.json").spec, 8e-3, PlantParams<double>{}, &trace);
  ASSERT_GT(r.metrics.time_in_saturation_s, 0.01);
  ExpectGood(r, "8 mm saturating step");
  // The model copy stays on what the plant can do: y − y_n only carries the noise the inner loop
  // feeds through (LVDT noise enters w, not y_n directly), far from the centimetres of windup.
  double max_dev = 0.0, t_last_sat = 0.0;
  for (const TraceRow& row : trace.rows) {
    max_dev = std::max(max_dev, std::abs(row.y - row.y_n));
    if (row.u_demand != row.u) t_last_sat = row.t;
  }
  EXPECT_LT(max_dev, 1e-6) << max_dev;
  // ... and the error converges once the valve is out of saturation: within 0.5 s of the last
  // clipped sample the error is inside the 2 % band.
  EXPECT_LT(r.metrics.settling_time_s, t_last_sat - 1.0 + 0.5);
}

TEST(PpcSmcClosedLoop, TwentyPercentWrongModelCopy) {
  // Friction (σ0, σ1, σ2, Fc, Fs, vs) and valve (T_air ×f, K_air ×(2 − f), so gain and lag errors
  // compound) 20 % off in the controller's copy, default +1 mm step, both readings.
  //
  // Found: every case stays bounded and inside the envelope for the whole run, but the inner
  // loop no longer linearizes exactly and PPC-SMC has no integral action. With the copy 20 % weak
  // (f = 0.8) it under-compensates the Coulomb friction; the nominal y_n runs ahead of y, and
  // since w = g_d·(r* − y + y_n) feeds y_n back positively (s² + a1·s − g_d has a root at
  // +5 1/s once y stops cancelling y_n), the stage creeps on at ~50 µm/s: e grows slowly
  // (0.13–0.27 mm at 3 s with the default gains, 4 mm with the paper's reading, whose weak
  // reaching term cannot hold it) and does not settle. With f = 1.2 the default gains settle
  // (friction only: 0.82 s) or end within 45 µm. The bound asserted is the envelope itself; the
  // margins found are printed and recorded.
  for (double f : {0.8, 1.2}) {
    PlantParams<double> model;
    model.friction.sigma0 *= f;
    model.friction.sigma1 *= f;
    model.friction.sigma2 *= f;
    model.friction.Fc *= f;
    model.friction.Fs *= f;
    model.friction.vs *= f;
    model.valve.T_air *= f;
    model.valve.K_air *= (2.0 - f);
    for (const char* file : {"default-ppc-smc.json", "paper-table2-ppc-smc.json"}) {
      const ClosedLoopResult r = RunStep(Load(file).spec, 1e-3, model);
      const Metrics& m = r.metrics;
      const std::string what = std::string(file) + " copy x" + std::to_string(f);
      EXPECT_FALSE(r.diverged) << what << ": " << r.message;
      EXPECT_FALSE(m.envelope_violated) << what;
      EXPECT_EQ(m.envelope_clamped_samples, 0u) << what;
      // Envelope margin at least 0.5 mm over the run (found: ≥ 6.5 mm default, 1.08 mm paper
      // reading at f = 0.8).
      EXPECT_GT(m.envelope_min_margin_m, 0.5e-3) << what;
      if (f > 1.0 && std::string(file) == "default-ppc-smc.json") {
        EXPECT_LT(m.steady_state_error_m, 100e-6) << what;
      }
      std::printf(
          "[ 20%% off ] %s: settled %d (%.3f s), sse %.3g um, max|u| %.2f V, min envelope margin %.3f mm\n",
          what.c_str(), m.settled, m.settling_time_s, m.steady_state_error_m * 1e6, m.max_abs_u_V,
          m.envelope_min_margin_m * 1e3);
      RecordProperty(what + " envelope_min_margin_mm", std::to_string(m.envelope_min_margin_m * 1e3));
    }
  }
}

TEST(PpcSmcClosedLoop, NoNoisePerfectModelYFollowsYn) {
  Experiment x;
  x.lvdt_noise_rms = 0.0;
  VectorTrace trace;
  const ClosedLoopResult r = RunClosedLoop(PlantParams<double>{}, PlantParams<double>{},
                                           Load("default-ppc-smc.json").spec, x, &trace);
  ExpectGood(r, "no noise");
  double max_dev = 0.0;
  for (const TraceRow& row : trace.rows) max_dev = std::max(max_dev, std::abs(row.y - row.y_n));
  // Same bound as the open inner loop (coprime_inner_loop_test): O(dt²) residue, < 10 nm.
  EXPECT_LT(max_dev, 10e-9);
}

}  // namespace
}  // namespace pneutune
