# SPDX-License-Identifier: MIT
# `pneutune-tune simulate` writes the trace with its documented columns, one row per sample,
# and the metrics JSON with its documented keys; flags override the experiment file.
# cmake -DIDENTIFY=<exe> -DTUNE=<exe> -DSRC=<repo> -DWORK=<scratch> -P simulate_trace.cmake
cmake_minimum_required(VERSION 3.22)
foreach(var TUNE SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "simulate_trace.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")

# An experiment file: 1.5 s, step at 0.5 s; the --step flag overrides its amplitude.
file(WRITE "${WORK}/exp.json" "{\"duration_s\": 1.5, \"step_time_s\": 0.5, \"step_m\": 5e-3, \"seed\": 7}\n")
execute_process(
  COMMAND "${TUNE}" simulate --plant "${SRC}/data/plants/paper-table2.json"
          --gains "${SRC}/data/gains/default-ppc-smc.json" --experiment "${WORK}/exp.json" --step -2e-3
          --out "${WORK}/trace.csv" --metrics "${WORK}/metrics.json"
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "simulate failed (${rc}): ${out}${err}")
endif()
foreach(expected "settling time" "steady-state error" "MAE" "ITAE" "max |u|" "envelope           held" "step of -2 mm at 0.5 s")
  string(FIND "${out}" "${expected}" pos)
  if(pos EQUAL -1)
    message(FATAL_ERROR "simulate summary lacks '${expected}':\n${out}")
  endif()
endforeach()

file(STRINGS "${WORK}/trace.csv" lines)
list(LENGTH lines n)
# 1.5 s at 10 kHz: 15001 samples + the header.
if(NOT n EQUAL 15002)
  message(FATAL_ERROR "trace.csv: expected 15002 lines, got ${n}")
endif()
list(GET lines 0 header)
if(NOT header STREQUAL "t,r,y,u,e,e_lo,e_hi,s,r_star,y_meas,y_n,u_demand,v,p")
  message(FATAL_ERROR "trace.csv header: got '${header}'")
endif()
list(GET lines 15001 last)
string(REPLACE "," ";" last "${last}")
list(GET last 0 t_last)
list(GET last 1 r_last)
if(NOT t_last STREQUAL "1.5" OR NOT r_last STREQUAL "-0.002")
  message(FATAL_ERROR "trace.csv last row: expected t = 1.5, r = -0.002, got ${t_last}, ${r_last}")
endif()

file(READ "${WORK}/metrics.json" metrics)
foreach(key settling_time_s steady_state_error_m mae_m itae_m_s2 max_abs_u_V envelope_violated settled
            settling_band itae_sample_sum_mm_s time_in_saturation_s chattering_V diverged)
  string(JSON value ERROR_VARIABLE jerr GET "${metrics}" ${key})
  if(jerr)
    message(FATAL_ERROR "metrics.json: missing ${key}: ${jerr}")
  endif()
endforeach()
string(JSON violated GET "${metrics}" envelope_violated)
string(JSON settled GET "${metrics}" settled)
string(JSON seed GET "${metrics}" experiment seed)
if(violated OR NOT settled OR NOT seed EQUAL 7)
  message(FATAL_ERROR "metrics.json: expected a settled run inside the envelope with seed 7:\n${metrics}")
endif()

# An output may never overwrite an input (here the gains file itself, a copy in WORK).
file(COPY_FILE "${SRC}/data/gains/default-ppc-smc.json" "${WORK}/gains.json")
file(SHA256 "${WORK}/gains.json" before)
execute_process(
  COMMAND "${TUNE}" simulate --plant "${SRC}/data/plants/paper-table2.json"
          --gains "${WORK}/gains.json" --out "${WORK}/gains.json"
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
file(SHA256 "${WORK}/gains.json" after)
if(NOT rc EQUAL 2 OR NOT before STREQUAL after)
  message(FATAL_ERROR "simulate --out <its --gains>: expected exit 2 and an untouched input, got ${rc}: ${err}")
endif()
