// SPDX-License-Identifier: MIT
#pragma once
// Replaying a controller along a log recorded on the stage: the controller of a gains file is
// reset at rest at the log's first y and fed the logged reference and the logged y sample by
// sample; its u is compared with the logged u. Because the controller sees exactly what the
// deployed one saw (the measured y, not a simulated one), the two commands agree to rounding when
// the deployed controller is the tuned one, and part at the first sample where they do not.
//
// The tolerance of the comparison is derived, not chosen:
//  * printing: a logged u is only known to half a unit in its last printed digit. The digits are
//    inferred from the values as read (InferPrintedResolution): a value's shortest decimal form
//    (at most 15 significant digits, so that a unit conversion's rounding is not taken for digits)
//    ends at a place value; the log's printing is "N significant digits, never finer than place
//    P", N the most digits and P the finest place any value shows. Trailing zeros the file may
//    print are invisible here, so the inferred resolution is never finer than the true one.
//  * DAC quantization, when stated (half a step).
//  * float firmware: measured on the log itself (FloatBound).

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pneutune/control/gains.h"
#include "pneutune/model/plant_params.h"

namespace pneutune::tune {

/// The arithmetic the deployed controller runs in.
enum class FirmwarePrecision { kDouble, kFloat };

/// "double", "float".
std::string_view FirmwarePrecisionName(FirmwarePrecision p);

/// Most significant digits the resolution inference reads from a value: 15 decimal digits always
/// survive a round trip through a double, so a unit conversion (mV → V → mV) cannot add digits.
inline constexpr int kMaxInferredDigits = 15;

/// How a logged column was printed, inferred from its values (in the log's own unit).
struct PrintedResolution {
  int significant_digits = 0;  ///< most significant digits any value shows (≤ kMaxInferredDigits)
  double finest_place = 0.0;   ///< finest place value of a last digit any value shows (0: all values 0)
  /// The place value of the last printed digit of `v` (same unit): the place of its
  /// significant_digits-th digit, never finer than finest_place. 0 when nothing is known.
  double At(double v) const;
};

/// Infers the printing of `values` (in the unit they were written in). Non-finite values are skipped.
PrintedResolution InferPrintedResolution(std::span<const double> values);

/// What the controller sees at each sample: the controller's clock (seconds since it was reset),
/// the reference and its derivatives, the measured y. All of equal length ≥ 1. The controller is
/// reset at rest at y_rest.
struct ReplayInputs {
  std::span<const double> t, r, rd, rdd, y;
  double y_rest = 0.0;
};

/// The replayed controller's outputs, one per sample up to `samples`.
struct ControllerReplay {
  std::vector<double> u, e_lo, e_hi;
  std::vector<char> saturated, clamped;
  std::size_t samples = 0;  ///< samples with a finite output (all of them when ok)
  bool ok = true;           ///< false: the output was not finite at sample `samples`
  std::string message;      ///< why, when not ok
};

/// Replays the controller of `spec` with its model copy on `model`, discretized for sample period
/// `dt` [s], envelope (PPC-SMC) starting at controller time `t_envelope` [s], in the arithmetic of
/// `precision` (float: the same C++ controller instantiated in single precision). Never throws on
/// numerics: a non-finite output stops the replay with ok = false.
ControllerReplay ReplayController(const ControllerSpec& spec, const PlantParams<double>& model, double dt,
                                  double t_envelope, const ReplayInputs& in, FirmwarePrecision precision);

/// Factor on the measured float-vs-double difference in FloatBound: a float firmware orders its
/// operations differently from the C++ controller in float, which moves its rounding by a small
/// factor, not by orders of magnitude.
inline constexpr double kFloatSafetyFactor = 4.0;

/// The float bound [V], measured: kFloatSafetyFactor × the largest |u_float − u_double| of the
/// two replays, plus one float rounding (2⁻²⁴ relative) of the largest |u_double| (the firmware's
/// final u is a float). Over the samples both replays cover.
double FloatBound(const ControllerReplay& as_double, const ControllerReplay& as_float);

/// The tolerance of the comparison at each sample, and where it comes from.
struct UTolerance {
  PrintedResolution printed;  ///< of the logged u, in the log's unit
  double u_scale = 1.0;       ///< log unit → V
  std::string unit = "V";     ///< the log's unit of u
  double quantization = 0.0;  ///< stated DAC step [V]; half of it is allowed
  double float_bound = 0.0;   ///< [V] (0 for a double firmware)
  /// Tolerance [V] at a logged u [V]: half the printed place + half the DAC step + the float bound
  /// + 4 double ulps of |u| (the decimal-to-binary conversion of the logged value).
  double At(double u_logged) const;
};

/// The logged u against the replayed u.
struct UComparison {
  std::size_t samples = 0;     ///< samples compared
  double max_abs_du = 0.0;     ///< [V]
  std::size_t max_index = 0;   ///< where max_abs_du is
  double tolerance_min = 0.0;  ///< smallest and largest per-sample tolerance over the log [V]
  double tolerance_max = 0.0;
  bool differs = false;          ///< some |Δu| exceeds its tolerance, or the replay stopped
  std::size_t first_index = 0;   ///< first such sample
  double first_t = 0.0;          ///< its time in the log [s]
  double first_abs_du = 0.0;     ///< its |Δu| [V] (0 when the replay stopped there)
  double first_tolerance = 0.0;  ///< its tolerance [V]
  double first_u_logged = 0.0, first_u_replayed = 0.0;  ///< [V]
  bool replay_stopped = false;                          ///< the difference is the replay stopping
};

/// Compares `u_logged` (times `t`) with `replay` under `tol`. The replay's stopping sample counts
/// as the first difference.
UComparison CompareU(std::span<const double> t, std::span<const double> u_logged,
                     const ControllerReplay& replay, const UTolerance& tol);

}  // namespace pneutune::tune
