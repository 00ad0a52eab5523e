// SPDX-License-Identifier: MIT
// Real data: the EMPS benchmark (Janot, Gautier, Brunot 2019), an electro-mechanical positioning
// stage with friction at 1 kHz in closed loop. The stage is expressed as a plant with an ideal
// actuator (T_air = 0, 4·S_d·K_air = gtau = 35.15 N/V), k = 0 and Fs = Fc (ΔF held at 0, so the
// Stribeck term vanishes); sigma0 = 1e7 N/m makes presliding negligible (2 µm). m, sigma2 (the
// benchmark's Fv), Fc and u_bias = −offset/gtau are fitted on the training file, which starts
// in motion (initial state "free").
//
// Reference: the published IDIM-LS (inverse model, equation error) M = 95.11 kg, Fv = 203.5 N·s/m,
// Fc = 20.39 N, offset = −3.16 N. Measured here (see the report of issue 4): the output-error fit
// gives M within 1 %, but Fv ≈ −7 %, Fc ≈ +8 %, offset ≈ +11 %. That is the model, not the
// estimator: the symmetric Coulomb+viscous line does not fit this stage's friction curve
// (the benchmark's own asymmetric model has Fv+ = 167, Fv− = 240 N·s/m), so where the line is
// anchored depends on how samples are weighted. IDIM-LS itself, redone on the same file and
// restricted to |q̇| ≥ 0.05 m/s, moves to Fv = 190.3 (−6.5 %), Fc = 21.88 (+7.3 %) and
// offset = −4.03 N (+27 %); output error weights the long constant-speed runs (where position
// errors accumulate) in the same way. The friction force at the typical speed, Fv·0.1 m/s + Fc,
// is what the data pin down, and it agrees with IDIM to < 1 %.
//
// The published numbers are an *equation-error* result, and `--method idim` (the inverse-model
// fit: force balance along the zero-phase-filtered measured motion, the benchmark's own
// processing with f_c = 100 Hz) reproduces them within 3 % — InverseModelReproducesPublishedIdimLs.

#include <gtest/gtest.h>

#include <filesystem>

#include "pneutune/identify/fit.h"
#include "pneutune/io/log_csv.h"
#include "pneutune/io/params_json.h"

namespace pneutune {
namespace {

constexpr double kGtau = 35.15065188248547;  // N/V, stored in the .mat files
// Shipped with the repository (data/benchmarks/emps/README.md: source, licence, columns).
const std::string kDir = PNEUTUNE_SOURCE_DIR "/data/benchmarks/emps";

FitOptions EmpsOptions() {
  FitOptions o;
  o.free = {"m", "sigma2", "Fc", "u_bias"};
  o.initial_state = InitialState::kFree;  // the log starts at 7 mm/s
  // Independent 0.25 s segments (prediction horizon 0.25 s): over 25 s of open-loop replay of a
  // closed-loop run the model error (±1 mm, friction shape) would otherwise dominate as drift.
  o.segment_length = 0.25;
  o.continuity_weight = 1e-3;
  // 1 ms samples, one sub-step each. 1.001e-3 rather than 1e-3: the time stamps jitter by 2e-8 s
  // around 1 ms and Simulator::Advance would split a 1.00002 ms interval into two sub-steps.
  // SubSteppingCopesWith1msSamples bounds the error of this step.
  o.sim.max_step = 1.001e-3;
  o.y_scale = 1e-6;
  return o;
}

TEST(EmpsFit, SubSteppingCopesWith1msSamples) {
  const LogData log =
      ReadLogCsv(kDir + "/emps_train_DATA_EMPS.csv", ColumnMap::Parse("t=t_s,u=vir_V,y=qm_m"));
  PlantParams<double> p = ReadPlantFile(PNEUTUNE_SOURCE_DIR "/data/plants/emps-init.json").params;
  p.stage.m = 95.1089;
  p.friction.sigma2 = 203.5034;
  p.friction.Fc = p.friction.Fs = 20.3935;
  p.valve.u_bias = 3.1648 / kGtau;
  const Plant<double> plant(p);
  auto replay = [&](double max_step) {
    SimOptions o;
    o.max_step = max_step;
    const Simulator<double> sim(plant, o);
    std::vector<double> y(5001);
    const SimStatus st =
        sim.Replay(SlidingState(plant, log.y[0], 0.007, 0.0), std::span<const double>(log.t).subspan(0, 5001),
                   std::span<const double>(log.u).subspan(0, 5001),
                   [&](std::size_t k, const PlantState<double>& x) { y[k] = x.y; });
    EXPECT_TRUE(st.ok) << st.message;
    return y;
  };
  const auto coarse = replay(1.001e-3), fine = replay(1e-5);
  double d = 0;
  for (std::size_t k = 0; k < coarse.size(); ++k) d = std::max(d, std::abs(coarse[k] - fine[k]));
  // 5 s of open-loop replay through velocity reversals at up to 0.13 m/s: one 1 ms step per
  // sample stays within 20 µm of a 10 µs reference (measured 9 µm), below the 30 µm RMS misfit of
  // the model on these data, so it does not bias the fit.
  EXPECT_LT(d, 2e-5);
}

TEST(EmpsFit, TrainingFileAgainstPublishedIdimLs) {
  const ColumnMap cols = ColumnMap::Parse("t=t_s,u=vir_V,y=qm_m");
  const std::string train = kDir + "/emps_train_DATA_EMPS.csv",
                    pulses = kDir + "/emps_test_DATA_EMPS_PULSES.csv";
  ASSERT_TRUE(std::filesystem::exists(train)) << "EMPS training file missing: " << train;
  ASSERT_TRUE(std::filesystem::exists(pulses)) << "EMPS validation file missing: " << pulses;
  const std::vector<LogData> logs = {ReadLogCsv(train, cols)};
  const PlantParams<double> init = ReadPlantFile(PNEUTUNE_SOURCE_DIR "/data/plants/emps-init.json").params;
  ASSERT_EQ(init.valve.T_air, 0.0);
  ASSERT_EQ(init.friction.Fs, init.friction.Fc);
  EXPECT_NEAR(4.0 * init.stage.S_d * init.valve.K_air, kGtau, 1e-12);
  const FitOptions opt = EmpsOptions();
  const FitResult r = Fit(logs, init, opt);
  ASSERT_TRUE(r.ok) << r.message << "\n" << FormatFitReport(r);
  std::printf("%s", FormatFitReport(r).c_str());

  const double M = r.params.stage.m, Fv = r.params.friction.sigma2, Fc = r.params.friction.Fc;
  const double offset = -kGtau * r.params.valve.u_bias;  // m·a = gtau·(u + u_bias) − … = gtau·u − offset − …
  std::printf(
      "EMPS: M %.3f kg (%+.2f %%), Fv %.2f N·s/m (%+.2f %%), Fc %.3f N (%+.2f %%), offset %.3f N (%+.2f "
      "%%)\n",
      M, 100 * (M / 95.1089 - 1), Fv, 100 * (Fv / 203.5034 - 1), Fc, 100 * (Fc / 20.3935 - 1), offset,
      100 * (offset / -3.1648 - 1));
  EXPECT_EQ(r.params.friction.Fs, r.params.friction.Fc);  // ΔF stayed tied at 0
  EXPECT_NEAR(M / 95.1089, 1.0, 0.03);                    // acceptance: 3 %
  // The friction force at 0.1 m/s (the typical speed of the runs): within 3 % of IDIM-LS.
  EXPECT_NEAR((Fv * 0.1 + Fc) / (203.5034 * 0.1 + 20.3935), 1.0, 0.03);
  // Fv, Fc, offset separately: within the spread that sample weighting alone causes in IDIM-LS
  // on these data (see the top of this file: 6.5 %, 7.3 %, 27 %), rounded up to 10 %, 10 %, 30 %.
  EXPECT_NEAR(Fv / 203.5034, 1.0, 0.10);
  EXPECT_NEAR(Fc / 20.3935, 1.0, 0.10);
  EXPECT_NEAR(offset / -3.1648, 1.0, 0.30);
  EXPECT_LT(offset, 0.0);  // the sign maps through u_bias = −offset/gtau

  // Cross-test on the pulses file (parameters fixed): the segments follow it to within the
  // training misfit; the 25 s free-run replay drifts (open loop around an integrator) but stays
  // above 80 %.
  const LogFitStats v = ScoreLog(ReadLogCsv(pulses, cols), r.params, opt);
  std::printf("EMPS validation (pulses): free-run fit %.2f %%, segment fit %.3f %%, segment RMS %.3g m\n",
              v.fit_percent, v.fit_percent_segments, v.rms_segments);
  EXPECT_GT(v.fit_percent_segments, 99.5);
  EXPECT_GT(v.fit_percent, 80.0);
}

TEST(EmpsFit, InverseModelReproducesPublishedIdimLs) {
  const ColumnMap cols = ColumnMap::Parse("t=t_s,u=vir_V,y=qm_m");
  const std::vector<LogData> logs = {ReadLogCsv(kDir + "/emps_train_DATA_EMPS.csv", cols)};
  const PlantParams<double> init = ReadPlantFile(PNEUTUNE_SOURCE_DIR "/data/plants/emps-init.json").params;
  FitOptions opt = EmpsOptions();  // the segment settings only score the fit (fit %)
  opt.method = FitMethod::kInverseModel;
  const FitResult r = Fit(logs, init, opt);
  ASSERT_TRUE(r.ok) << r.message << "\n" << FormatFitReport(r);
  const double M = r.params.stage.m, Fv = r.params.friction.sigma2, Fc = r.params.friction.Fc;
  const double offset = -kGtau * r.params.valve.u_bias;
  std::printf(
      "EMPS (inverse model): M %.3f kg (%+.2f %%), Fv %.2f (%+.2f %%), Fc %.3f (%+.2f %%), offset %.3f "
      "(%+.2f %%)\n",
      M, 100 * (M / 95.1089 - 1), Fv, 100 * (Fv / 203.5034 - 1), Fc, 100 * (Fc / 20.3935 - 1), offset,
      100 * (offset / -3.1648 - 1));
  // Acceptance (issue 4): all four within 3 % of the published IDIM-LS values. Measured: M −0.09 %,
  // Fv +1.85 %, Fc −1.32 %, offset +0.27 %; the rest is the decimation filter (Butterworth here,
  // MATLAB's Chebyshev there) and LuGre's 2 µm presliding in place of sign(q̇).
  EXPECT_NEAR(M / 95.1089, 1.0, 0.03);
  EXPECT_NEAR(Fv / 203.5034, 1.0, 0.03);
  EXPECT_NEAR(Fc / 20.3935, 1.0, 0.03);
  EXPECT_NEAR(offset / -3.1648, 1.0, 0.03);
  // (Residual σ: 2.07 N here, after the 40 Hz force-error filter; the published 2.18 N error std
  // is taken after MATLAB's decimation filter, a comparable but not identical quantity.)
  std::printf("EMPS (inverse model): residual sigma %.3f N\n", r.sigma_hat);
  // Standard errors of the same order as the published ones (0.11 kg, 1.15 N·s/m, 0.10 N).
  for (const ParameterEstimate& e : r.estimates) EXPECT_TRUE(e.determined) << e.key;
  // Cross-test on the pulses file with these parameters (measured: free run 90.4 %, segments 99.94 %).
  const LogFitStats v = ScoreLog(ReadLogCsv(kDir + "/emps_test_DATA_EMPS_PULSES.csv", cols), r.params, opt);
  std::printf(
      "EMPS validation (pulses, inverse-model parameters): free-run fit %.2f %%, segment fit %.3f %%\n",
      v.fit_percent, v.fit_percent_segments);
  EXPECT_GT(v.fit_percent_segments, 99.5);
  EXPECT_GT(v.fit_percent, 80.0);
}

}  // namespace
}  // namespace pneutune
