# SPDX-License-Identifier: MIT
# `simulate --as-log` writes a synthetic log in the log format (t, r, u, y with the measured
# y). With no noise, replaying that log's u open-loop through the same plant
# (`pneutune-identify replay`) must reproduce its y: the two tools agree on the sample convention.
# cmake -DIDENTIFY=<exe> -DTUNE=<exe> -DSRC=<repo> -DWORK=<scratch> -P simulate_as_log.cmake
cmake_minimum_required(VERSION 3.22)
foreach(var IDENTIFY TUNE SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "simulate_as_log.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
set(plant "${SRC}/data/plants/paper-table2.json")

execute_process(
  COMMAND "${TUNE}" simulate --plant "${plant}" --gains "${SRC}/data/gains/start-pdd2.json" --as-log
          --noise 0 --duration 1.5 --step-time 0.2 --out "${WORK}/log.csv"
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "simulate --as-log failed (${rc}): ${out}${err}")
endif()
file(STRINGS "${WORK}/log.csv" lines LIMIT_COUNT 1)
if(NOT lines STREQUAL "t,r,u,y")
  message(FATAL_ERROR "log.csv header: expected 't,r,u,y', got '${lines}'")
endif()

execute_process(
  COMMAND "${IDENTIFY}" replay --plant "${plant}" --input "${WORK}/log.csv" --out "${WORK}/replay.csv"
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "replay of the synthetic log failed (${rc}): ${out}${err}")
endif()
# Same plant, same u, same stepping code: the fit is 100 % up to rounding of the CSV (shortest
# round-trip digits, so exact) — require > 99.999 %.
string(REGEX MATCH "y fit ([0-9.]+) %" m "${out}")
if(NOT m)
  message(FATAL_ERROR "replay printed no fit:\n${out}")
endif()
if(CMAKE_MATCH_1 LESS 99.999)
  message(FATAL_ERROR "replay of the synthetic log: fit ${CMAKE_MATCH_1} %, expected > 99.999 %:\n${out}")
endif()
