# SPDX-License-Identifier: MIT
# A log that does not start at rest: the shipped +1 mm log cut at t = 1.05 s, 50 ms into the
# step, with the stage moving at ~12 mm/s. A rest start would have to explain that velocity with
# the valve (K_air came out 358 Pa/V against 52,000 when it was forced to rest). The default
# (--initial-state auto) detects the motion from the first 5 ms, says so in the report, fits the
# initial velocity, and recovers the lab stage: K_air and sigma2 within 2 %, u_bias within 2 mV.
cmake_minimum_required(VERSION 3.22)
foreach(var IDENTIFY SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "fit_mid_motion.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
file(STRINGS "${SRC}/data/logs/lab-step-p1mm.csv" lines)
list(GET lines 0 header)
if(NOT header STREQUAL "t,r,u,y")
  message(FATAL_ERROR "unexpected header in lab-step-p1mm.csv: ${header}")
endif()
# Row 1 + k holds t = k·0.1 ms: rows from k = 10500 on start at t = 1.05 s.
list(SUBLIST lines 10501 -1 rows)
list(GET rows 0 first)
if(NOT first MATCHES "^1\\.05,")
  message(FATAL_ERROR "the cut does not start at t = 1.05 s: ${first}")
endif()
list(JOIN rows "\n" body)
file(WRITE "${WORK}/cut.csv" "${header}\n${body}\n")

execute_process(
  COMMAND "${IDENTIFY}" fit --plant "${SRC}/data/plants/paper-table2.json" --log "${WORK}/cut.csv"
          --out "${WORK}/fit.json" --quiet
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "fit of the mid-motion log: exit ${rc}, expected 0:\n${out}${err}")
endif()
if(NOT out MATCHES "start: in motion at 0\\.01[0-9]* m/s")
  message(FATAL_ERROR "the report does not say the log starts in motion:\n${out}")
endif()
file(READ "${WORK}/fit.json" json)
string(JSON k GET "${json}" valve K_air)
string(JSON s2 GET "${json}" friction sigma2)
string(JSON ub GET "${json}" valve u_bias)
string(JSON at_rest GET "${json}" fit logs 0 starts_at_rest)
message(STATUS "mid-motion log: K_air = ${k} Pa/V, sigma2 = ${s2} N·s/m, u_bias = ${ub} V")
if(at_rest)
  message(FATAL_ERROR "fit section: starts_at_rest = ${at_rest}, expected false")
endif()
# Truth (data/plants/lab-stage-true.json): K_air 52000 ± 2 %, sigma2 230 ± 2 %, u_bias 0.012 ± 0.002.
if(k LESS 50960 OR k GREATER 53040)
  message(FATAL_ERROR "K_air = ${k}, expected 52000 ± 2 %")
endif()
if(s2 LESS 225.4 OR s2 GREATER 234.6)
  message(FATAL_ERROR "sigma2 = ${s2}, expected 230 ± 2 %")
endif()
if(ub LESS 0.010 OR ub GREATER 0.014)
  message(FATAL_ERROR "u_bias = ${ub}, expected 0.012 ± 0.002 V")
endif()
