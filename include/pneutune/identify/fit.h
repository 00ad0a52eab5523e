// SPDX-License-Identifier: MIT
#pragma once
// Output-error identification of the plant from one or many logs (Ceres, automatic
// differentiation through the simulator).
//
// Method (src/identify/fit.cpp says where the reasoning behind each part is):
// - Multiple shooting. Each log is cut into segments of `segment_length`; every segment starts
//   from its own state block and the end of one segment is tied to the start of the next by
//   weighted continuity residuals. A replay of 3 s of logged u through a stage that integrates
//   velocity drifts away from the log for small parameter errors; segments keep every
//   trajectory near the data, so the cost is smooth in the parameters; at convergence the
//   continuity defects are ~1 % of the noise. The segment states' remaining freedom costs
//   precision (2–5× the single-shooting standard errors on closed-loop logs), which a last
//   refit with stiffer continuity recovers (continuity_tightening.h).
// - Staged fitting: valve, viscous and Coulomb parameters first, then the presliding stiffness,
//   then the Stribeck drop ΔF, then vs and n, then the film dynamics (only the stages whose
//   parameters are free run).
// - Pole-swap restart: with Table 2 the valve pole T_air and the mechanical pole (m+T)/σ2
//   nearly coincide and swapping them fits almost as well; the first stage and the last are
//   re-run from the mirrored point and the lower cost wins (the report says when the two are too
//   close to tell).
// - Covariance: the inverse of the information matrix of the free parameters with the segment
//   states eliminated (the θ block of (JᵀJ)⁻¹), whose near-null directions also name the
//   parameters that these logs cannot determine.

#include <iosfwd>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "pneutune/identify/free_parameters.h"
#include "pneutune/identify/output_error_cost.h"
#include "pneutune/io/log_csv.h"
#include "pneutune/model/plant_params.h"
#include "pneutune/sim/simulator.h"

namespace pneutune {

/// How the first segment of each log starts.
enum class InitialState {
  kAuto,  ///< per log: kRest when its first samples show no motion, kFree otherwise (log_condition.h)
  kRest,  ///< at rest, valve settled on u_0, bristles carrying the force; y_0 and p_0 are fitted
  kFree,  ///< y, v, p fitted (z, h at their sliding values): for logs cut from a moving run
};

enum class FitStrategy { kStaged, kDirect };

/// What the residuals measure.
enum class FitMethod {
  kOutputError,   ///< simulated minus logged position (multiple shooting): the default
  kInverseModel,  ///< force balance along the filtered measured motion (IDIM; inverse_model_cost.h)
};

/// Everything that controls a fit. Validate() throws InputError naming the option.
struct FitOptions {
  std::vector<std::string> free = DefaultFreeKeys();  ///< canonical or user keys ("Fs" = "dF")
  BoundMap bounds;                                    ///< physical bounds by key (NaN = default side)
  double segment_length = 0.25;                       ///< multiple-shooting segment [s]; 0 = single shooting
  int decimation = 1;  ///< y residual at every k-th sample (every sample is simulated)
  RobustLoss loss = RobustLoss::kNone;
  double loss_scale = 5e-6;        ///< robust-loss threshold [m]
  double y_scale = 1e-6;           ///< residual unit [m] (numerical scaling only)
  double continuity_weight = 1.0;  ///< continuity stiffness, × sqrt(residuals per segment)
  InitialState initial_state = InitialState::kAuto;
  FitStrategy strategy = FitStrategy::kStaged;  ///< output error only (inverse model: one stage)
  FitMethod method = FitMethod::kOutputError;
  double idim_cutoff_hz = 0.0;  ///< inverse model: position filter f_c [Hz]; 0 = min(100 Hz, f_s/10)
  double force_scale = 1.0;     ///< inverse model: residual unit [N] (numerical scaling only)
  bool pole_swap_restart = true;
  /// Design starts scored before the first stage (multi_start.h); the best one that beats the
  /// start is raced against it through the first stage. 0 = only the start (and the pole swap).
  int design_starts = 16;
  int max_iterations = 100;  ///< per stage
  double function_tolerance = 1e-10;
  double gradient_tolerance = 1e-10;
  double parameter_tolerance = 1e-9;
  int num_threads = 1;
  bool numeric_diff = false;      ///< central differences instead of Jets (benchmark comparison only)
  double velocity_window = 2e-3;  ///< half-width of the local line fit for segment start velocities [s]
  double min_fit_percent = 50.0;  ///< a log fitted worse than this makes the fit fail
  /// The verdict "ok" needs every log's free-run RMS within this factor of its floor, the floor
  /// being sqrt(σ̂_noise² + model_floor²) (σ̂_noise from the log itself, log_condition.h).
  double max_floor_ratio = 1.5;
  /// Accuracy of the simulator itself over a few seconds [m] (7 nm over a 3 s run at 0.1 ms,
  /// integrator.h), so that a noise-free log does not demand more than the integrator can give.
  double model_floor = 1e-8;
  double undetermined_rel_error =
      0.5;  ///< standard error of θ above which a parameter counts as not determined
  SimOptions sim;
  std::ostream* progress = nullptr;  ///< per-iteration lines (cost, gradient norm, time)

  void Validate() const;
  /// Canonical free keys (validated).
  std::vector<std::string> CanonicalFree() const;
};

/// One fitted parameter.
struct ParameterEstimate {
  std::string key;                        ///< canonical ("dF" for Fs − Fc)
  double initial = 0.0;                   ///< starting value [SI]
  double value = 0.0;                     ///< estimate [SI]
  double std_error = 0.0;                 ///< NaN when not determined
  double ci_lower = 0.0, ci_upper = 0.0;  ///< 95 % interval (log-parameterized: exp(θ ± 1.96 σθ))
  std::string at_bound;                   ///< "", "lower" or "upper"
  bool determined = true;
  std::string note;  ///< why not determined
};

/// How one end of a profile-likelihood interval came out (profile_likelihood.h).
enum class ProfileEndStatus {
  kNotComputed,   ///< not asked for, or the fit failed
  kFound,         ///< the profile cost rises by Δ·s² at `value`
  kOpenAtBound,   ///< the parameter's bound is reached with the rise still below Δ·s²: no end
  kNotConverged,  ///< a refit on this side stopped at its iteration budget or failed: no end
  kNotReached,    ///< the refit budget of this side ran out before the end was pinned: no end
};

/// One end of a profile-likelihood interval.
struct ProfileEnd {
  ProfileEndStatus status = ProfileEndStatus::kNotComputed;
  double value =
      std::numeric_limits<double>::quiet_NaN();  ///< [SI]: the end (kFound) or the bound (kOpenAtBound)
  /// (profile cost − optimum cost)/s² at the last point tried on this side (Δ = 1.9207 at an end).
  double rise = std::numeric_limits<double>::quiet_NaN();
  double last_tried = std::numeric_limits<double>::quiet_NaN();  ///< [SI] that point
  int refits = 0;
  std::string note;  ///< why there is no end (status other than kFound)
};

/// The profile-likelihood interval of one free parameter: the other free parameters and the
/// start states re-optimized at every trial value.
struct ParameterProfile {
  std::string key;  ///< canonical
  ProfileEnd lower, upper;
  double seconds = 0.0;
};

/// ½·χ²₁(0.95): the rise of the profile cost at a 95 % profile-interval end, in units of s².
inline constexpr double kProfileDelta = 1.9207;

/// `fit --profile`: which parameters were profiled, at what cost.
struct ProfileSummary {
  bool ran = false;
  double delta = kProfileDelta;  ///< the cost rise at an end, in units of s²
  double optimum_cost = 0.0;     ///< the cost the rises are measured from (½Σr², residual units²)
  double s2 = 0.0;               ///< the residual variance of the standard errors [residual units²]
  int refits = 0;
  int max_refit_iterations = 0;
  double seconds = 0.0;
  std::vector<ParameterProfile> parameters;
  std::vector<std::string> notes;
};

/// The tool's verdict on a fit that ran. kOk only if every stage converged, every log is
/// explained to its noise floor (FitOptions::max_floor_ratio), no parameter sits at a bound and
/// at least one parameter is determined.
enum class FitVerdict {
  kOk,          ///< the result can be used as it is
  kNotTrusted,  ///< written, but `problems` says why it cannot be taken at face value
  kFailed,      ///< a log is not followed at all (min_fit_percent) or the fit broke down
};

/// Score of one log under a parameter set.
struct LogFitStats {
  std::string path;
  std::string sha256;  ///< filled by the caller (the CLI hashes the file)
  std::size_t samples = 0;
  double duration = 0.0;              ///< [s]
  double median_dt = 0.0;             ///< median sample interval [s]: the DSP's sample period
  double fit_percent = 0.0;           ///< NRMSE fit of the free-run replay from the fitted initial state
  double fit_percent_segments = 0.0;  ///< NRMSE fit of the multiple-shooting segments
  double rms = 0.0;                   ///< residual RMS of the free run [m]
  double rms_segments = 0.0;          ///< residual RMS of the segments [m]
  double max_defect_y = 0.0;          ///< largest y continuity defect between segments [m]
  bool free_run_ok = true;
  double noise_floor = 0.0;  ///< σ̂ of the log's measurement noise [m] (log_condition.h)
  double floor_ratio = 0.0;  ///< rms / sqrt(noise_floor² + model_floor²): 1 = explained to the noise
  bool starts_at_rest = true;
  std::string start;  ///< how the log starts ("at rest", "in motion at ...") and how it was handled
  std::string message;
  std::vector<double> y_free, y_segments;  ///< simulated y per sample (NaN after a divergence)
};

struct StageSummary {
  std::string name;
  std::vector<std::string> keys;
  int iterations = 0;
  double initial_cost = 0.0, final_cost = 0.0, seconds = 0.0;
  std::string termination;
};

/// How the inverse-model fit prepared one log (what --idim-cutoff and the sample rate gave).
struct InverseModelLogSummary {
  std::string name;
  double sample_rate_hz = 0.0, cutoff_hz = 0.0, residual_cutoff_hz = 0.0;
  int decimation = 1;
  std::size_t edge = 0, residuals = 0;
};

/// What the design-start screening found (multi_start.h).
struct StartScreen {
  int screened = 0;         ///< design points scored
  double start_cost = 0.0;  ///< Σr² of the user's start with model start states
  double best_cost = 0.0;   ///< the best design point's (NaN: none beat the start)
  bool raced = false;       ///< the best was run through the first stage
  double raced_cost = 0.0;  ///< its cost after that stage
  bool taken = false;       ///< and it won
};

struct FitResult {
  bool ok = false;  ///< the fit ran and follows every log (verdict kOk or kNotTrusted)
  FitVerdict verdict = FitVerdict::kFailed;
  std::vector<std::string> problems;  ///< why the verdict is not kOk, one line each
  std::vector<std::string> advice;    ///< what to try, one line each
  /// Where the Jacobian's standard errors cannot be taken at face value (misfit above the floor,
  /// parameters at bounds, strong correlations), one line each.
  std::vector<std::string> interval_caveats;
  std::string message;  ///< why the fit failed (ok = false) or a one-line summary
  PlantParams<double> initial, params;
  std::vector<std::string> free;
  std::vector<ParameterEstimate> estimates;
  std::vector<std::vector<double>> correlation;  ///< over `free`
  std::vector<std::string> undetermined;
  bool covariance_ok = false;
  std::string covariance_note;
  double sigma_hat = 0.0;  ///< residual standard deviation from the data [m; N for the inverse model]
  std::vector<LogFitStats> logs;
  std::vector<LogFitStats> validation;
  std::vector<StageSummary> stages;
  int iterations = 0;
  double seconds = 0.0;
  double cost = 0.0;  ///< final Ceres cost ½Σr² (residuals in y_scale, or force_scale, units)
  std::string termination;
  StartScreen start_screen;
  bool pole_swap_tried = false, pole_swap_taken = false, pole_swap_ambiguous = false;
  double pole_swap_cost = 0.0, primary_cost = 0.0;
  std::vector<std::string> warnings;                  ///< warnings only
  std::vector<std::string> notes;                     ///< other remarks (files written, ...)
  std::vector<InverseModelLogSummary> inverse_model;  ///< --method idim: one per log
  ProfileSummary profile;                             ///< --profile (profile_likelihood.h)
  FitOptions options;
};

/// Sets verdict, problems, advice and interval_caveats of a result whose logs, estimates,
/// stages and options are filled (fit_verdict.cpp).
void JudgeFit(FitResult& r);

/// "ok", "NOT TRUSTED" or "FAILED".
const char* VerdictName(FitVerdict v);

/// Fits the free parameters of `init` to the logs. Throws InputError for invalid options or
/// unusable logs (too short, u constant, y never moving, too few samples left by the decimation:
/// the message names the log). A fit that runs but does not explain the data returns ok = false
/// with the reason in `message`.
FitResult Fit(const std::vector<LogData>& logs, const PlantParams<double>& init, const FitOptions& options);

/// Scores a held-out log under fixed parameters: the segment states (and the initial state) are
/// fitted, the parameters are not. Throws InputError for an unusable log.
LogFitStats ScoreLog(const LogData& log, const PlantParams<double>& params, const FitOptions& options);

/// NRMSE fit [%]: 100·(1 − ‖y − ŷ‖/‖y − mean(y)‖). NaN if ŷ has a non-finite entry, or if y is
/// constant: its deviation from its mean no larger than the rounding of the mean.
double FitPercent(const std::vector<double>& y, const std::vector<double>& y_hat);

/// The printed report (parameters, intervals, correlation, bounds, identifiability, logs).
std::string FormatFitReport(const FitResult& r);

/// The plant file's "fit" section (docs/file-formats.md). `tool` names the program and version.
nlohmann::json FitSectionJson(const FitResult& r, const std::string& tool);

}  // namespace pneutune
