// SPDX-License-Identifier: MIT
#pragma once
// The exported C controllers that tests/CMakeLists.txt builds (dsp_<case>_<variant>: d = double,
// f = float, count = double with counted libm calls), as seen from C++.

#include <cstddef>
#include <cstdint>
#include <vector>

#define PNEUTUNE_DSP_CASE(name)                                                             \
  std::size_t name##_size(void);                                                            \
  void name##_reset_d(void* c, double y0);                                                  \
  double name##_step_d(void* c, double t, double r, double r_dot, double r_ddot, double y); \
  void name##_outputs(const void* c, double out[6]);

extern "C" {
PNEUTUNE_DSP_CASE(dsp_ppc_d)
PNEUTUNE_DSP_CASE(dsp_ppc_f)
PNEUTUNE_DSP_CASE(dsp_ppc_count)
PNEUTUNE_DSP_CASE(dsp_pid_d)
PNEUTUNE_DSP_CASE(dsp_pid_f)
PNEUTUNE_DSP_CASE(dsp_pid_count)
PNEUTUNE_DSP_CASE(dsp_pdd2_d)
PNEUTUNE_DSP_CASE(dsp_pdd2_f)
PNEUTUNE_DSP_CASE(dsp_pdd2_count)
PNEUTUNE_DSP_CASE(dsp_ppc_ideal_d)
PNEUTUNE_DSP_CASE(dsp_ppc_naw_d)
PNEUTUNE_DSP_CASE(dsp_ppc_tight_d)
PNEUTUNE_DSP_CASE(dsp_pid_ideal_d)
PNEUTUNE_DSP_CASE(dsp_ppc_fit_d)
PNEUTUNE_DSP_CASE(dsp_ppc_tuned_d)
PNEUTUNE_DSP_CASE(dsp_ppc_tuned_f)
void dsp_ppc_count_counts(unsigned long out[5]);
void dsp_pid_count_counts(unsigned long out[5]);
void dsp_pdd2_count_counts(unsigned long out[5]);
}

namespace pneutune::dsp_test {

/// One exported controller and its caller-owned state.
class CController {
 public:
  using Size = std::size_t (*)();
  using Reset_ = void (*)(void*, double);
  using Step_ = double (*)(void*, double, double, double, double, double);
  using Outputs_ = void (*)(const void*, double*);
  CController(Size size, Reset_ reset, Step_ step, Outputs_ outputs)
      : reset_d(reset), step_d(step), outputs_d(outputs), storage(size() / sizeof(std::max_align_t) + 1) {}

  void* state() { return storage.data(); }
  void Reset(double y0) { reset_d(state(), y0); }
  double Step(double t, double r, double rd, double rdd, double y) {
    return step_d(state(), t, r, rd, rdd, y);
  }
  struct Outputs {
    double u_demand, r_star, y_n, s;
    bool saturated, clamped;
  };
  Outputs Last() {
    double o[6];
    outputs_d(state(), o);
    return {o[0], o[1], o[2], o[3], o[4] != 0.0, o[5] != 0.0};
  }

 private:
  Reset_ reset_d;
  Step_ step_d;
  Outputs_ outputs_d;
  std::vector<std::max_align_t> storage;  // the C struct, aligned as malloc would give it
};

#define PNEUTUNE_DSP_CONTROLLER(name) \
  ::pneutune::dsp_test::CController(name##_size, name##_reset_d, name##_step_d, name##_outputs)

}  // namespace pneutune::dsp_test
