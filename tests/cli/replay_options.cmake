# SPDX-License-Identifier: MIT
# replay's options: --help text, --columns, CRLF/BOM logs, irregular sampling, --max-step,
# --y0-from-log, --quiet; a constant logged y. Bad values and refused outputs are in
# bad_inputs.cmake.
cmake_minimum_required(VERSION 3.22)
foreach(var IDENTIFY SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "replay_options.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
set(plant "${SRC}/data/plants/paper-table2.json")
set(log "${SRC}/tests/data/replay_step_10khz.csv")

# run(<name> <args>...): runs the replay, must succeed; sets ${name}_out (stdout).
function(run name)
  execute_process(COMMAND "${IDENTIFY}" replay ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${name}: replay ${ARGN} failed (${rc}):\n${out}${err}")
  endif()
  set(${name}_out "${out}" PARENT_SCOPE)
  set(${name}_err "${err}" PARENT_SCOPE)
endfunction()

function(expect_contains what text want)
  string(FIND "${text}" "${want}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "${what}: lacks \"${want}\":\n${text}")
  endif()
endfunction()

# ---- --help documents every option
execute_process(COMMAND "${IDENTIFY}" replay --help RESULT_VARIABLE rc OUTPUT_VARIABLE help)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "replay --help exited ${rc}")
endif()
foreach(want "--plant P.json REQUIRED" "--input LOG.csv REQUIRED" "--out SIM.csv REQUIRED" "--columns MAP"
        "--max-step S=0.0001" "--y0-from-log" "--quiet" "t=t_s,u=vir_V,y=qm_m" "Example:")
  expect_contains("replay --help" "${help}" "${want}")
endforeach()

# ---- reference run
run(ref --plant "${plant}" --input "${log}" --out "${WORK}/ref.csv")
file(SHA256 "${WORK}/ref.csv" ref_sha)
file(READ "${log}" log_text)

# ---- --columns: other header names, an extra column in front, same trace
string(REGEX REPLACE "^t,u,y\n" "" body "${log_text}")
string(REGEX REPLACE "([^\n]+)\n" "7,\\1\n" body_extra "${body}")
file(WRITE "${WORK}/renamed.csv" "chan,t_s,vir_V,qm_m\n${body_extra}")
run(renamed --plant "${plant}" --input "${WORK}/renamed.csv" --out "${WORK}/renamed_sim.csv"
    --columns "t=t_s,u=vir_V,y=qm_m")
file(SHA256 "${WORK}/renamed_sim.csv" sha)
if(NOT sha STREQUAL ref_sha)
  message(FATAL_ERROR "--columns: the trace differs from the reference run")
endif()
expect_contains("--columns summary" "${renamed_out}" "y fit 99.91 %")

# ---- CRLF line ends and a UTF-8 BOM (a log saved by a Windows tool): same trace
string(ASCII 239 187 191 bom)
string(REPLACE "\n" "\r\n" crlf "${log_text}")
file(WRITE "${WORK}/windows.csv" "${bom}${crlf}")
run(windows --plant "${plant}" --input "${WORK}/windows.csv" --out "${WORK}/windows_sim.csv")
file(SHA256 "${WORK}/windows_sim.csv" sha)
if(NOT sha STREQUAL ref_sha)
  message(FATAL_ERROR "CRLF + BOM log: the trace differs from the reference run")
endif()

# ---- irregular sampling: drop one sample (a 0.2 ms gap among 0.1 ms intervals)
string(REPLACE "\n0.1000," "\n#DROP#" dropped "${log_text}")
string(REGEX REPLACE "#DROP#[^\n]*\n" "" dropped "${dropped}")
file(WRITE "${WORK}/gap.csv" "${dropped}")
run(gap --plant "${plant}" --input "${WORK}/gap.csv" --out "${WORK}/gap_sim.csv")
expect_contains("dropped sample" "${gap_out}" "replay: 1999 samples")
expect_contains("dropped sample" "${gap_out}" "irregular sampling")
if(ref_out MATCHES "irregular")
  message(FATAL_ERROR "the regular 10 kHz log was reported irregular:\n${ref_out}")
endif()

# ---- --max-step: half the sample interval gives two sub-steps per sample; the trace changes
# (second-order scheme: by far less than the 1 µm noise, so the fit stays at 99.91 %)
run(fine --plant "${plant}" --input "${log}" --out "${WORK}/fine.csv" --max-step 5e-5)
file(SHA256 "${WORK}/fine.csv" sha)
if(sha STREQUAL ref_sha)
  message(FATAL_ERROR "--max-step 5e-5 did not change the trace: is the option wired?")
endif()
expect_contains("--max-step 5e-5" "${fine_out}" "y fit 99.91 %")

# ---- --y0-from-log: the first row starts at the log's first y, at rest
run(y0 --plant "${plant}" --input "${log}" --out "${WORK}/y0.csv" --y0-from-log)
file(STRINGS "${WORK}/y0.csv" rows LIMIT_COUNT 2)
list(GET rows 1 first)
string(REGEX MATCH "\n0.0000,0,([^\n]+)\n" _ "${log_text}")
set(y_log0 "${CMAKE_MATCH_1}")
if(NOT first MATCHES "^0,0,([^,]+),0,0,0,0$")
  message(FATAL_ERROR "--y0-from-log: first row '${first}' is not at rest")
endif()
if(NOT CMAKE_MATCH_1 EQUAL y_log0)
  message(FATAL_ERROR "--y0-from-log: first y ${CMAKE_MATCH_1}, the log starts at ${y_log0}")
endif()

# ---- --quiet means what it means everywhere: no progress on stderr, the results still printed
run(quiet --plant "${plant}" --input "${log}" --out "${WORK}/quiet.csv" --quiet)
expect_contains("--quiet" "${quiet_out}" "y fit 99.91 %")
if(NOT quiet_err STREQUAL "")
  message(FATAL_ERROR "--quiet wrote to stderr:\n${quiet_err}")
endif()
file(SHA256 "${WORK}/quiet.csv" sha)
if(NOT sha STREQUAL ref_sha)
  message(FATAL_ERROR "--quiet: the trace differs from the reference run")
endif()

# ---- an existing output that is not an input is replaced atomically, no temporaries left
run(again --plant "${plant}" --input "${log}" --out "${WORK}/ref.csv")
file(SHA256 "${WORK}/ref.csv" sha)
file(GLOB temporaries "${WORK}/*.tmp.*")
if(NOT sha STREQUAL ref_sha OR temporaries)
  message(FATAL_ERROR "re-running over an existing output: changed trace or temporaries ${temporaries}")
endif()

# ---- a constant logged y has no fit %: 0.001 m on every row sums to a mean a few ulp off, and the
# rounding must not be taken for variation (it printed "y fit -2041433034176735.25 %")
foreach(y0 0.001 0)
  set(rows "t,u,y\n")
  foreach(k RANGE 1999)
    set(u 0)
    if(k GREATER 200 AND k LESS 600)
      set(u 0.3)
    endif()
    string(APPEND rows "${k}e-4,${u},${y0}\n")
  endforeach()
  file(WRITE "${WORK}/constant.csv" "${rows}")
  run(constant --plant "${plant}" --input "${WORK}/constant.csv" --out "${WORK}/constant_sim.csv")
  expect_contains("constant y = ${y0}" "${constant_out}" "y fit undefined (the logged y is constant)")
endforeach()
