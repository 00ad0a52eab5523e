# Real data (issue 4 acceptance): the EMPS benchmark training file, fitted from
# data/plants/emps-init.json, scored on the pulses file:
#   pneutune-identify fit --plant data/plants/emps-init.json --log emps_train_DATA_EMPS.csv \
#       --columns t=t_s,u=vir_V,y=qm_m --free m,sigma2,Fc,u_bias --initial-state free \
#       --segment 0.25 --continuity-weight 1e-3 --max-step 1.001e-3 \
#       --validate emps_test_DATA_EMPS_PULSES.csv --out emps-fit.json
# The data live in ../shared/external/emps beside the clone (CI has them). Published IDIM-LS:
# M = 95.11 kg, Fv = 203.5 N·s/m, Fc = 20.39 N, offset = −3.16 N (u_bias = −offset/gtau =
# +0.0900 V). tests/identify/emps_fit_test.cpp explains why the output-error Fv, Fc, offset differ
# from IDIM by up to ~10 % while M and the friction force at 0.1 m/s agree within 3 %; the same
# command with --method idim (an equation-error fit, as the published one) must reach all four
# within 3 % (checked at the end).
cmake_minimum_required(VERSION 3.22)
foreach(var IDENTIFY SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "fit_emps.cmake: -D${var}=... is required")
  endif()
endforeach()
get_filename_component(emps "${SRC}/../shared/external/emps" ABSOLUTE)
if(NOT IS_DIRECTORY "${emps}")
  message(WARNING "*** EMPS data directory ${emps} is MISSING: the real-data CLI test is NOT RUN ***")
  return()
endif()
foreach(f emps_train_DATA_EMPS.csv emps_test_DATA_EMPS_PULSES.csv)
  if(NOT EXISTS "${emps}/${f}")
    message(FATAL_ERROR "EMPS data file ${emps}/${f} is missing (the directory exists)")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
execute_process(
  COMMAND "${IDENTIFY}" fit --plant "${SRC}/data/plants/emps-init.json" --log "${emps}/emps_train_DATA_EMPS.csv"
          --columns t=t_s,u=vir_V,y=qm_m --free m,sigma2,Fc,u_bias --initial-state free --segment 0.25
          --continuity-weight 1e-3 --max-step 1.001e-3 --validate "${emps}/emps_test_DATA_EMPS_PULSES.csv"
          --out "${WORK}/emps-fit.json" --quiet
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "EMPS fit failed (${rc}):\n${out}${err}")
endif()
message(STATUS "${out}")
file(READ "${WORK}/emps-fit.json" json)
string(JSON m GET "${json}" stage m)
string(JSON fv GET "${json}" friction sigma2)
string(JSON fc GET "${json}" friction Fc)
string(JSON fs GET "${json}" friction Fs)
string(JSON ub GET "${json}" valve u_bias)
message(STATUS "EMPS: M = ${m} kg, Fv = ${fv} N·s/m, Fc = ${fc} N, u_bias = ${ub} V")
# M within 3 % of 95.1089 kg (acceptance).
if(m LESS 92.256 OR m GREATER 97.962)
  message(FATAL_ERROR "M = ${m} kg, expected within 3 % of 95.1089")
endif()
# Fv, Fc within 10 %, u_bias = −offset/gtau within 30 % of 0.09004 V (the spread that sample
# weighting alone causes in IDIM-LS on these data, see emps_fit_test.cpp).
if(fv LESS 183.15 OR fv GREATER 223.85)
  message(FATAL_ERROR "Fv = ${fv}, expected within 10 % of 203.5")
endif()
if(fc LESS 18.354 OR fc GREATER 22.433)
  message(FATAL_ERROR "Fc = ${fc}, expected within 10 % of 20.39")
endif()
if(ub LESS 0.0630 OR ub GREATER 0.1171)
  message(FATAL_ERROR "u_bias = ${ub} V, expected within 30 % of +0.0900 V (offset -3.16 N)")
endif()
if(NOT fs EQUAL fc)
  message(FATAL_ERROR "Fs = ${fs} != Fc = ${fc}: dF must stay tied at 0")
endif()
string(JSON vseg GET "${json}" fit validation 0 fit_percent_segments)
string(JSON vfree GET "${json}" fit validation 0 fit_percent)
message(STATUS "EMPS pulses (validation): fit ${vfree} % free run, ${vseg} % segments")
if(NOT vseg GREATER 99.5 OR NOT vfree GREATER 80)
  message(FATAL_ERROR "validation fit ${vfree} % (free run) / ${vseg} % (segments), expected > 80 / > 99.5")
endif()

# The inverse-model fit: the published IDIM-LS values within 3 % (issue 4 acceptance).
execute_process(
  COMMAND "${IDENTIFY}" fit --method idim --plant "${SRC}/data/plants/emps-init.json"
          --log "${emps}/emps_train_DATA_EMPS.csv" --columns t=t_s,u=vir_V,y=qm_m --free m,sigma2,Fc,u_bias
          --initial-state free --segment 0.25 --continuity-weight 1e-3 --max-step 1.001e-3
          --validate "${emps}/emps_test_DATA_EMPS_PULSES.csv" --out "${WORK}/emps-idim.json" --quiet
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "EMPS inverse-model fit failed (${rc}):\n${out}${err}")
endif()
file(READ "${WORK}/emps-idim.json" json)
string(JSON method GET "${json}" fit method)
string(JSON m GET "${json}" stage m)
string(JSON fv GET "${json}" friction sigma2)
string(JSON fc GET "${json}" friction Fc)
string(JSON ub GET "${json}" valve u_bias)
message(STATUS "EMPS (${method}): M = ${m} kg, Fv = ${fv} N·s/m, Fc = ${fc} N, u_bias = ${ub} V")
if(NOT method STREQUAL "inverse-model")
  message(FATAL_ERROR "fit.method = ${method}, expected inverse-model")
endif()
if(m LESS 92.256 OR m GREATER 97.962)
  message(FATAL_ERROR "idim: M = ${m} kg, expected within 3 % of 95.1089")
endif()
if(fv LESS 197.40 OR fv GREATER 209.61)
  message(FATAL_ERROR "idim: Fv = ${fv}, expected within 3 % of 203.50")
endif()
if(fc LESS 19.782 OR fc GREATER 21.005)
  message(FATAL_ERROR "idim: Fc = ${fc}, expected within 3 % of 20.39")
endif()
# offset = −gtau·u_bias within 3 % of −3.1648 N: u_bias in [0.087334, 0.092737] V.
if(ub LESS 0.087334 OR ub GREATER 0.092737)
  message(FATAL_ERROR "idim: u_bias = ${ub} V, expected within 3 % of +0.09004 V (offset -3.16 N)")
endif()
