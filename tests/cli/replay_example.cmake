# SPDX-License-Identifier: MIT
# README example: replay the shipped 10 kHz step log through the paper's Table 2 plant.
#   pneutune-identify replay --plant data/plants/paper-table2.json \
#       --input tests/data/replay_step_10khz.csv --out sim.csv
# The log (2000 rows, u = 0 / +0.5 V / −0.5 V) was made by this same replay on the Table 2 plant
# plus 1 µm RMS Gaussian noise on y, so the replay must explain it to the noise level.
cmake_minimum_required(VERSION 3.22)
foreach(var IDENTIFY SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "replay_example.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")

execute_process(
  COMMAND "${IDENTIFY}" replay --plant "${SRC}/data/plants/paper-table2.json"
          --input "${SRC}/tests/data/replay_step_10khz.csv" --out "${WORK}/sim.csv"
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "replay failed (${rc}):\n${out}${err}")
endif()
message(STATUS "${out}")

# Summary: samples, duration, rate, and the fit to the logged y.
foreach(want "replay: 2000 samples, 0.1999 s, 10000 Hz" "final y = " "wrote ${WORK}/sim.csv (t,u,y,v,p,z,h)")
  string(FIND "${out}" "${want}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "summary lacks \"${want}\":\n${out}")
  endif()
endforeach()
if(out MATCHES "irregular")
  message(FATAL_ERROR "a 10 kHz log reported as irregular:\n${out}")
endif()
if(NOT out MATCHES "y fit ([-0-9.]+) %, RMS error ([-0-9.e+]+) m")
  message(FATAL_ERROR "summary lacks the fit and RMS error:\n${out}")
endif()
set(fit "${CMAKE_MATCH_1}")
set(rms "${CMAKE_MATCH_2}")
# The log's y spans ~2.9 mm with ~1.6 mm standard deviation; 1 µm noise costs ~0.06 % of fit.
if(NOT fit GREATER 99.5)
  message(FATAL_ERROR "fit ${fit} % on a log made from the same plant, expected > 99.5 %")
endif()
# RMS error = the noise (1 µm RMS, 2000 samples: ±3 % sampling spread); allow 0.8–1.2 µm.
if(rms LESS 0.8e-6 OR rms GREATER 1.2e-6)
  message(FATAL_ERROR "RMS error ${rms} m, expected the 1 µm noise level")
endif()

# Output: header, one row per log row, 7 finite numbers per row, t and u copied from the log.
file(STRINGS "${WORK}/sim.csv" rows)
list(LENGTH rows n)
if(NOT n EQUAL 2001)
  message(FATAL_ERROR "sim.csv has ${n} lines, expected 2001 (header + 2000 rows)")
endif()
list(GET rows 0 header)
if(NOT header STREQUAL "t,u,y,v,p,z,h")
  message(FATAL_ERROR "sim.csv header is '${header}', expected 't,u,y,v,p,z,h'")
endif()
file(STRINGS "${SRC}/tests/data/replay_step_10khz.csv" log_rows)
set(number "-?[0-9.]+(e[-+]?[0-9]+)?")
foreach(i 1 2 101 102 1001 2000)
  list(GET rows ${i} row)
  if(NOT row MATCHES "^${number},${number},${number},${number},${number},${number},${number}$")
    message(FATAL_ERROR "sim.csv line ${i}: not 7 numbers: '${row}'")
  endif()
  string(REPLACE "," ";" fields "${row}")
  list(GET log_rows ${i} log_row)
  string(REPLACE "," ";" log_fields "${log_row}")
  foreach(col 0 1)  # t, u: same numbers (printed in shortest form, so compare numerically)
    list(GET fields ${col} a)
    list(GET log_fields ${col} b)
    if(NOT a EQUAL b)
      message(FATAL_ERROR "sim.csv line ${i} column ${col}: ${a}, the log has ${b}")
    endif()
  endforeach()
endforeach()
# Row 1 is the initial state: at rest, everything zero (the log convention: the state in row k depends on
# u_0 … u_{k−1} only).
list(GET rows 1 first)
if(NOT first STREQUAL "0,0,0,0,0,0,0")
  message(FATAL_ERROR "first row '${first}', expected the plant at rest")
endif()
# At t = 0.0999 s the stage has been pushed by +0.5 V for 90 ms: y > 0, v > 0, p > 0.
list(GET rows 1000 row)
string(REPLACE "," ";" fields "${row}")
list(GET fields 0 t)
list(GET fields 2 y)
list(GET fields 3 v)
list(GET fields 4 p)
if(NOT (y GREATER 0 AND v GREATER 0 AND p GREATER 0))
  message(FATAL_ERROR "at t = ${t} s after 90 ms of +0.5 V: y = ${y}, v = ${v}, p = ${p}; expected all > 0")
endif()
