// SPDX-License-Identifier: MIT
// The inverse-model (IDIM) fit: its zero-phase filter, its residual's derivatives, and parameter
// recovery from synthetic logs of the simulator (the EMPS real-data case is in emps_fit_test.cpp).

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <set>
#include <vector>

#include "pneutune/identify/butterworth.h"
#include "pneutune/identify/fit.h"
#include "pneutune/identify/inverse_model_cost.h"
#include "pneutune/io/error.h"
#include "synthetic_logs.h"

namespace pneutune {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(Butterworth, MagnitudeIsButterworth) {
  // Bilinear transform with prewarping maps f_c exactly: |H(f_c)| = 1/√2, and the fourth-order
  // Butterworth magnitude 1/sqrt(1 + (Ω/Ω_c)^8) holds in the prewarped frequency Ω = tan(π f/f_s).
  const double fs = 1000.0, fc = 100.0;
  const ButterworthLowPass lp(fc, fs);
  EXPECT_NEAR(lp.Magnitude(0.0, fs), 1.0, 1e-14);
  EXPECT_NEAR(lp.Magnitude(fc, fs), 1.0 / std::sqrt(2.0), 1e-14);
  for (double f : {10.0, 40.0, 150.0, 300.0}) {
    const double r = std::tan(kPi * f / fs) / std::tan(kPi * fc / fs);
    EXPECT_NEAR(lp.Magnitude(f, fs), 1.0 / std::sqrt(1.0 + std::pow(r, 8)), 1e-12) << f;
  }
  EXPECT_THROW(ButterworthLowPass(500.0, 1000.0), std::invalid_argument);
  EXPECT_THROW(ButterworthLowPass(0.0, 1000.0), std::invalid_argument);
}

TEST(Butterworth, FiltFiltIsZeroPhaseWithGainSquared) {
  const double fs = 1000.0, fc = 50.0;
  const ButterworthLowPass lp(fc, fs);
  // A constant passes unchanged from the first sample (each pass starts in its steady state).
  const std::vector<double> c(500, 3.25);
  for (double v : lp.FiltFilt(std::span<const double>(c))) EXPECT_NEAR(v, 3.25, 1e-13);
  // A sine at f: forward-backward multiplies it by |H(f)|² with no shift. Away from the ends
  // (the start-up transient decays like the filter's slowest pole, e^(−ζω t) with ζω ≈ 0.38·2π·f_c:
  // below 1e-12 after 0.2 s), the output is |H|²·x to rounding.
  for (double f : {5.0, 50.0, 120.0}) {
    std::vector<double> x(4000);
    for (std::size_t k = 0; k < x.size(); ++k) x[k] = std::sin(2 * kPi * f * static_cast<double>(k) / fs);
    const std::vector<double> y = lp.FiltFilt(std::span<const double>(x));
    const double g = lp.Magnitude(f, fs) * lp.Magnitude(f, fs);
    double err = 0;
    for (std::size_t k = 300; k + 300 < x.size(); ++k) err = std::max(err, std::abs(y[k] - g * x[k]));
    EXPECT_LT(err, 1e-9) << "f = " << f << " Hz";
  }
}

TEST(Butterworth, JetsCarryTheFilteredDerivative) {
  // The filter is linear: filtering x + ε·w gives filt(x) + ε·filt(w).
  const ButterworthLowPass lp(30.0, 1000.0);
  std::vector<double> x(300), w(300);
  std::vector<ceres::Jet<double, 1>> xj(300);
  for (std::size_t k = 0; k < x.size(); ++k) {
    x[k] = std::cos(0.05 * static_cast<double>(k)) + (k > 100 ? 1.0 : 0.0);
    w[k] = std::sin(0.02 * static_cast<double>(k) * static_cast<double>(k % 7));
    xj[k] = ceres::Jet<double, 1>(x[k]);
    xj[k].v[0] = w[k];
  }
  const auto fx = lp.FiltFilt(std::span<const double>(x));
  const auto fw = lp.FiltFilt(std::span<const double>(w));
  const auto fj = lp.FiltFilt(std::span<const ceres::Jet<double, 1>>(xj));
  for (std::size_t k = 0; k < x.size(); ++k) {
    EXPECT_NEAR(fj[k].a, fx[k], 1e-13);
    EXPECT_NEAR(fj[k].v[0], fw[k], 1e-13);
  }
}

LogData GoldenOpenLoop(double step, double noise, unsigned seed) {
  return testing::OpenLoopStepLog(testing::GoldenTruth(), step, 3.0, 1e-4, noise, seed, "golden");
}

TEST(InverseModelCost, JetJacobianMatchesCentralDifferences) {
  // Closed-loop log from a cold start, so that every parameter and both start entries act.
  const PlantParams<double> truth = testing::GoldenTruth();
  const LogData log = testing::ClosedLoopLog(truth, 2e-3, 1.6, 1e-4, 0.0, 3, "cl");
  InverseModelConfig ic;
  ic.cutoff_hz = 100.0;
  const auto data = std::make_shared<const InverseModelData>(PrepareInverseModelData(log, "cl", ic));
  PlantParams<double> at = truth;
  at.friction.sigma1 = 0.02;
  at.stage.k = 5.0;
  const std::vector<std::string> keys = {"m", "sigma0", "sigma1", "sigma2", "Fc",    "dF",     "vs",
                                         "n", "vb",     "tau_hp", "T_air",  "K_air", "u_bias", "k"};
  const std::vector<FreeParameter> set = MakeFreeSet(keys, at, {});
  const InverseModelResidual r(at, set, data, 1.0, InverseModelResidual::StartUnit(at));
  std::vector<double> theta(set.size(), 0.0);
  std::array<double, 2> start = r.DefaultStart(at);
  start[0] *= 0.7;  // not settled: the valve charges during the log
  const auto cost = MakeInverseModelCost(r);
  const int nr = cost->num_residuals(), nt = static_cast<int>(set.size());
  std::vector<double> res(static_cast<std::size_t>(nr)), jt(static_cast<std::size_t>(nr * nt)),
      js(static_cast<std::size_t>(nr * 2));
  const double* params[] = {theta.data(), start.data()};
  double* jac[] = {jt.data(), js.data()};
  ASSERT_TRUE(cost->Evaluate(params, res.data(), jac));
  double max_r = 0;
  for (double v : res) max_r = std::max(max_r, std::abs(v));
  // Central differences with δ = 1e-5 in θ (an e-fold fraction or a scale unit; at 1e-6 and 1e-7
  // the difference to the Jets grew as 1/δ, i.e. round-off, and at 1e-4 as δ²): truncation
  // δ²·|r'''|/6, bounded by 1e-5 of the column's largest entry (room for the stiff bristle
  // terms' large third derivatives), plus round-off ~ε·max|r|/δ per rounding that differs
  // between the two evaluations; the two filter passes accumulate ~100 of those per residual.
  const double delta = 1e-5;
  auto column_check = [&](double* x, int i, const double* jac_col, int stride, const std::string& name) {
    std::vector<double> rp(res.size()), rm(res.size());
    const double keep = x[i];
    x[i] = keep + delta;
    ASSERT_TRUE(cost->Evaluate(params, rp.data(), nullptr));
    x[i] = keep - delta;
    ASSERT_TRUE(cost->Evaluate(params, rm.data(), nullptr));
    x[i] = keep;
    double scale = 0, worst = 0;
    for (int k = 0; k < nr; ++k) scale = std::max(scale, std::abs(jac_col[k * stride]));
    for (int k = 0; k < nr; ++k) {
      const double fd = (rp[static_cast<std::size_t>(k)] - rm[static_cast<std::size_t>(k)]) / (2 * delta);
      worst = std::max(worst, std::abs(fd - jac_col[k * stride]));
    }
    EXPECT_GT(scale, 0.0) << name << " has no effect on the residuals";
    EXPECT_LE(worst, 1e-5 * scale + 100 * 2.2e-16 * max_r / delta)
        << name << ": max |AD − FD| " << worst << " vs column max " << scale;
  };
  for (int i = 0; i < nt; ++i)
    column_check(theta.data(), i, jt.data() + i, nt, keys[static_cast<std::size_t>(i)]);
  column_check(start.data(), 0, js.data(), 2, "p0");
  column_check(start.data(), 1, js.data() + 1, 2, "z0");

  // No free parameters (scoring, the ScoreLog path): one block, the start; its Jacobian is the
  // same as above, and a null Jacobian pointer for it is allowed.
  const InverseModelResidual r0(at, {}, data, 1.0, InverseModelResidual::StartUnit(at));
  const auto cost0 = MakeInverseModelCost(r0);
  ASSERT_EQ(cost0->parameter_block_sizes().size(), 1u);
  std::vector<double> res0(res.size()), js0(js.size());
  const double* params0[] = {start.data()};
  double* jac0[] = {js0.data()};
  ASSERT_TRUE(cost0->Evaluate(params0, res0.data(), jac0));
  for (std::size_t k = 0; k < res.size(); ++k) EXPECT_EQ(res0[k], res[k]);
  for (std::size_t k = 0; k < js.size(); ++k) EXPECT_NEAR(js0[k], js[k], 1e-12 * (1 + std::abs(js[k])));
  double* jac_null[] = {nullptr};
  EXPECT_TRUE(cost0->Evaluate(params0, res0.data(), jac_null));
}

TEST(InverseModelCost, PreparationErrorsNameTheLog) {
  const LogData log = GoldenOpenLoop(3e-3, 0.0, 1);
  InverseModelConfig ic;
  ic.cutoff_hz = 6000.0;  // above f_s/2 = 5 kHz
  try {
    PrepareInverseModelData(log, "golden.csv", ic);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("golden.csv"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--idim-cutoff"), std::string::npos) << e.what();
  }
  // Irregular sampling is found from the time stamps (one interval 5 % long), not from a flag.
  LogData irregular = log;
  for (std::size_t k = 1000; k < irregular.t.size(); ++k) irregular.t[k] += 5e-6;
  try {
    PrepareInverseModelData(irregular, "jitter.csv", {});
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("jitter.csv: --method idim needs uniformly sampled logs"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("t = 0.0999"), std::string::npos) << e.what();
  }
  LogData short_log = log;
  short_log.t.resize(400);
  short_log.u.resize(400);
  short_log.y.resize(400);
  ic.cutoff_hz = 20.0;  // edges of 3/(0.4·20 Hz) = 0.375 s at each end of a 0.04 s log
  try {
    PrepareInverseModelData(short_log, "short.csv", ic);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("short.csv: too short"), std::string::npos) << e.what();
  }
  // A cut-off so low that the decimation and the edges exceed the log: "too short", no overflow.
  ic.cutoff_hz = 1e-9;
  EXPECT_THROW(PrepareInverseModelData(log, "x", ic), InputError);
  // Automatic cut-off: min(100 Hz, f_s/10); residuals every ⌊f_s/f_c⌋ samples.
  const InverseModelData d = PrepareInverseModelData(log, "x", {});
  EXPECT_DOUBLE_EQ(d.cutoff_hz, 100.0);
  EXPECT_DOUBLE_EQ(d.residual_cutoff_hz, 40.0);
  EXPECT_EQ(d.decimation, 100);
  EXPECT_EQ(d.edge, static_cast<std::size_t>(std::ceil(3.0 * d.sample_rate_hz / 40.0)));  // 3 periods of f_r
  EXPECT_NEAR(d.sample_rate_hz, 1e4, 1e-6);
}

FitOptions InverseOptions() {
  FitOptions o;
  o.method = FitMethod::kInverseModel;
  return o;
}

TEST(InverseModelFit, RecoversGoldenParametersFromNoiseFreeLogs) {
  // Noise-free open-loop logs: the force balance holds exactly along the data up to the filters'
  // in-band mismatch (|1 − |H(f_r)|²| = (0.4)⁸ = 6.5e-4 of the inertial force at f_r, less below)
  // and central differences (O(dt²)); a 0.5 % tolerance leaves a wide margin on that
  // (measured: < 0.01 %). Coulomb friction is the exception: it switches within a presliding
  // travel Fc/σ0 = 27 µm, i.e. within milliseconds at the probing pulses' speeds, faster than the
  // residual filter (f_r = 40 Hz), and the filtered balance then compares F(H·v) with H·F(v),
  // which differ by up to 2·Fc over each switch. Switches fill ~1 % of these logs: 1 %
  // (measured 0.72 %).
  const PlantParams<double> truth = testing::GoldenTruth();
  const std::vector<LogData> logs = {GoldenOpenLoop(5e-3, 0.0, 1), GoldenOpenLoop(-3e-3, 0.0, 2),
                                     GoldenOpenLoop(8e-3, 0.0, 3)};
  FitOptions o = InverseOptions();
  o.free = {"sigma0", "sigma2", "Fc", "T_air", "K_air", "u_bias"};
  const FitResult r = Fit(logs, PlantParams<double>{}, o);
  ASSERT_TRUE(r.ok) << r.message << "\n" << FormatFitReport(r);
  EXPECT_EQ(r.options.method, FitMethod::kInverseModel);
  EXPECT_EQ(r.stages.front().name, "inverse model");
  EXPECT_TRUE(r.pole_swap_tried);  // the linear part has the mirrored zero too (inverse_model.cpp)
  EXPECT_FALSE(r.pole_swap_taken);
  EXPECT_NEAR(r.params.friction.sigma2 / truth.friction.sigma2, 1.0, 5e-3);
  EXPECT_NEAR(r.params.friction.Fc / truth.friction.Fc, 1.0, 1e-2);
  EXPECT_NEAR(r.params.valve.T_air / truth.valve.T_air, 1.0, 5e-3);
  EXPECT_NEAR(r.params.valve.K_air / truth.valve.K_air, 1.0, 5e-3);
  EXPECT_NEAR(r.params.valve.u_bias, truth.valve.u_bias, 5e-3 * std::abs(truth.valve.u_bias));
  EXPECT_NEAR(r.params.friction.sigma0 / truth.friction.sigma0, 1.0, 2e-2);
  for (const auto& l : r.logs) EXPECT_GT(l.fit_percent, 99.5) << l.path;
  const nlohmann::json j = FitSectionJson(r, "test");
  EXPECT_EQ(j.at("method"), "inverse-model");
  EXPECT_TRUE(j.contains("residual_sigma_N"));
}

TEST(InverseModelFit, ColdValveStartIsAbsorbedByTheStartBlock) {
  // Closed-loop logs begin with the valve discharged (p = 0) while the controller already
  // commands u_bias ≠ 0: the pressure charges with T_air. The fitted start block takes p_0; with
  // p_0 pinned at the settled value the force error e^(−t/T_air)·4·S_d·K_air·u_bias would bias
  // the valve parameters (measured before the start block existed: −13 % on T_air, K_air).
  // The default free set: these PID logs dwell in presliding (integral action against stiction),
  // where σ0 and the Stribeck terms carry the force, so holding them at Table 2 (23 % off) would
  // bias everything else (measured: −25 % on σ2 and K_air); freed, the fit is exact.
  PlantParams<double> truth = testing::GoldenTruth();
  truth.valve.u_bias = 0.02;
  const std::vector<LogData> logs = {testing::ClosedLoopLog(truth, 2e-3, 3.0, 1e-4, 0.0, 5, "a"),
                                     testing::ClosedLoopLog(truth, -4e-3, 3.0, 1e-4, 0.0, 6, "b")};
  FitOptions o = InverseOptions();
  const FitResult r = Fit(logs, PlantParams<double>{}, o);
  ASSERT_TRUE(r.ok) << r.message << "\n" << FormatFitReport(r);
  EXPECT_NEAR(r.params.valve.T_air / truth.valve.T_air, 1.0, 5e-3);
  EXPECT_NEAR(r.params.valve.K_air / truth.valve.K_air, 1.0, 5e-3);
  EXPECT_NEAR(r.params.friction.sigma2 / truth.friction.sigma2, 1.0, 5e-3);
  EXPECT_NEAR(r.params.valve.u_bias / truth.valve.u_bias, 1.0, 5e-3);
}

TEST(InverseModelFit, NoisyLogsWithinTheirStandardErrorsOrTheDocumentedBias) {
  // 1 µm LVDT noise at 10 kHz: the velocity and acceleration regressors carry noise, which
  // biases an equation-error fit (errors in variables); at f_c = 30 Hz the noise in v̂ is
  // ≈ σ_y·2π·f_c·sqrt(f_c/f_s)·… ≈ 0.02 mm/s, small next to the 10–50 mm/s of the steps. The fit
  // must land within 4 standard errors or 3 % of the truth on the well-determined parameters
  // (measured: σ2 +0.6 %, Fc +1.6 %, T_air +0.7 %, K_air +0.8 %, σ0 +1.0 %, u_bias +0.06 %: the
  // bias, not the standard errors, sets the spread; output error gets within 0.15 %).
  const PlantParams<double> truth = testing::GoldenTruth();
  const std::vector<LogData> logs = {GoldenOpenLoop(5e-3, 1e-6, 1), GoldenOpenLoop(-3e-3, 1e-6, 2),
                                     GoldenOpenLoop(8e-3, 1e-6, 3)};
  FitOptions o = InverseOptions();
  o.idim_cutoff_hz = 30.0;
  const FitResult r = Fit(logs, PlantParams<double>{}, o);
  ASSERT_TRUE(r.ok) << r.message << "\n" << FormatFitReport(r);
  std::set<std::string> checked;
  for (const ParameterEstimate& e : r.estimates) {
    // Skipped: what the report marks as undetermined, or at a bound (vs runs to its lower bound
    // here: a Stribeck drop below 1e-5 m/s imitates the noise-driven force at rest).
    if (!e.determined || !e.at_bound.empty()) continue;
    const double t = FreeKeyValue(truth, e.key);
    const double tol = std::max(4.0 * e.std_error, 0.03 * std::abs(t));
    EXPECT_NEAR(e.value, t, tol) << e.key << " std. error " << e.std_error;
    checked.insert(e.key);
  }
  for (const char* key : {"sigma0", "sigma2", "Fc", "T_air", "K_air", "u_bias"}) {
    EXPECT_TRUE(checked.count(key)) << key << " was not checked (undetermined or at a bound)\n"
                                    << FormatFitReport(r);
  }
}

TEST(InverseModelFit, OptionsThatDoNotApplyAreRejected) {
  const std::vector<LogData> logs = {GoldenOpenLoop(3e-3, 0.0, 1)};
  FitOptions o = InverseOptions();
  o.loss = RobustLoss::kHuber;
  EXPECT_THROW(Fit(logs, PlantParams<double>{}, o), InputError);
  o = InverseOptions();
  o.numeric_diff = true;
  EXPECT_THROW(Fit(logs, PlantParams<double>{}, o), InputError);
  o = InverseOptions();
  o.idim_cutoff_hz = -1.0;
  EXPECT_THROW(Fit(logs, PlantParams<double>{}, o), InputError);
  FitOptions oe;  // output error with an inverse-model option
  oe.idim_cutoff_hz = 50.0;
  EXPECT_THROW(Fit(logs, PlantParams<double>{}, oe), InputError);
}

}  // namespace
}  // namespace pneutune
