# SPDX-License-Identifier: MIT
# `--require`: step-response requirements become tuning constraints, PPC-SMC's funnel is set from
# them, the tuned gains hold them on the plant they were tuned on and the report says so; compare
# marks each requirement held or missed; a malformed requirement is a usage error naming the item.
# cmake -DTUNE=<exe> -DSRC=<repo> -DWORK=<scratch> -P optimize_require.cmake
cmake_minimum_required(VERSION 3.22)
foreach(var TUNE SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "optimize_require.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
set(plant "${SRC}/data/plants/paper-table2.json")
set(req "settle=0.5,band=50um,overshoot=5%")

# 360 evaluations of the default 3 s, ±1/±3 mm scenarios (~15 s on 2 cores).
execute_process(COMMAND "${TUNE}" optimize --plant "${plant}" --require "${req}" --global-evals 300
                        --local-evals 60 --threads 2 --out "${WORK}/g.json" --quiet
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 600)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "optimize --require: exit ${rc} (1 = no point held the requirements)\n${out}\n${err}")
endif()
# The settling time names its band (the required one: 50 um).
foreach(line "settling time <= 0.5 s: held" "4 of 4 runs, ±50 um band)" "steady-state error <= 50 um: held"
             "overshoot <= 5 %: held"
             "PPC-SMC funnel set from them: p_inf = 41.67 um")
  string(FIND "${out}" "${line}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "optimize --require: no '${line}' in the summary:\n${out}")
  endif()
endforeach()
file(READ "${WORK}/g.json" g)
string(JSON held GET "${g}" tuning requirements held)
string(JSON settle_worst GET "${g}" tuning requirements settle worst)
string(JSON text GET "${g}" tuning objective requirements)
string(JSON p_inf GET "${g}" gains p_inf)
string(JSON sigma_R GET "${g}" gains sigma_R)
if(NOT held OR settle_worst GREATER 0.5 OR NOT text STREQUAL "settle=0.5s,band=50um,overshoot=5%")
  message(FATAL_ERROR "tuning.requirements: held ${held}, worst settling ${settle_worst} s, text '${text}'")
endif()
# p_inf = band/(2·max σ) with σ_L = σ_R = 0.6: 41.666... µm.
if(NOT sigma_R EQUAL 0.6 OR p_inf LESS 4.1666e-05 OR p_inf GREATER 4.1667e-05)
  message(FATAL_ERROR "funnel: p_inf ${p_inf} m with sigma_R ${sigma_R}, expected 50e-6/1.2")
endif()

# compare marks each requirement: the tuned gains hold them, the start gains miss a 0.1 s settle.
execute_process(COMMAND "${TUNE}" compare --plant "${plant}" --gains "${WORK}/g.json" --require "${req}"
                        --out-dir "${WORK}" --name held --no-plot --quiet
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 120)
string(FIND "${out}" "| PPC-SMC | held (" at)
if(NOT rc EQUAL 0 OR at EQUAL -1)
  message(FATAL_ERROR "compare --require on the tuned gains: exit ${rc}, expected a held row:\n${out}\n${err}")
endif()
file(READ "${WORK}/held.md" md)
string(FIND "${md}" "### Requirements (settle=0.5s,band=50um,overshoot=5%)" at)
if(at EQUAL -1)
  message(FATAL_ERROR "held.md: no requirements section:\n${md}")
endif()
execute_process(COMMAND "${TUNE}" compare --plant "${plant}" --gains "${SRC}/data/gains/default-ppc-smc.json"
                        --require settle=0.1 --out-dir "${WORK}" --name missed --no-plot --quiet
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 120)
string(FIND "${out}" "| PPC-SMC | MISSED (0.2398 s) | MISSED |" at)
if(NOT rc EQUAL 0 OR at EQUAL -1)
  message(FATAL_ERROR "compare --require settle=0.1 on the default gains (settle 0.240 s): exit ${rc}, "
                      "expected MISSED:\n${out}\n${err}")
endif()

execute_process(COMMAND "${TUNE}" optimize --plant "${plant}" --require "settle=0.2,bandwidth=3"
                        --out "${WORK}/bad.json" --quiet
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 60)
string(FIND "${err}" "--require 'bandwidth=3': unknown requirement" at)
if(NOT rc EQUAL 2 OR at EQUAL -1 OR EXISTS "${WORK}/bad.json")
  message(FATAL_ERROR "--require with an unknown key: exit ${rc} (expected 2), stderr:\n${err}")
endif()
message(STATUS "optimize_require: passed (worst settling ${settle_worst} s under a 0.5 s requirement)")
