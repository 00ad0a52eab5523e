// SPDX-License-Identifier: MIT
#include "pneutune/io/export_c_source.h"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <variant>

#include "dsp_templates.h"
#include "pneutune/control/pdd2.h"
#include "pneutune/control/pi_d.h"
#include "pneutune/control/ppc_smc.h"
#include "pneutune/io/atomic_file.h"
#include "pneutune/io/error.h"
#include "pneutune/io/json_fields.h"
#include "pneutune/model/cube_root.h"
#include "pneutune/model/plant_validity.h"

namespace pneutune {

namespace {

constexpr std::string_view kConfigMarker = "/* @PNEUTUNE_CONFIG@ */";
constexpr std::string_view kConstantsMarker = "/* @PNEUTUNE_CONSTANTS@ */";

// The nearest float, shortest digits, as a C float literal. Unlike CFloatLiteral a value that is
// subnormal or zero in float is accepted: the float build is not bit-equal anyway, and a tiny
// ZOH coefficient that flushes to zero there changes nothing a float can resolve.
std::string FloatLiteral(const std::string& name, double x) {
  const float f = static_cast<float>(x);
  if (!std::isfinite(f)) {
    throw InputError("--c-source: constant " + name + " = " + FormatDouble(x) + " has no finite float");
  }
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, f);
  std::string s(buf, r.ptr);
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s + "f";
}

// Collects the constants block of pneutune_controller.c.
class Constants {
 public:
  void Real(const std::string& name, double v, const std::string& why) {
    Comment(why);
    text_ += "static const real " + name + " = " + Lit(name, v) + ";\n";
  }
  template <typename V>
  void Array(const std::string& name, const V& values, int n, const std::string& why) {
    Comment(why);
    text_ += "static const real " + name + "[" + std::to_string(n) + "] = {";
    for (int i = 0; i < n; ++i) text_ += (i ? ", " : "") + Lit(name, values[i]);
    text_ += "};\n";
  }
  void Matrix3(const std::string& name, const Eigen::Matrix<double, 3, 3>& m, const std::string& why) {
    Comment(why);
    text_ += "static const real " + name + "[3][3] = {\n";
    for (int i = 0; i < 3; ++i) {
      text_ += "    {";
      for (int j = 0; j < 3; ++j) text_ += (j ? ", " : "") + Lit(name, m(i, j));
      text_ += i < 2 ? "},\n" : "}};\n";
    }
  }
  void Switch(const std::string& name, bool on, const std::string& why) {
    Comment(why);
    text_ += "#define " + name + (on ? " 1\n" : " 0\n");
  }
  const std::string& text() const { return text_; }

 private:
  void Comment(const std::string& why) { text_ += "// " + why + "\n"; }
  static std::string Lit(const std::string& name, double v) {
    if (!std::isfinite(v)) {
      throw InputError("--c-source: constant " + name + " = " + FormatDouble(v) + " is not finite");
    }
    return "PNEUTUNE_LIT(" + CDoubleLiteral(v) + ", " + FloatLiteral(name, v) + ")";
  }
  std::string text_;
};

// The inner loop's constants (coprime_inner_loop.h and its model copy), shared by PPC-SMC and PI-D.
void InnerLoopConstants(const CoprimeInnerLoop<double>& in, bool anti_windup, Constants& c) {
  const Plant<double>& plant = in.plant();
  const LuGreFilmFriction<double>& fr = plant.friction();
  const FrictionParams<double>& fp = plant.params().friction;
  const ValveParams<double>& vp = plant.params().valve;
  const ValveCoefficients<double>& vc = in.valve_coefficients();
  const FrictionStepCoefficients<double>& fc = in.friction_coefficients();
  c.Switch("PNEUTUNE_CTRL_ANTI_WINDUP", anti_windup,
           "anti-windup: the copy follows the clipped u (CoprimeOptions::anti_windup)");
  c.Switch("PNEUTUNE_CTRL_VALVE_IDEAL", vc.ideal, "the model copy's valve is ideal (T_air = 0)");
  c.Switch("PNEUTUNE_CTRL_N_IS_HALF", fr.n_is_half(),
           "Stribeck exponent n = 1/2: (|v|/vs)^n is a square root");
  c.Real("k_dt", fc.dt, "sample period dt [s]");
  c.Matrix3("k_full_phi", in.full().phi, "ZOH Phi of the nominal model [w~, x, x'] over dt (eqs. 14-15)");
  c.Array("k_full_gamma", in.full().gamma, 3, "ZOH Gamma over dt");
  const Eigen::Matrix<double, 1, 3> half_row = in.half().phi.row(2);
  c.Array("k_half_phi2", half_row, 3, "row x' of the ZOH Phi over dt/2 (the midpoint velocity)");
  c.Real("k_half_gamma2", in.half().gamma(2), "x' of the ZOH Gamma over dt/2");
  c.Real("k_a1", in.a1(), "a1 = f_s/m [1/s] (eq. 15)");
  c.Real("k_a2", in.a2(), "a2 = k/m [1/s^2] (eq. 15)");
  c.Real("k_g_d", in.options().g_d, "g_d of M(w) = w/g_d [1/s^2] (eq. 17)");
  c.Real("k_du_dw", in.du_dw(), "slope du/dw of the anti-windup Newton search [V*s^2/m]");
  c.Real("k_u_min", vp.u_min, "DAC lower limit [V]");
  c.Real("k_u_max", vp.u_max, "DAC upper limit [V]");
  c.Real("k_K_air", vp.K_air, "valve pressure gain K_air [Pa/V] (eq. 13)");
  c.Real("k_u_bias", vp.u_bias, "valve null offset u_bias [V]");
  if (!vc.ideal) {
    c.Real("k_valve_decay", vc.decay, "valve decay a = e^(-dt/T_air) over one sample");
    c.Real("k_input_gain", in.InputGain(), "(1 - a)*K_air, dp_k+1/du_k [Pa/V]");
  }
  c.Real("k_inertia", plant.Inertia(), "m + T [kg] (eq. 13)");
  c.Real("k_k", plant.params().stage.k, "spring constant k [N/m]");
  c.Real("k_four_S_d", plant.FourSd(), "4*S_d [m^2]");
  c.Real("k_sigma0", fp.sigma0, "bristle stiffness sigma0 [N/m]");
  c.Real("k_sigma1", fp.sigma1, "bristle damping sigma1 [N*s/m]");
  c.Real("k_sigma2", fp.sigma2, "viscous coefficient sigma2 [N*s/m]");
  c.Real("k_Fc", fp.Fc, "Coulomb force Fc [N]");
  c.Real("k_Fs", fp.Fs, "static force Fs [N]");
  c.Real("k_dF", fr.dF(), "Fs - Fc [N]");
  c.Real("k_eps2", fr.eps2(), "eps^2 of |v| = sqrt(v^2 + eps^2) [m^2/s^2]");
  c.Real("k_abs_shortcut", fr.abs_shortcut(), "2^27*eps: |v| itself above [m/s]");
  c.Real("k_inv_vs", fr.inv_vs(), "1/vs [s/m]");
  if (!fr.n_is_half()) c.Real("k_n", fp.n, "Stribeck exponent n [-]");
  c.Real("k_vb", fp.vb, "film saturation velocity vb [m/s]");
  c.Real("k_inv_vb", fr.inv_vb(), "1/vb [s/m]");
  c.Real("k_h_max", fr.h_max(), "1 - Fc/Fs, the film's steady thickness above vb [-]");
  c.Real("k_blend_cutoff", fr.blend_cutoff(), "8.5*v_zero: the rest rate's blend ends [m/s]");
  c.Real("k_blend_scale", fr.blend_scale(), "ln2/v_zero^2 [s^2/m^2]");
  c.Real("k_rate_0", fr.rate_0(), "1/tau_h0 [1/s]");
  c.Real("k_log_ratio_p", fr.log_ratio_p(), "ln(tau_h0/tau_hp)");
  c.Real("k_log_ratio_n", fr.log_ratio_n(), "ln(tau_h0/tau_hn)");
  c.Real("k_film_half_p", fc.film_half_p, "e^(-dt/(2*tau_hp)): half-step film decay while thickening");
  c.Real("k_film_half_n", fc.film_half_n, "e^(-dt/(2*tau_hn)): half-step film decay while thinning");
  c.Real("k_neg_half_dt", -0.5 * fc.dt, "-dt/2 [s]");
  c.Real("k_inv_sigma0_dt", fc.inv_sigma0_dt, "1/(sigma0*dt) [m/(N*s)]");
  c.Array("k_cbrt_poly", kCubeRootPolynomial, 6, "cube root: the degree-5 polynomial of cbrt(m) on [1, 2]");
  const double pow2[3] = {1.0, 2.0, 4.0};
  c.Array("k_pow2", pow2, 3, "cube root: 2^r");
  c.Array("k_cbrt_pow2", kCubeRootOfPow2, 3, "cube root: 2^(r/3)");
}

void DiffConstants(const PseudoDifferentiator<double>& d, Constants& c) {
  c.Real("k_c_keep", d.c_keep(), "pseudo-differentiator (Tustin): (1 - h_d*dt/2)/(1 + h_d*dt/2)");
  c.Real("k_c_in", d.c_in(), "pseudo-differentiator (Tustin): (h_d*dt/2)/(1 + h_d*dt/2)");
  c.Real("k_h_d", d.h_d(), "pseudo-differentiator cut-off h_d [rad/s]");
}

std::string Replace(std::string text, std::string_view marker, const std::string& with) {
  const std::size_t at = text.find(marker);
  if (at == std::string::npos) throw std::logic_error("embedded C template without its marker");
  return text.replace(at, marker.size(), with);
}

std::string Provenance(const ExportProvenance& prov, const CSourceOptions& opt, std::string_view controller) {
  auto line = [](const std::string& s) { return "// " + s + "\n"; };
  std::string s = line("Generated by " + prov.tool_version + " export --c-source, " + prov.date_utc + ":");
  s += line("controller " + std::string(controller) + ", gains " + prov.source + " (SHA-256 " +
            prov.source_sha256 + "),");
  s += line("model copy " + prov.model + " (SHA-256 " + prov.model_sha256 + "),");
  s +=
      line("dt " + FormatDouble(opt.dt) + " s" + (prov.dt_source.empty() ? "" : " (" + prov.dt_source + ")") +
           (controller == "ppc-smc" ? ", envelope start " + FormatDouble(opt.t_envelope) + " s" : "") + ".");
  // Paths and names come from the command line: nothing in them may end the comment.
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const unsigned char ch = static_cast<unsigned char>(s[i]);
    if ((ch < 0x20 && ch != '\n') || ch > 0x7e) {
      out += '?';
    } else if (s[i] == '\\') {
      out += '/';  // a backslash before the newline would continue the // comment
    } else {
      out += s[i];
    }
  }
  return out;
}

}  // namespace

CSource MakeControllerCSource(const ControllerSpec& spec, const PlantParams<double>& model,
                              const ExportProvenance& prov, const CSourceOptions& opt) {
  if (!(std::isfinite(opt.dt) && opt.dt > 0.0)) {
    throw InputError("--c-source: expected a sample period dt > 0 [s], got " + FormatDouble(opt.dt));
  }
  if (!std::isfinite(opt.t_envelope)) {
    throw InputError("--c-source: expected a finite envelope start [s], got " + FormatDouble(opt.t_envelope));
  }
  if (const GainsProblem gp = CheckGains(spec); !gp.ok()) {
    throw InputError("--c-source: invalid gains: " + gp.key + ": expected " + gp.expected);
  }
  if (const PlantProblem pp = CheckPlant(model); !pp.ok()) {
    throw InputError("--c-source: invalid model copy: " + pp.key + ": expected " + pp.expected);
  }
  const ControllerKind kind = spec.kind();
  Constants c;
  std::visit(
      [&](const auto& g) {
        using G = std::decay_t<decltype(g)>;
        if constexpr (std::is_same_v<G, PpcSmcGains>) {
          const PpcSmc<double> ctrl(g, model, opt.dt, opt.t_envelope);
          InnerLoopConstants(ctrl.inner(), g.anti_windup, c);
          DiffConstants(ctrl.differentiator(), c);
          const double margin = kPpcClampFraction * (g.sigma_L + g.sigma_R);
          const double sum = g.sigma_L + g.sigma_R;
          c.Real("k_t_envelope", ctrl.t_envelope(), "default start of the envelope p(t), t_envelope [s]");
          c.Real("k_p0", g.p0, "initial envelope width p0 [m] (eq. 5)");
          c.Real("k_p_inf", g.p_inf, "final envelope width p_inf [m] (eq. 5)");
          c.Real("k_p0_minus_p_inf", g.p0 - g.p_inf, "p0 - p_inf [m]");
          c.Real("k_lambda", g.lambda, "envelope decay rate lambda [1/s]");
          c.Real("k_lambda_sq", g.lambda * g.lambda, "lambda^2 [1/s^2]");
          c.Real("k_h_lo", -g.sigma_L + margin, "lower clamp of h = e/p, just inside -sigma_L (eq. 23)");
          c.Real("k_h_hi", g.sigma_R - margin, "upper clamp of h = e/p, just inside sigma_R (eq. 23)");
          c.Real("k_sigma_L", g.sigma_L, "lower envelope fraction sigma_L [-] (eq. 6)");
          c.Real("k_sigma_R", g.sigma_R, "upper envelope fraction sigma_R [-] (eq. 6)");
          c.Real("k_half_sigma_sum", 0.5 * sum, "(sigma_L + sigma_R)/2");
          c.Real("k_sigma_L_minus_R", g.sigma_L - g.sigma_R, "sigma_L - sigma_R");
          c.Real("k_K", g.K, "slope K of s = de~/dt + K*e~ [1/s] (eq. 24)");
          c.Real("k_T_LPF", g.T_LPF, "filter time constant T_LPF of f(t) [s] (eqs. 14, 22)");
          c.Real("k_g_s", g.g_s, "lower bound g_s of f(t) [1/s^2] (eq. 35)");
          c.Real("k_b0", g.b0, "boundary layer b0 of sat(s/b0) [1/s] (eq. 41)");
          c.Real("k_rdd_max", g.RddMaxSi(), "bound on |r''| [m/s^2] (eq. 40)");
          c.Real("k_reach", g.ReachSi(), "reaching term, the '+1' of eq. (40) [m/s^2]");
        } else if constexpr (std::is_same_v<G, PiDGains>) {
          const PiD<double> ctrl(g, model, opt.dt);
          InnerLoopConstants(ctrl.inner(), g.anti_windup, c);
          DiffConstants(ctrl.differentiator(), c);
          c.Real("k_Kp", g.Kp, "proportional gain Kp [-]");
          c.Real("k_Ki_dt", g.Ki * ctrl.dt(), "Ki*dt [-]");
          c.Real("k_Kd", g.Kd, "derivative gain on the output Kd [s]");
        } else {
          const PdD2<double> ctrl(g, model, opt.dt);
          const StateVariableFilter2<double>& f = ctrl.filter();
          c.Real("k_m11", f.m11(), "state-variable filter (Tustin): M11");
          c.Real("k_m12", f.m12(), "state-variable filter: M12");
          c.Real("k_m21", f.m21(), "state-variable filter: M21");
          c.Real("k_m22", f.m22(), "state-variable filter: M22");
          c.Real("k_g1", f.g1(), "state-variable filter: g1");
          c.Real("k_g2", f.g2(), "state-variable filter: g2");
          c.Real("k_w_sq", f.omega() * f.omega(), "omega^2 [rad^2/s^2]");
          c.Real("k_two_w", 2.0 * f.omega(), "2*omega [rad/s]");
          c.Real("k_Kp", g.Kp, "proportional gain Kp [V/m]");
          c.Real("k_Kd", g.Kd, "derivative gain Kd [V*s/m]");
          c.Real("k_Kdd", g.Kdd, "second-derivative gain Kdd [V*s^2/m]");
          c.Real("k_u_min", ctrl.u_min(), "DAC lower limit [V]");
          c.Real("k_u_max", ctrl.u_max(), "DAC upper limit [V]");
        }
      },
      spec.gains);

  const std::string_view name = ControllerKindName(kind);
  const std::string prov_text = Provenance(prov, opt, name);
  std::string config = prov_text;
  config +=
      "#define PNEUTUNE_CTRL_PPC_SMC " + std::string(kind == ControllerKind::kPpcSmc ? "1" : "0") + "\n";
  config += "#define PNEUTUNE_CTRL_PI_D " + std::string(kind == ControllerKind::kPiD ? "1" : "0") + "\n";
  config += "#define PNEUTUNE_CTRL_PDD2 " + std::string(kind == ControllerKind::kPdD2 ? "1" : "0") + "\n";
  config += "// The sample period [s] the constants were computed for: call pneutune_ctrl_step at 1/dt.\n";
  config += "#define PNEUTUNE_CTRL_DT_S " + CDoubleLiteral(opt.dt);
  if (opt.single_precision) {
    config += "\n// Exported with --float: float unless the build defines PNEUTUNE_SINGLE_PRECISION 0.\n";
    config += "#ifndef PNEUTUNE_SINGLE_PRECISION\n#define PNEUTUNE_SINGLE_PRECISION 1\n#endif";
  }
  CSource out;
  out.header = Replace(detail::kDspHeaderTemplate, kConfigMarker, config);
  out.source = Replace(detail::kDspSourceTemplate, kConstantsMarker, prov_text + c.text());
  return out;
}

std::string ControllerHeaderPath(const std::string& dir) {
  return (std::filesystem::path(dir) / "pneutune_controller.h").string();
}
std::string ControllerSourcePath(const std::string& dir) {
  return (std::filesystem::path(dir) / "pneutune_controller.c").string();
}

void WriteControllerCSource(const std::string& dir, const CSource& files, const std::string& flag) {
  std::error_code ec;
  if (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec)) {
    throw InputError(flag + " " + dir + ": exists and is not a folder");
  }
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError(flag + " " + dir + ": cannot create the folder: " + ec.message());
  WriteFileAtomic(ControllerHeaderPath(dir), files.header);
  WriteFileAtomic(ControllerSourcePath(dir), files.source);
}

}  // namespace pneutune
