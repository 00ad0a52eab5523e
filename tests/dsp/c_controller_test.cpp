// SPDX-License-Identifier: MIT
// The exported C controller (io/export_c_source.h) against the C++ controller it was exported
// from. The C files are the exporter's own output for the shipped gains with the Table 2 model
// copy (tests/CMakeLists.txt), compiled as C99.
//
// Equality: C++ closed loops (sim/closed_loop.h) on the lab stage's true plant are recorded, and
// their inputs per sample (t, r, r', r'' of the experiment's reference, the measured y of the
// trace) are fed to the double C controller; u, and the u_demand, r*, y_n and s it reports, must
// be equal bit for bit at every sample — no tolerance, since the C performs the same operations
// on the same constants.
// Float: the float build closes the loop on the C++ plant simulator (same noise stream, dt,
// scoring) and must score as the double loop does: settling time within 2 %, ITAE within 5 %,
// the envelope held.

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "c_cases.h"
#include "pneutune/control/ppc_smc.h"
#include "pneutune/io/gains_json.h"
#include "pneutune/io/params_json.h"
#include "pneutune/metrics/metrics.h"
#include "pneutune/sim/closed_loop.h"
#include "pneutune/sim/experiment.h"
#include "pneutune/sim/gaussian_noise.h"
#include "pneutune/sim/simulator.h"
#include "pneutune/tune/deploy_check.h"
#include "pneutune/tune/scenarios.h"

namespace pneutune {
namespace {

using dsp_test::CController;

std::string Data(const std::string& rel) { return std::string(PNEUTUNE_SOURCE_DIR) + "/data/" + rel; }
std::string DspData(const std::string& rel) {
  return std::string(PNEUTUNE_SOURCE_DIR) + "/tests/data/dsp/" + rel;
}

// The plant `fit` made of the two lab logs (tests/data/dsp/README.md), with its fit section.
const PlantFile& Fitted() {
  static const PlantFile f = ReadPlantFile(DspData("fitted-lab.json"));
  return f;
}

// What tests/CMakeLists.txt exported the C controllers from.
const PlantParams<double>& Model() {
  static const PlantParams<double> m = ReadPlantFile(Data("plants/paper-table2.json")).params;
  return m;
}
const PlantParams<double>& TruePlant() {
  static const PlantParams<double> p = ReadPlantFile(Data("plants/lab-stage-true.json")).params;
  return p;
}
ControllerSpec Gains(const char* file) { return ReadGainsFile(Data(std::string("gains/") + file)).spec; }

Experiment Step(double step) {
  Experiment e;  // 0.1 ms, 3 s, step at 1 s (the exported envelope start), 1 um RMS LVDT noise
  e.step = step;
  return e;
}

std::uint64_t Bits(double x) { return std::bit_cast<std::uint64_t>(x); }

struct Replay {
  std::size_t samples = 0;
  std::size_t u_differ = 0;     // samples whose u differs in any bit
  std::size_t diag_differ = 0;  // samples whose u_demand, r*, y_n or s differs in any bit
  std::size_t first_differ = 0;
  std::size_t saturated = 0, clamped = 0;
  double max_abs_du = 0.0, t_max_abs_du = 0.0;
  std::string first;
};

// Feeds the recorded loop's inputs to the C controller; compares with the recorded outputs.
Replay ReplayThrough(CController& c, const Experiment& exp, const std::vector<TraceRow>& rows) {
  Replay out;
  const Reference ref(exp);
  c.Reset(ref.Initial());  // the closed loop starts the plant, and the controller, at r(0)
  std::size_t cursor = 0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const TraceRow& row = rows[k];
    const ReferenceValue rv = ref.At(row.t, cursor);
    const double u = c.Step(row.t, rv.r, rv.rd, rv.rdd, row.y_meas);
    const CController::Outputs o = c.Last();
    if (std::abs(u - row.u) > out.max_abs_du) {
      out.max_abs_du = std::abs(u - row.u);
      out.t_max_abs_du = row.t;
    }
    const bool u_ok = Bits(u) == Bits(row.u);
    const bool diag_ok = Bits(o.u_demand) == Bits(row.u_demand) && Bits(o.r_star) == Bits(row.r_star) &&
                         Bits(o.y_n) == Bits(row.y_n) && Bits(o.s) == Bits(row.s);
    if ((!u_ok || !diag_ok) && out.u_differ + out.diag_differ == 0) {
      char buf[256];
      std::snprintf(buf, sizeof buf, "sample %zu (t = %.4f s): u C %.17g C++ %.17g, r* C %.17g C++ %.17g", k,
                    row.t, u, row.u, o.r_star, row.r_star);
      out.first = buf;
      out.first_differ = k;
    }
    out.u_differ += u_ok ? 0 : 1;
    out.diag_differ += diag_ok ? 0 : 1;
    out.saturated += o.saturated ? 1 : 0;
    out.clamped += o.clamped ? 1 : 0;
    ++out.samples;
  }
  return out;
}

std::vector<TraceRow> RunCpp(const PlantParams<double>& plant, const ControllerSpec& spec,
                             const Experiment& exp, const PlantParams<double>& model = Model()) {
  VectorTrace trace;
  const ClosedLoopResult r = RunClosedLoop(plant, model, spec, exp, &trace);
  EXPECT_FALSE(r.diverged) << r.message;
  return trace.rows;
}

void ExpectBitEqual(const char* what, CController c, const PlantParams<double>& plant,
                    const ControllerSpec& spec, const Experiment& exp, std::size_t* saturated = nullptr,
                    const PlantParams<double>& model = Model()) {
  const std::vector<TraceRow> rows = RunCpp(plant, spec, exp, model);
  const Replay r = ReplayThrough(c, exp, rows);
  ASSERT_EQ(r.samples, exp.Samples());
  EXPECT_EQ(r.u_differ, 0u) << what << ": first difference at " << r.first;
  EXPECT_EQ(r.diag_differ, 0u) << what << ": first difference at " << r.first;
  std::printf("%s: %zu samples, u bit-equal at %zu (max |du| %.3g V), %zu saturated, %zu clamped\n", what,
              r.samples, r.samples - r.u_differ, r.max_abs_du, r.saturated, r.clamped);
  if (saturated != nullptr) *saturated += r.saturated;
}

TEST(CController, PpcSmcStepsBitEqual) {
  std::size_t saturated = 0;
  ExpectBitEqual("ppc-smc +1 mm", PNEUTUNE_DSP_CONTROLLER(dsp_ppc_d), TruePlant(),
                 Gains("default-ppc-smc.json"), Step(1e-3), &saturated);
  ExpectBitEqual("ppc-smc -3 mm", PNEUTUNE_DSP_CONTROLLER(dsp_ppc_d), TruePlant(),
                 Gains("default-ppc-smc.json"), Step(-3e-3), &saturated);
  // The -3 mm step demands more than the DAC gives: the anti-windup Newton search ran.
  EXPECT_GT(saturated, 0u);
}

// 20 plants drawn like `compare --plants box:20x20` around the lab stage: the project's own
// sampler, seed 7, varying sigma0, sigma2, Fc, Fs, vs, T_air, K_air by up to +-20 %. The fit:1x20
// draw, around a fitted plant, is the next case.
TEST(CController, PpcSmcTwentyPlantsBitEqual) {
  const std::vector<PlantParams<double>> plants =
      tune::SamplePlants(TruePlant(), tune::ParseVariation("box:20x20"), 20, nullptr, "lab-stage-true.json");
  ASSERT_EQ(plants.size(), 20u);
  for (std::size_t i = 0; i < plants.size(); ++i) {
    const std::string what = "ppc-smc +1 mm, plant box#" + std::to_string(i);
    ExpectBitEqual(what.c_str(), PNEUTUNE_DSP_CONTROLLER(dsp_ppc_d), plants[i], Gains("default-ppc-smc.json"),
                   Step(1e-3));
  }
}

// 20 plants drawn as `compare --plant fitted-lab.json --plants fit:1x20` draws them (its default
// --plants-seed 101): the fitted parameters moved by one standard error, correlated as the fit's
// correlation matrix says. The copy is the fitted plant (exported as case ppc_fit); +1 mm and
// -3 mm on each (with the copy on the fitted plant the default gains stay inside the DAC range:
// the clip is covered by the box and branch cases).
TEST(CController, PpcSmcTwentyFitPlantsBitEqual) {
  tune::VariationOptions v;
  v.seed = 101;
  v = tune::ParseVariation("fit:1x20", v);
  ASSERT_EQ(v.kind, tune::VariationKind::kFit);
  ASSERT_TRUE(Fitted().extra.contains("fit"));
  const std::vector<PlantParams<double>> plants =
      tune::SamplePlants(Fitted().params, v, v.samples, Fitted().extra.at("fit"), Fitted().path);
  ASSERT_EQ(plants.size(), 20u);
  std::size_t saturated = 0, moved = 0;
  for (std::size_t i = 0; i < plants.size(); ++i) {
    // A drawn plant is not the copy: the variation reached the plants.
    moved += plants[i].friction.sigma0 != Fitted().params.friction.sigma0 ? 1 : 0;
    for (const double step : {1e-3, -3e-3}) {
      const std::string what =
          "ppc-smc " + std::string(step > 0 ? "+1" : "-3") + " mm, plant fit#" + std::to_string(i + 1);
      ExpectBitEqual(what.c_str(), PNEUTUNE_DSP_CONTROLLER(dsp_ppc_fit_d), plants[i],
                     Gains("default-ppc-smc.json"), Step(step), &saturated, Fitted().params);
    }
  }
  EXPECT_EQ(moved, 20u);
  std::printf("fit:1x20: 40 runs bit-equal, %zu saturated samples\n", saturated);
}

TEST(CController, PiDStepBitEqual) {
  ExpectBitEqual("pi-d +1 mm", PNEUTUNE_DSP_CONTROLLER(dsp_pid_d), TruePlant(), Gains("start-pi-d.json"),
                 Step(1e-3));
}

TEST(CController, PdD2StepBitEqual) {
  ExpectBitEqual("pdd2 +1 mm", PNEUTUNE_DSP_CONTROLLER(dsp_pdd2_d), TruePlant(), Gains("start-pdd2.json"),
                 Step(1e-3));
}

// The branches the shipped files do not reach (tests/data/dsp/README.md): a model copy with an
// ideal valve, a valve offset, an inertial friction term and n = 0.6; a copy without anti-windup;
// an envelope that h = e/p leaves.
TEST(CController, OtherBranchesBitEqual) {
  const PlantParams<double> ideal =
      ReadPlantFile(std::string(PNEUTUNE_SOURCE_DIR) + "/tests/data/dsp/ideal-valve-plant.json").params;
  const ControllerSpec naw =
      ReadGainsFile(std::string(PNEUTUNE_SOURCE_DIR) + "/tests/data/dsp/ppc-smc-no-anti-windup.json").spec;
  const ControllerSpec tight =
      ReadGainsFile(std::string(PNEUTUNE_SOURCE_DIR) + "/tests/data/dsp/ppc-smc-tight-envelope.json").spec;
  std::size_t saturated = 0;
  for (const double step : {1e-3, -3e-3}) {
    {
      // The law runs on with h clamped; the C must clamp on the same samples, to the same value.
      const Experiment exp = Step(step);
      const std::vector<TraceRow> rows = RunCpp(TruePlant(), tight, exp);
      CController c = PNEUTUNE_DSP_CONTROLLER(dsp_ppc_tight_d);
      const Replay r = ReplayThrough(c, exp, rows);
      EXPECT_EQ(r.u_differ + r.diag_differ, 0u) << "tight envelope: first difference at " << r.first;
      EXPECT_GT(r.clamped, 0u);
      std::printf(
          "ppc-smc, tight envelope %+g mm: %zu samples, u bit-equal at %zu, %zu clamped, %zu saturated\n",
          step * 1e3, r.samples, r.samples - r.u_differ, r.clamped, r.saturated);
    }
    const std::string mm = (step > 0 ? " +" : " ") + std::to_string(static_cast<int>(step * 1e3)) + " mm";
    ExpectBitEqual(("ppc-smc, ideal-valve copy" + mm).c_str(), PNEUTUNE_DSP_CONTROLLER(dsp_ppc_ideal_d),
                   TruePlant(), Gains("default-ppc-smc.json"), Step(step), nullptr, ideal);
    ExpectBitEqual(("ppc-smc, no anti-windup" + mm).c_str(), PNEUTUNE_DSP_CONTROLLER(dsp_ppc_naw_d),
                   TruePlant(), naw, Step(step), &saturated);
    ExpectBitEqual(("pi-d, ideal-valve copy" + mm).c_str(), PNEUTUNE_DSP_CONTROLLER(dsp_pid_ideal_d),
                   TruePlant(), Gains("start-pi-d.json"), Step(step), nullptr, ideal);
  }
  EXPECT_GT(saturated, 0u);  // the clip without the Newton search ran
}

// The closed loop of sim/closed_loop.cpp with the C controller in place of the C++ one: the same
// measurement (LVDT draw per sample, quantization), the same plant stepping and scoring.
struct CLoop {
  Metrics metrics;
  std::vector<double> u;
};

CLoop RunWithC(CController& c, const PlantParams<double>& plant, const PpcSmcGains& g, const Experiment& exp,
               const PlantParams<double>& model = Model()) {
  const PpcSmc<double> envelope(g, model, exp.dt, exp.step_time);  // for the envelope bounds only
  const Simulator<double> sim{Plant<double>(plant)};
  const Reference ref(exp);
  const std::size_t n = exp.Samples();
  MetricsAccumulator acc(exp.metrics, exp.step_time, static_cast<double>(n - 1) * exp.dt,
                         ref.Final() - ref.Initial(), true);
  GaussianNoise gauss(exp.seed);
  PlantState<double> x;
  x.y = ref.Initial();
  c.Reset(x.y);
  StepCoefficients<double> cache;
  std::size_t cursor = 0;
  CLoop out;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * exp.dt;
    const ReferenceValue rv = ref.At(t, cursor);
    const double y_meas = exp.lvdt_noise_rms > 0.0 ? x.y + exp.lvdt_noise_rms * gauss.Next() : x.y;
    const double u = c.Step(t, rv.r, rv.rd, rv.rdd, y_meas);
    const CController::Outputs o = c.Last();
    const EnvelopeValue<double> env = envelope.EnvelopeAt(t);
    MetricsSample ms;
    ms.t = t;
    ms.e = rv.r - x.y;
    ms.u = u;
    ms.saturated = o.saturated;
    ms.e_lo = -g.sigma_L * env.p;
    ms.e_hi = g.sigma_R * env.p;
    ms.clamped = o.clamped;
    acc.Add(ms);
    out.u.push_back(u);
    if (k + 1 == n) continue;
    EXPECT_TRUE(sim.Advance(x, u, exp.dt, cache)) << "plant diverged at t = " << t;
  }
  out.metrics = acc.Finish();
  return out;
}

// On the plant the copy assumes (Table 2): there the double loop settles inside the 2 % band
// (0.24 s for +1 mm); on the lab stage the model mismatch keeps it outside the band for the whole
// run, and a settling time of "never" compares nothing.
TEST(CController, FloatBuildClosesTheLoop) {
  const ControllerSpec spec = Gains("default-ppc-smc.json");
  const PpcSmcGains& g = std::get<PpcSmcGains>(spec.gains);
  for (const double step : {1e-3, -3e-3}) {
    const Experiment exp = Step(step);
    ASSERT_EQ(exp.lvdt_quantization, 0.0);
    ASSERT_EQ(exp.valve_noise_rms, 0.0);
    ASSERT_EQ(exp.metrics.signal, MetricsSignal::kTrue);
    VectorTrace trace;
    const ClosedLoopResult ref = RunClosedLoop(Model(), Model(), spec, exp, &trace);
    ASSERT_FALSE(ref.diverged) << ref.message;
    // The driver above is the closed loop: with the double C controller it scores exactly as it.
    CController cd = PNEUTUNE_DSP_CONTROLLER(dsp_ppc_d);
    const CLoop dbl = RunWithC(cd, Model(), g, exp);
    EXPECT_EQ(Bits(dbl.metrics.itae_m_s2), Bits(ref.metrics.itae_m_s2));
    EXPECT_EQ(dbl.metrics.settling_time_s, ref.metrics.settling_time_s);

    CController cf = PNEUTUNE_DSP_CONTROLLER(dsp_ppc_f);
    const CLoop flt = RunWithC(cf, Model(), g, exp);
    const Metrics& m = flt.metrics;
    const Metrics& d = ref.metrics;
    double du_loop = 0.0;
    for (std::size_t k = 0; k < flt.u.size(); ++k)
      du_loop = std::max(du_loop, std::abs(flt.u[k] - trace.rows[k].u));
    // The float controller on the double loop's own inputs, open loop: without the feedback that keeps
    // its model copy's y_n on the plant, the copy drifts from the double one.
    CController cr = PNEUTUNE_DSP_CONTROLLER(dsp_ppc_f);
    const Replay rep = ReplayThrough(cr, exp, trace.rows);
    std::printf(
        "float ppc-smc %+g mm: settling %.4f s (double %.4f s, %+.2f %%), ITAE %.6g m*s^2 (double %.6g, "
        "%+.3f %%), "
        "envelope %s (margin %.3g m), worst |du| float vs double: %.3g V closed loop, %.3g V (at t = %.4f s) "
        "on "
        "the double loop's inputs\n",
        step * 1e3, m.settling_time_s, d.settling_time_s,
        100.0 * (m.settling_time_s / d.settling_time_s - 1.0), m.itae_m_s2, d.itae_m_s2,
        100.0 * (m.itae_m_s2 / d.itae_m_s2 - 1.0), m.envelope_violated ? "violated" : "held",
        m.envelope_min_margin_m, du_loop, rep.max_abs_du, rep.t_max_abs_du);
    EXPECT_TRUE(d.settled);
    EXPECT_TRUE(m.settled);
    EXPECT_NEAR(m.settling_time_s, d.settling_time_s, 0.02 * d.settling_time_s);
    EXPECT_NEAR(m.itae_m_s2, d.itae_m_s2, 0.05 * d.itae_m_s2);
    EXPECT_FALSE(d.envelope_violated);
    EXPECT_FALSE(m.envelope_violated);
  }
}

// On the lab stage (a plant the Table 2 copy does not match) the loops settle only near the end, if
// at all: ITAE and the envelope are compared.
TEST(CController, FloatBuildOnTheLabStage) {
  const ControllerSpec spec = Gains("default-ppc-smc.json");
  const PpcSmcGains& g = std::get<PpcSmcGains>(spec.gains);
  for (const double step : {1e-3, -3e-3}) {
    const Experiment exp = Step(step);
    const ClosedLoopResult ref = RunClosedLoop(TruePlant(), Model(), spec, exp);
    ASSERT_FALSE(ref.diverged) << ref.message;
    CController cf = PNEUTUNE_DSP_CONTROLLER(dsp_ppc_f);
    const Metrics m = RunWithC(cf, TruePlant(), g, exp).metrics;
    std::printf(
        "float ppc-smc on the lab stage %+g mm: ITAE %.6g m*s^2 (double %.6g, %+.3f %%), envelope %s\n",
        step * 1e3, m.itae_m_s2, ref.metrics.itae_m_s2, 100.0 * (m.itae_m_s2 / ref.metrics.itae_m_s2 - 1.0),
        m.envelope_violated ? "violated" : "held");
    EXPECT_NEAR(m.itae_m_s2, ref.metrics.itae_m_s2, 0.05 * ref.metrics.itae_m_s2);
    EXPECT_FALSE(ref.metrics.envelope_violated);
    EXPECT_FALSE(m.envelope_violated);
  }
}

// A tuned PPC-SMC (tests/data/dsp/tuned-ppc-smc.json: `optimize --budget fast` on the fitted
// plant; g_d = 413 1/s^2 against the default's 100) in float, in closed loop on the fitted plant its
// copy assumes, at the tuned experiment (0.1 ms, the fit's 1.03 um LVDT noise, step at 1 s),
// against the double C++ loop: settling time within 2 %, ITAE within 5 %, the envelope held.
TEST(CController, TunedFloatBuildClosesTheLoop) {
  const GainsFile file = ReadGainsFile(DspData("tuned-ppc-smc.json"));
  const ControllerSpec& spec = file.spec;
  const PpcSmcGains& g = std::get<PpcSmcGains>(spec.gains);
  const PlantParams<double>& fitted = Fitted().params;
  for (const double step : {1e-3, -3e-3}) {
    Experiment exp = tune::TunedExperimentOf(file).experiment;
    exp.step = step;
    ASSERT_EQ(exp.step_time, 1.0);  // the envelope start the export wrote
    VectorTrace trace;
    const ClosedLoopResult ref = RunClosedLoop(fitted, fitted, spec, exp, &trace);
    ASSERT_FALSE(ref.diverged) << ref.message;
    // The double C is the C++ loop bit for bit on this copy too.
    CController cd = PNEUTUNE_DSP_CONTROLLER(dsp_ppc_tuned_d);
    const Replay bits = ReplayThrough(cd, exp, trace.rows);
    EXPECT_EQ(bits.u_differ + bits.diag_differ, 0u) << "tuned, double: first difference at " << bits.first;

    CController cf = PNEUTUNE_DSP_CONTROLLER(dsp_ppc_tuned_f);
    const CLoop flt = RunWithC(cf, fitted, g, exp, fitted);
    const Metrics& m = flt.metrics;
    const Metrics& d = ref.metrics;
    double du_loop = 0.0;
    for (std::size_t k = 0; k < flt.u.size(); ++k)
      du_loop = std::max(du_loop, std::abs(flt.u[k] - trace.rows[k].u));
    CController cr = PNEUTUNE_DSP_CONTROLLER(dsp_ppc_tuned_f);
    const Replay rep = ReplayThrough(cr, exp, trace.rows);
    // Why the open-loop replay drifts and the loop does not: fed a recorded y, two copies that
    // differ by d = y_n,f - y_n,d are driven apart by w = g_d*(r* - y + y_n), i.e. by g_d*d, through
    // the copy's filter and nominal model: (T_LPF*s + 1)(s^2 + a1*s + a2) = g_d, with a1 = f_s/m,
    // a2 = k/m, has the root rate > 0 (g_d > a2), and d grows as e^(rate*t) from the float roundings.
    // In the loop the stage's y follows y_n and closes the difference.
    const double a1 = g.f_s / fitted.stage.m, a2 = fitted.stage.k / fitted.stage.m;
    const auto excess = [&](double s) { return (g.T_LPF * s + 1.0) * (s * s + a1 * s + a2) - g.g_d; };
    double lo = 0.0, hi = 1e3;
    for (int i = 0; i < 200; ++i) (excess(0.5 * (lo + hi)) > 0.0 ? hi : lo) = 0.5 * (lo + hi);
    const double rate = 0.5 * (lo + hi);
    CController cg = PNEUTUNE_DSP_CONTROLLER(dsp_ppc_tuned_f);
    const Reference reference(exp);
    cg.Reset(reference.Initial());
    const std::size_t k0 = 4500, k1 = 9500;  // 0.45 s and 0.95 s: at rest, before the step
    double d0 = 0.0, d1 = 0.0;
    for (std::size_t k = 0; k <= k1; ++k) {
      const TraceRow& row = trace.rows[k];
      const ReferenceValue rv = reference.At(row.t);
      cg.Step(row.t, rv.r, rv.rd, rv.rdd, row.y_meas);
      if (k == k0) d0 = cg.Last().y_n - row.y_n;
      if (k == k1) d1 = cg.Last().y_n - row.y_n;
    }
    const double measured_rate = std::log(std::abs(d1 / d0)) / (static_cast<double>(k1 - k0) * exp.dt);
    std::printf(
        "open-loop copy difference: %.3g m at 0.45 s, %.3g m at 0.95 s: grows at %.2f 1/s (root %.2f 1/s)\n",
        d0, d1, measured_rate, rate);
    EXPECT_NEAR(measured_rate, rate, 0.05 * rate);
    std::printf(
        "tuned float ppc-smc %+g mm: settling %.4f s (double %.4f s, %+.2f %%), ITAE %.6g m*s^2 (double "
        "%.6g, %+.3f %%), envelope %s (margin %.3g m), worst |du| float vs double: %.3g V closed loop, "
        "%.3g V (at t = %.4f s) on the double loop's inputs\n",
        step * 1e3, m.settling_time_s, d.settling_time_s,
        100.0 * (m.settling_time_s / d.settling_time_s - 1.0), m.itae_m_s2, d.itae_m_s2,
        100.0 * (m.itae_m_s2 / d.itae_m_s2 - 1.0), m.envelope_violated ? "violated" : "held",
        m.envelope_min_margin_m, du_loop, rep.max_abs_du, rep.t_max_abs_du);
    EXPECT_TRUE(d.settled);
    EXPECT_TRUE(m.settled);
    EXPECT_NEAR(m.settling_time_s, d.settling_time_s, 0.02 * d.settling_time_s);
    EXPECT_NEAR(m.itae_m_s2, d.itae_m_s2, 0.05 * d.itae_m_s2);
    EXPECT_FALSE(d.envelope_violated);
    EXPECT_FALSE(m.envelope_violated);
  }
}

// Transcendental (libm) calls per step, counted by wrappers installed through the controller's
// PNEUTUNE_EXP ... macros, over the recorded loops. The bound is read off the code: per model-copy
// evaluation at most 2 sqrt (|v|, (|v|/vs)^(1/2)), 1 exp (Stribeck factor beyond the series),
// expm1 + exp + exp (film rate near rest, its decay) and 1 exp/expm1 (bristle lag), cbrt never
// (its argument is normal: |v| >= eps); 1 + 4 evaluations when the Newton search runs; the law adds
// exp (envelope), log (e~) and expm1 (f(t)).
TEST(CController, TranscendentalCallsPerStep) {
  struct Case {
    const char* name;
    CController c;
    void (*counts)(unsigned long*);
    const char* gains;
    double step;
    unsigned long bound;
  };
  Case cases[] = {
      {"ppc-smc", PNEUTUNE_DSP_CONTROLLER(dsp_ppc_count), dsp_ppc_count_counts, "default-ppc-smc.json", -3e-3,
       5 * 7 + 3},
      {"pi-d", PNEUTUNE_DSP_CONTROLLER(dsp_pid_count), dsp_pid_count_counts, "start-pi-d.json", 1e-3, 5 * 7},
      {"pdd2", PNEUTUNE_DSP_CONTROLLER(dsp_pdd2_count), dsp_pdd2_count_counts, "start-pdd2.json", 1e-3, 0},
  };
  for (Case& k : cases) {
    const Experiment exp = Step(k.step);
    const std::vector<TraceRow> rows = RunCpp(TruePlant(), Gains(k.gains), exp);
    const Reference ref(exp);
    k.c.Reset(ref.Initial());
    unsigned long before[5] = {0, 0, 0, 0, 0}, after[5];
    k.counts(before);
    unsigned long worst = 0, total = 0, by_fn[5] = {0, 0, 0, 0, 0};
    for (const TraceRow& row : rows) {
      const ReferenceValue rv = ref.At(row.t);
      k.c.Step(row.t, rv.r, rv.rd, rv.rdd, row.y_meas);
      k.counts(after);
      unsigned long n = 0;
      for (int i = 0; i < 5; ++i) {
        n += after[i] - before[i];
        by_fn[i] += after[i] - before[i];
        before[i] = after[i];
      }
      worst = std::max(worst, n);
      total += n;
    }
    const double per = static_cast<double>(total) / static_cast<double>(rows.size());
    std::printf(
        "%s %+g mm: libm calls per step: mean %.2f, worst %lu (exp %.2f, expm1 %.2f, log %.2f, sqrt %.2f, "
        "cbrt %.2f "
        "per step)\n",
        k.name, k.step * 1e3, per, worst, static_cast<double>(by_fn[0]) / static_cast<double>(rows.size()),
        static_cast<double>(by_fn[1]) / static_cast<double>(rows.size()),
        static_cast<double>(by_fn[2]) / static_cast<double>(rows.size()),
        static_cast<double>(by_fn[3]) / static_cast<double>(rows.size()),
        static_cast<double>(by_fn[4]) / static_cast<double>(rows.size()));
    EXPECT_LE(worst, k.bound) << k.name;
    EXPECT_EQ(by_fn[4], 0u) << k.name << ": the cube root fell back to libm";
  }
}

}  // namespace
}  // namespace pneutune
