// SPDX-License-Identifier: MIT
#pragma once
// The controller itself as C99 for the DSP firmware (`pneutune-tune export --c-source DIR`):
// pneutune_controller.h (the interface, pneutune_ctrl_reset / pneutune_ctrl_step) and
// pneutune_controller.c (the per-sample arithmetic). The arithmetic is the hand-written C of
// src/io/dsp/, embedded at build time, in the operation order of the C++ templates; every constant
// it needs is taken from the C++ controller object built for the gain set, the model copy and the
// sample period (ZOH matrices, valve and friction step coefficients, filter coefficients, ...) and
// written with round-trip digits. So the double build returns the C++ controller's u bit for bit
// (tests/dsp), and a change to either side that breaks that fails the tests.

#include <string>

#include "pneutune/control/gains.h"
#include "pneutune/io/export_header.h"
#include "pneutune/model/plant_params.h"

namespace pneutune {

struct CSourceOptions {
  double dt = 1e-4;               ///< sample period the controller runs at [s]
  double t_envelope = 1.0;        ///< PPC-SMC: when p(t) starts decaying, in the step's time [s]
  bool single_precision = false;  ///< float unless the build defines PNEUTUNE_SINGLE_PRECISION (else double)
};

struct CSource {
  std::string header;  ///< pneutune_controller.h
  std::string source;  ///< pneutune_controller.c
};

/// The two files for `spec` with the model copy `model`. Throws InputError if the gains or the
/// model are invalid, dt or t_envelope is not finite (dt > 0), or a constant has no finite float.
CSource MakeControllerCSource(const ControllerSpec& spec, const PlantParams<double>& model,
                              const ExportProvenance& prov, const CSourceOptions& opt);

/// Writes pneutune_controller.h and .c into the existing directory `dir` (atomically, each).
/// Throws InputError naming `flag` if `dir` is not a directory.
void WriteControllerCSource(const std::string& dir, const CSource& files,
                            const std::string& flag = "--c-source");

/// The paths WriteControllerCSource writes.
std::string ControllerHeaderPath(const std::string& dir);
std::string ControllerSourcePath(const std::string& dir);

}  // namespace pneutune
