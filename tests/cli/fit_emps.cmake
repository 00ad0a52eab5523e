# SPDX-License-Identifier: MIT
# Real data (issue 4 acceptance): the EMPS benchmark training file, fitted from
# data/plants/emps-init.json, scored on the pulses file:
#   pneutune-identify fit [--method idim] --plant data/plants/emps-init.json --log emps_train_DATA_EMPS.csv \
#       --columns t=t_s,u=vir_V,y=qm_m --travel 0.3 --free m,sigma2,Fc,u_bias --initial-state free \
#       --segment 0.25 --continuity-weight 1e-3 --max-step 1.001e-3 \
#       --validate emps_test_DATA_EMPS_PULSES.csv --out emps-fit.json
# The data ship in data/benchmarks/emps (README there: source, licence, columns). Published IDIM-LS:
# M = 95.11 kg, Fv = 203.5 N·s/m, Fc = 20.39 N, offset = −3.16 N (u_bias = −offset/gtau =
# +0.0900 V). tests/identify/emps_fit_test.cpp explains why the output-error Fv, Fc, offset differ
# from IDIM by up to ~10 % while M and the friction force at 0.1 m/s agree within 3 %; the same
# command with --method idim (an equation-error fit, as the published one) must reach all four
# within 3 %.
cmake_minimum_required(VERSION 3.22)
foreach(var IDENTIFY SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "fit_emps.cmake: -D${var}=... is required")
  endif()
endforeach()
set(emps "${SRC}/data/benchmarks/emps")
foreach(f emps_train_DATA_EMPS.csv emps_test_DATA_EMPS_PULSES.csv)
  if(NOT EXISTS "${emps}/${f}")
    message(FATAL_ERROR "EMPS data file ${emps}/${f} is missing: it is part of the repository")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")

# A value within [lo, hi] (bounds precomputed: cmake has no floating-point arithmetic).
function(check_range what value lo hi)
  if(value LESS lo OR value GREATER hi)
    message(FATAL_ERROR "${what} = ${value}, expected within [${lo}, ${hi}]")
  endif()
endfunction()

# Fits the training file with --method <method>, scores the pulses file, and returns the fitted
# M, Fv, Fc, u_bias in <prefix>_m, _fv, _fc, _ub (after checking Fs = Fc and the validation).
function(emps_fit method prefix)
  execute_process(
    COMMAND "${IDENTIFY}" fit --method ${method} --plant "${SRC}/data/plants/emps-init.json"
            --log "${emps}/emps_train_DATA_EMPS.csv" --columns t=t_s,u=vir_V,y=qm_m --travel 0.3 --free m,sigma2,Fc,u_bias
            --initial-state free --segment 0.25 --continuity-weight 1e-3 --max-step 1.001e-3
            --validate "${emps}/emps_test_DATA_EMPS_PULSES.csv" --out "${WORK}/emps-${method}.json" --quiet
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  # The verdict is "NOT TRUSTED" (exit 3, plant written): the benchmark's friction is asymmetric and
  # its free run drifts ~10 % from the log, far above the encoder's noise; the report must say so.
  if(NOT rc EQUAL 3)
    message(FATAL_ERROR "EMPS fit (--method ${method}): exit ${rc}, expected 3 (fitted, not trusted):\n${out}${err}")
  endif()
  if(NOT out MATCHES "fit: NOT TRUSTED" OR NOT out MATCHES "not explained to its noise floor")
    message(FATAL_ERROR "EMPS fit (--method ${method}): the report does not say why it is not trusted:\n${out}")
  endif()
  message(STATUS "${out}")
  file(READ "${WORK}/emps-${method}.json" json)
  string(JSON m GET "${json}" stage m)
  string(JSON fv GET "${json}" friction sigma2)
  string(JSON fc GET "${json}" friction Fc)
  string(JSON fs GET "${json}" friction Fs)
  string(JSON ub GET "${json}" valve u_bias)
  message(STATUS "EMPS --method ${method}: M = ${m} kg, Fv = ${fv} N·s/m, Fc = ${fc} N, u_bias = ${ub} V")
  if(NOT fs EQUAL fc)
    message(FATAL_ERROR "--method ${method}: Fs = ${fs} != Fc = ${fc}: dF must stay tied at 0")
  endif()
  string(JSON vseg GET "${json}" fit validation 0 fit_percent_segments)
  string(JSON vfree GET "${json}" fit validation 0 fit_percent)
  message(STATUS "EMPS pulses (validation, --method ${method}): fit ${vfree} % free run, ${vseg} % segments")
  if(NOT vseg GREATER 99.5 OR NOT vfree GREATER 80)
    message(FATAL_ERROR "--method ${method}: validation fit ${vfree} % (free run) / ${vseg} % (segments), "
                        "expected > 80 / > 99.5")
  endif()
  set(${prefix}_m ${m} PARENT_SCOPE)
  set(${prefix}_fv ${fv} PARENT_SCOPE)
  set(${prefix}_fc ${fc} PARENT_SCOPE)
  set(${prefix}_ub ${ub} PARENT_SCOPE)
endfunction()

# Output error: M within 3 % of 95.1089 kg (acceptance); Fv, Fc within 10 % and u_bias =
# −offset/gtau within 30 % of 0.09004 V (the spread that sample weighting alone causes in
# IDIM-LS on these data, see emps_fit_test.cpp).
emps_fit(oe oe)
check_range("oe: M [kg]" ${oe_m} 92.256 97.962)
check_range("oe: Fv [N·s/m]" ${oe_fv} 183.15 223.85)
check_range("oe: Fc [N]" ${oe_fc} 18.354 22.433)
check_range("oe: u_bias [V]" ${oe_ub} 0.0630 0.1171)

# Inverse model: all four within 3 % of the published IDIM-LS values (issue 4 acceptance);
# offset −3.1648 N ± 3 % is u_bias in [0.087334, 0.092737] V.
emps_fit(idim idim)
check_range("idim: M [kg]" ${idim_m} 92.256 97.962)
check_range("idim: Fv [N·s/m]" ${idim_fv} 197.40 209.61)
check_range("idim: Fc [N]" ${idim_fc} 19.782 21.005)
check_range("idim: u_bias [V]" ${idim_ub} 0.087334 0.092737)
