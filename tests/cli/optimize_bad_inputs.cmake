# SPDX-License-Identifier: MIT
# Bad `optimize` inputs exit with 2 and a message naming the problem, before any simulation, and
# write nothing.
# cmake -DIDENTIFY=<exe> -DTUNE=<exe> -DSRC=<repo> -DWORK=<scratch> -P optimize_bad_inputs.cmake
cmake_minimum_required(VERSION 3.22)
foreach(var TUNE SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "optimize_bad_inputs.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
set(plant "${SRC}/data/plants/paper-table2.json")
file(SHA256 "${plant}" before)
set(base optimize --plant "${plant}" --out "${WORK}/out.json" --duration 0.6 --step-time 0.2 --steady-window 0.1 --global-evals 5
    --local-evals 5 --quiet)
file(WRITE "${WORK}/ckpt-other.json" "{\"format\": \"pneutune-tune checkpoint\", \"format_version\": 2, \"fingerprint\": \"0000000000000000\", \"problem\": {\"controller\": \"pi-d\"}, \"stage\": \"global\", \"evaluations\": 1, \"best_x\": [0.5,0.5,0.5,0.5,0.5,0.5,0.5], \"best_cost\": 1, \"best_penalized\": 1, \"journal\": [[[0.5,0.5,0.5,0.5,0.5,0.5,0.5], 1, [], []]]}")

set(cases
  "--controller|lqr|expected ppc-smc, pi-d or pdd2"
  "--bound|K=5:1|LOWER < UPPER"
  "--bound|g_s=1:50|g_s_ratio"
  "--bound|g_s_ratio=0.5:1.5|inside (0, 1)"
  "--free|nonsense|--free nonsense"
  "--global|LD_MMA|global algorithm"
  "--local|GN_CRS2_LM|local algorithm"
  "--steps|0|--steps"
  "--steps|80mm|p0"
  "--robust|cube:3|--robust"
  "--aggregate|mean|--aggregate"
  "--budget|huge|--budget"
  "--constraints|nlopt|does not support inequality constraints"
  "--checkpoint|${WORK}/ckpt-other.json|ckpt-other.json: written for another run: problem.controller: \"pi-d\" in the checkpoint, \"ppc-smc\" in this run"
  "--out|${plant}|")
set(failures "")
foreach(c IN LISTS cases)
  string(REPLACE "|" ";" parts "${c}")
  list(GET parts 0 flag)
  list(GET parts 1 value)
  list(GET parts 2 expected)
  set(args ${base})
  if(flag STREQUAL "--out")
    list(REMOVE_ITEM args "${WORK}/out.json")
    list(REMOVE_ITEM args "--out")
  endif()
  execute_process(COMMAND "${TUNE}" ${args} ${flag} ${value} RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err TIMEOUT 30)
  if(NOT rc EQUAL 2)
    list(APPEND failures "${flag} ${value}: exit ${rc} (want 2): ${err}")
  else()
    string(FIND "${err}" "${expected}" at)
    if(at EQUAL -1)
      list(APPEND failures "${flag} ${value}: message lacks '${expected}': ${err}")
    endif()
  endif()
  if(EXISTS "${WORK}/out.json")
    list(APPEND failures "${flag} ${value}: wrote out.json")
    file(REMOVE "${WORK}/out.json")
  endif()
endforeach()
file(SHA256 "${plant}" after)
if(NOT after STREQUAL before)
  list(APPEND failures "--out pointing at the plant file modified it")
endif()
list(LENGTH failures n)
if(n GREATER 0)
  string(REPLACE ";" "\n  " report "${failures}")
  message(FATAL_ERROR "optimize_bad_inputs: ${n} failure(s):\n  ${report}")
endif()
message(STATUS "optimize_bad_inputs: passed")
