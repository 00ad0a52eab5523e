# SPDX-License-Identifier: MIT
# check-deploy on the log of a real float firmware: the exported default PPC-SMC (Table 2 model
# copy) compiled with -DPNEUTUNE_SINGLE_PRECISION=1, in closed loop on the simulated Table 2 stage
# (DSP_FLOAT_LOG, tests/dsp/float_firmware_log.cpp), +1 mm and -3 mm. Checked as a float firmware
# it MATCHES within the bound check-deploy measures (exit 0, max |du| below the bound, read from
# the --report JSON); the same log claimed to be a double firmware's DIFFERS (exit 5).
# cmake -DTUNE=<exe> -DSRC=<repo> -DWORK=<scratch> -DDSP_FLOAT_LOG=<exe> -P check_deploy_float.cmake
cmake_minimum_required(VERSION 3.22)
foreach(var TUNE SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "check_deploy_float.cmake: -D${var}=... is required")
  endif()
endforeach()
if(NOT DEFINED DSP_FLOAT_LOG OR NOT EXISTS "${DSP_FLOAT_LOG}")
  message("SKIPPED: the float firmware log driver (target pneutune_dsp_float_log) is not built")
  return()
endif()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
set(gains "${SRC}/data/gains/default-ppc-smc.json")
set(plant "${SRC}/data/plants/paper-table2.json")

function(expect_contains what text want)
  string(FIND "${text}" "${want}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "${what}: lacks \"${want}\":\n${text}")
  endif()
endfunction()

foreach(step 1e-3 -3e-3)
  set(log "${WORK}/float${step}.csv")
  execute_process(COMMAND "${DSP_FLOAT_LOG}" "${log}" ${step} RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${DSP_FLOAT_LOG} ${step} failed (${rc}): ${err}")
  endif()

  # As a float firmware: the controller matches within the measured bound.
  execute_process(COMMAND "${TUNE}" check-deploy --gains "${gains}" --plant "${plant}" --log "${log}"
                          --reset-at r0 --firmware-precision float --report "${WORK}/float${step}.json"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "step ${step}, --firmware-precision float: exit ${rc}, expected 0:\n${out}${err}")
  endif()
  expect_contains("step ${step}, float" "${out}" "controller ppc-smc (float firmware)")
  expect_contains("step ${step}, float" "${out}" "controller MATCHES")
  expect_contains("step ${step}, float" "${out}" "check-deploy: OK")
  file(READ "${WORK}/float${step}.json" report)
  string(JSON maxdu GET "${report}" u max_abs_du_V)
  string(JSON bound GET "${report}" u tolerance_terms float_bound_V)
  string(JSON samples GET "${report}" u samples_compared)
  # A float firmware's u is not the double controller's: some difference, below the bound.
  if(NOT samples EQUAL 30001 OR NOT maxdu GREATER 0 OR NOT maxdu LESS bound)
    message(FATAL_ERROR "step ${step}: ${samples} samples, max |du| ${maxdu} V, float bound ${bound} V:\n${report}")
  endif()
  message(STATUS "float firmware, step ${step} m: max |du| = ${maxdu} V against the float bound ${bound} V")

  # The same log as a double firmware's: the float rounding is far beyond the printed digits.
  execute_process(COMMAND "${TUNE}" check-deploy --gains "${gains}" --plant "${plant}" --log "${log}"
                          --reset-at r0 RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 5)
    message(FATAL_ERROR "step ${step}, as double: exit ${rc}, expected 5:\n${out}${err}")
  endif()
  expect_contains("step ${step}, double" "${out}" "check-deploy: controller DIFFERS at sample")
endforeach()
