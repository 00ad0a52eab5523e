# SPDX-License-Identifier: MIT
# check-deploy on logs that `simulate --as-log` makes: the right controller agrees (exit 0, and
# the --report JSON says so); a log made with K 1 % off is reported DIFFERS at exactly the sample
# where the two logs' u first differ (exit 5); a log at 2e-4 s against gains tuned at 1e-4 s is
# flagged with both periods named (exit 5); the right controller on another stage behaves
# differently (exit 6). A real float firmware's log is checked in check_deploy_float.cmake.
# cmake -DTUNE=<exe> -DSRC=<repo> -DWORK=<scratch> -P check_deploy.cmake
cmake_minimum_required(VERSION 3.22)
foreach(var TUNE SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "check_deploy.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
set(plant "${SRC}/data/plants/paper-table2.json")
set(run_flags --duration 0.6 --step-time 0.2)

function(expect_contains what text want)
  string(FIND "${text}" "${want}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "${what}: lacks \"${want}\":\n${text}")
  endif()
endfunction()

# simulate(<log> <gains> <plant> <args>...): a synthetic stage log.
function(simulate log gains stage)
  execute_process(COMMAND "${TUNE}" simulate --plant "${stage}" --gains "${gains}" --as-log --out "${log}"
                          ${run_flags} ${ARGN}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "simulate ${gains} failed (${rc}): ${out}${err}")
  endif()
endfunction()

# check(<name> <expected exit> <args>...): runs check-deploy; sets ${name}_out.
function(check name want_rc)
  execute_process(COMMAND "${TUNE}" check-deploy ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL want_rc)
    message(FATAL_ERROR "${name}: check-deploy ${ARGN}: exit ${rc}, expected ${want_rc}:\n${out}${err}")
  endif()
  set(${name}_out "${out}" PARENT_SCOPE)
endfunction()

# The gains, tuned at 1e-4 s (a tuning section as optimize writes it), and the same with K 1 % up.
file(READ "${SRC}/data/gains/default-ppc-smc.json" gains_text)
string(REGEX REPLACE "\n}[ \n]*$" ",\n  \"tuning\": {\"experiment\": {\"dt_s\": 0.0001, \"step_time_s\": 0.2}}\n}\n"
                     tuned_text "${gains_text}")
file(WRITE "${WORK}/tuned.json" "${tuned_text}")
string(REPLACE "\"K\": 20.0," "\"K\": 20.2," k_text "${tuned_text}")
if(k_text STREQUAL tuned_text)
  message(FATAL_ERROR "could not change K in the gains file")
endif()
file(WRITE "${WORK}/k-plus-1pct.json" "${k_text}")

# ---- --help: every option and the exit codes
execute_process(COMMAND "${TUNE}" check-deploy --help RESULT_VARIABLE rc OUTPUT_VARIABLE help)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "check-deploy --help exited ${rc}")
endif()
foreach(want "--gains G.json REQUIRED" "--plant P.json REQUIRED" "--log LOG.csv REQUIRED" "--model M.json"
        "--report R.json" "--firmware-precision double|float" "--dt S" "--reference SHAPE" "--reset-at y0|r0"
        "--u-quantization V" "--columns MAP" "--units UNITS" "Exit codes: 0" "5 the controller differs"
        "6 the controller matches but" "Example:")
  expect_contains("check-deploy --help" "${help}" "${want}")
endforeach()

# ---- (1) the right controller: agrees, exit 0. simulate resets its controller at the reference
# (the stage at rest exactly there; its first measured y is noisy): --reset-at r0.
simulate("${WORK}/right.csv" "${WORK}/tuned.json" "${plant}")
check(right 0 --gains "${WORK}/tuned.json" --plant "${plant}" --log "${WORK}/right.csv" --reset-at r0
      --report "${WORK}/right.json")
expect_contains("right" "${right_out}" "check-deploy: controller MATCHES: max |du| = 0 V over 6001 samples")
expect_contains("right" "${right_out}" "replayed at dt = 0.0001 s (${WORK}/tuned.json: tuning.experiment.dt_s)")
expect_contains("right" "${right_out}" "behaviour AS TUNED")
expect_contains("right" "${right_out}" "check-deploy: OK: the deployed controller is the tuned one")
file(READ "${WORK}/right.json" report)
string(JSON verdict GET "${report}" verdict)
string(JSON matches GET "${report}" u matches)
string(JSON maxdu GET "${report}" u max_abs_du_V)
if(NOT verdict STREQUAL "agrees" OR NOT matches STREQUAL "ON" OR NOT maxdu EQUAL 0)
  message(FATAL_ERROR "right.json: verdict '${verdict}', matches '${matches}', max |du| '${maxdu}':\n${report}")
endif()
# Without --reset-at r0 the noisy first y is the rest position: the first sample already parts,
# and the message says how to check a simulator's log.
check(reset_y0 5 --gains "${WORK}/tuned.json" --plant "${plant}" --log "${WORK}/right.csv")
expect_contains("reset at y0" "${reset_y0_out}" "controller DIFFERS at sample 0 (t = 0 s)")
expect_contains("reset at y0" "${reset_y0_out}" "--reset-at r0")

# ---- (2) one wrong constant: K 1 % up. The parting sample is the first where the logs' u differ.
simulate("${WORK}/k.csv" "${WORK}/k-plus-1pct.json" "${plant}")
file(STRINGS "${WORK}/right.csv" right_rows)
file(STRINGS "${WORK}/k.csv" k_rows)
set(index -2)  # the header row is index -1
set(first "")
foreach(a b IN ZIP_LISTS right_rows k_rows)
  math(EXPR index "${index} + 1")
  string(REPLACE "," ";" fa "${a}")
  string(REPLACE "," ";" fb "${b}")
  list(GET fa 2 ua)
  list(GET fb 2 ub)
  if(NOT ua STREQUAL ub)
    set(first ${index})
    list(GET fa 0 first_t)
    break()
  endif()
endforeach()
if(first STREQUAL "")
  message(FATAL_ERROR "the K + 1 % log's u never differs from the right one")
endif()
check(k 5 --gains "${WORK}/tuned.json" --plant "${plant}" --log "${WORK}/k.csv" --reset-at r0
      --report "${WORK}/k.json")
expect_contains("K + 1 %" "${k_out}" "check-deploy: controller DIFFERS at sample ${first} (t = ${first_t} s)")
file(READ "${WORK}/k.json" report)
string(JSON sample GET "${report}" u first_difference sample)
string(JSON verdict GET "${report}" verdict)
if(NOT sample EQUAL first OR NOT verdict STREQUAL "controller differs")
  message(FATAL_ERROR "k.json: first difference at ${sample} (expected ${first}), verdict '${verdict}'")
endif()
message(STATUS "K + 1 %: parts at sample ${first} (t = ${first_t} s), as the two logs' u do")

# ---- (3) the wrong rate: a log at 2e-4 s against gains tuned at 1e-4 s.
simulate("${WORK}/slow.csv" "${WORK}/tuned.json" "${plant}" --dt 2e-4)
check(slow 5 --gains "${WORK}/tuned.json" --plant "${plant}" --log "${WORK}/slow.csv" --reset-at r0)
expect_contains("2e-4 s log" "${slow_out}"
                "WRONG SAMPLE RATE: the log is sampled every 0.0002 s (5000 Hz) but the controller was built for 0.0001 s (10000 Hz")
expect_contains("2e-4 s log" "${slow_out}" "replayed at the log's 0.0002 s the controller MATCHES")
expect_contains("2e-4 s log" "${slow_out}" "controller DIFFERS: wrong sample rate (log 0.0002 s, tuned 0.0001 s)")
# Told the firmware is built for 2e-4 s (--dt), the same log agrees.
check(slow_dt 0 --gains "${WORK}/tuned.json" --plant "${plant}" --log "${WORK}/slow.csv" --reset-at r0 --dt 2e-4)
expect_contains("2e-4 s log, --dt 2e-4" "${slow_dt_out}" "controller MATCHES")

# ---- the right controller on another stage (the controller's copy is still paper-table2): the
# controller matches, the response does not: exit 6.
simulate("${WORK}/lab.csv" "${WORK}/tuned.json" "${SRC}/data/plants/lab-stage-true.json" --model "${plant}")
check(lab 6 --gains "${WORK}/tuned.json" --plant "${plant}" --log "${WORK}/lab.csv" --reset-at r0)
expect_contains("other stage" "${lab_out}" "controller MATCHES, but the stage BEHAVES DIFFERENTLY")
expect_contains("other stage" "${lab_out}" "settling time")

# ---- other column names (--columns) read the same log the same way.
file(READ "${WORK}/right.csv" right_text)
string(REGEX REPLACE "^t,r,u,y\n" "time,ref,cmd,pos\n" renamed "${right_text}")
file(WRITE "${WORK}/renamed.csv" "${renamed}")
check(renamed 0 --gains "${WORK}/tuned.json" --plant "${plant}" --log "${WORK}/renamed.csv" --reset-at r0
      --columns t=time,r=ref,u=cmd,y=pos)
expect_contains("--columns" "${renamed_out}" "controller MATCHES: max |du| = 0 V")
