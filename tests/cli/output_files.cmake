# SPDX-License-Identifier: MIT
# How outputs are written (io/atomic_file.h), seen from the command line: a device or FIFO named
# as the output is written to, not replaced by a regular file; a symbolic link keeps pointing at
# its file, which gets the content and keeps its permissions; a run stopped by SIGINT or SIGTERM
# leaves the previous output as it was and no "<out>.tmp.*" behind; an output given as "" is
# refused naming its flag.
cmake_minimum_required(VERSION 3.22)
foreach(var IDENTIFY TUNE SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "output_files.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
set(plant "${SRC}/data/plants/paper-table2.json")
set(gains "${SRC}/data/gains/default-ppc-smc.json")
set(log "${SRC}/tests/data/replay_step_10khz.csv")

function(expect_no_temporaries what)
  file(GLOB left "${WORK}/*.tmp.*")
  if(left)
    message(FATAL_ERROR "${what}: temporary files left behind: ${left}")
  endif()
endfunction()

# replay --out <link>: must succeed and leave the link a link.
function(replay_keeps_link link what)
  execute_process(COMMAND "${IDENTIFY}" replay --plant "${plant}" --input "${log}" --out "${link}"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "replay --out <${what}> failed (${rc}): ${out}${err}")
  endif()
  if(NOT IS_SYMLINK "${link}")
    message(FATAL_ERROR "replay --out <${what}> replaced the link by a regular file")
  endif()
  expect_no_temporaries("replay --out <${what}>")
endfunction()

# 1. A symbolic link to /dev/null (never /dev/null itself: a regression would replace the
#    machine's device). Before the fix the link was replaced by a regular file with the output.
file(CREATE_LINK /dev/null "${WORK}/to-null.csv" SYMBOLIC RESULT link_rc)
if(NOT link_rc EQUAL 0)
  message(FATAL_ERROR "cannot create a symbolic link in ${WORK}: ${link_rc}")
endif()
replay_keeps_link("${WORK}/to-null.csv" "a link to /dev/null")
execute_process(COMMAND test -c /dev/null RESULT_VARIABLE is_char)
if(NOT is_char EQUAL 0)
  message(FATAL_ERROR "/dev/null is no longer a character device")
endif()

# 2. A symbolic link to a regular file with mode 600: the file gets the output, the link stays.
file(WRITE "${WORK}/real.csv" "old\n")
file(CHMOD "${WORK}/real.csv" PERMISSIONS OWNER_READ OWNER_WRITE)
file(CREATE_LINK real.csv "${WORK}/link.csv" SYMBOLIC)
replay_keeps_link("${WORK}/link.csv" "a link to a file")
file(STRINGS "${WORK}/real.csv" head LIMIT_COUNT 1)
if(NOT head STREQUAL "t,u,y,v,p,z,h")
  message(FATAL_ERROR "the file the link names did not get the output (starts with \"${head}\")")
endif()
execute_process(COMMAND stat -c %a "${WORK}/real.csv" OUTPUT_VARIABLE mode OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT mode STREQUAL "600")
  message(FATAL_ERROR "the output's permissions changed from 600 to ${mode}")
endif()

# 3. An output path given as "" is refused while parsing, naming the flag (it passed for "not
#    given", or failed only when the file was opened, after the work, naming no flag).
#    The command ends with the flag; "" is appended here (an empty list element would be dropped).
function(expect_empty_refused flag)
  execute_process(COMMAND ${ARGN} "" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 2 OR NOT "${err}" MATCHES "error: ${flag}: expected a (file name|folder), got \"\"")
    message(FATAL_ERROR "${flag} \"\": expected exit 2 naming ${flag}, got ${rc}: ${out}${err}")
  endif()
endfunction()
expect_empty_refused(--out "${IDENTIFY}" replay --plant "${plant}" --input "${log}" --out)
expect_empty_refused(--out "${IDENTIFY}" fit --plant "${plant}" --log "${log}" --out)
expect_empty_refused(--report "${IDENTIFY}" fit --plant "${plant}" --log "${log}" --report)
expect_empty_refused(--plot "${IDENTIFY}" fit --plant "${plant}" --log "${log}" --plot)
expect_empty_refused(--out "${TUNE}" simulate --plant "${plant}" --gains "${gains}" --out)
expect_empty_refused(--metrics "${TUNE}" simulate --plant "${plant}" --gains "${gains}" --metrics)
expect_empty_refused(--out "${TUNE}" optimize --plant "${plant}" --out)
expect_empty_refused(--checkpoint "${TUNE}" optimize --plant "${plant}" --out "${WORK}/g.json" --checkpoint)
expect_empty_refused(--out-dir "${TUNE}" compare --plant "${plant}" --gains "${gains}" --out-dir)
expect_empty_refused(--header "${TUNE}" export --gains "${gains}" --header)
expect_empty_refused(--json "${TUNE}" export --gains "${gains}" --json)
expect_empty_refused(--plant "${TUNE}" export --gains "${gains}" --json "${WORK}/g.json" --plant)

# 4. Stopped by a signal while the output is being written: a 30,000 s simulation (3e8 samples,
#    minutes) stopped after 2 s; the previous output stays, no temporary is left.
find_program(TIMEOUT timeout)
if(NOT TIMEOUT)
  message(STATUS "SKIPPED: the signal cases need coreutils' timeout")
  return()
endif()
foreach(sig INT TERM)
  file(WRITE "${WORK}/sim-${sig}.csv" "previous\n")
  execute_process(COMMAND "${TIMEOUT}" -s ${sig} 2 "${TUNE}" simulate --plant "${plant}" --gains "${gains}"
                          --duration 30000 --quiet --out "${WORK}/sim-${sig}.csv"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 124)
    message(FATAL_ERROR "simulate --duration 30000 under timeout -s ${sig} 2: expected to be stopped "
                        "(timeout's status 124), got ${rc}: ${out}${err}")
  endif()
  file(READ "${WORK}/sim-${sig}.csv" kept)
  if(NOT kept STREQUAL "previous\n")
    message(FATAL_ERROR "SIG${sig} during simulate: the previous output was not kept")
  endif()
  expect_no_temporaries("SIG${sig} during simulate")
endforeach()
message(STATUS "outputs: devices written, links kept, permissions kept, nothing left by SIGINT/SIGTERM")
