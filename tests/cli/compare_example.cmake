# SPDX-License-Identifier: MIT
# `pneutune-tune compare` on three quickly tuned gains files: the Table 3 Markdown and CSV, the
# gnuplot plot (when gnuplot is installed), and the note when it is not on PATH.
# cmake -DIDENTIFY=<exe> -DTUNE=<exe> -DSRC=<repo> -DWORK=<scratch> -P compare_example.cmake
cmake_minimum_required(VERSION 3.22)
foreach(var TUNE SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "compare_example.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
set(plant "${SRC}/data/plants/paper-table2.json")
set(short --duration 0.6 --step-time 0.2 --steady-window 0.1)
foreach(c ppc-smc pi-d pdd2)
  execute_process(COMMAND "${TUNE}" optimize --plant "${plant}" --controller ${c} --out "${WORK}/${c}.json" ${short}
                  --global-evals 15 --local-evals 5 --max-chattering 0 --quiet
                  RESULT_VARIABLE rc ERROR_VARIABLE err TIMEOUT 120)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "optimize ${c}: exit ${rc}: ${err}")
  endif()
endforeach()

execute_process(COMMAND "${TUNE}" compare --plant "${plant}" --gains "${WORK}/ppc-smc.json" --gains "${WORK}/pi-d.json"
                --gains "${WORK}/pdd2.json" --out-dir "${WORK}/cmp" ${short}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 60)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "compare: exit ${rc}\n${out}\n${err}")
endif()
foreach(label PPC-SMC PI-D PDD2 "settling time" "steady-state error" MAE ITAE "max abs u")
  string(FIND "${out}" "${label}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "compare output lacks '${label}':\n${out}")
  endif()
endforeach()
foreach(f compare.md compare.csv compare.gp)
  if(NOT EXISTS "${WORK}/cmp/${f}")
    message(FATAL_ERROR "compare: ${f} not written")
  endif()
endforeach()
file(STRINGS "${WORK}/cmp/compare.csv" rows)
list(LENGTH rows n)
if(NOT n EQUAL 4)
  message(FATAL_ERROR "compare.csv: expected a header and 3 rows, got ${n} lines")
endif()
list(GET rows 0 header)
foreach(col settling_time_s steady_state_error_m mae_m itae_m_s2 max_abs_u_V)
  string(FIND "${header}" "${col}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "compare.csv header lacks ${col}: ${header}")
  endif()
endforeach()
find_program(GNUPLOT gnuplot)
if(GNUPLOT)
  file(GLOB images "${WORK}/cmp/compare.png" "${WORK}/cmp/compare.svg")
  if(NOT images)
    message(FATAL_ERROR "gnuplot is installed but no compare.png/.svg was made:\n${out}")
  endif()
  file(SIZE "${images}" size)
  if(size LESS 5000)
    message(FATAL_ERROR "plot ${images} is only ${size} bytes")
  endif()
endif()

# Without gnuplot on PATH: a note, exit 0, table and CSV still written, no image.
execute_process(COMMAND "${CMAKE_COMMAND}" -E env PATH=/nonexistent "${TUNE}" compare --plant "${plant}"
                --gains "${WORK}/pi-d.json" --gains "${WORK}/pdd2.json" --out-dir "${WORK}/nogp" ${short}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 60)
string(FIND "${out}" "gnuplot not found" at)
if(NOT rc EQUAL 0 OR at EQUAL -1 OR EXISTS "${WORK}/nogp/compare.png" OR NOT EXISTS "${WORK}/nogp/compare.md")
  message(FATAL_ERROR "compare without gnuplot: exit ${rc}, output:\n${out}\n${err}")
endif()

# Bad input: a missing gains file is an input error (exit 2).
execute_process(COMMAND "${TUNE}" compare --plant "${plant}" --gains "${WORK}/missing.json" --out-dir "${WORK}/bad"
                RESULT_VARIABLE rc ERROR_VARIABLE err TIMEOUT 30)
if(NOT rc EQUAL 2)
  message(FATAL_ERROR "compare with a missing gains file: exit ${rc} (want 2): ${err}")
endif()
# Last, once every other check has passed: without gnuplot the plot check did not run, and ctest
# reports the test skipped rather than passed (SKIP_REGULAR_EXPRESSION, tests/CMakeLists.txt).
if(NOT GNUPLOT)
  message(STATUS "SKIPPED: gnuplot not installed, the plot was not checked (all else passed)")
endif()
message(STATUS "compare_example: passed")
