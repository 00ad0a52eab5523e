# SPDX-License-Identifier: MIT
# Ctrl-C during `optimize`: SIGINT makes it write the best gains so far and the checkpoint and
# exit with 130; the same command then resumes from the checkpoint (local stage) and finishes.
# cmake -DIDENTIFY=<exe> -DTUNE=<exe> -DSRC=<repo> -DWORK=<scratch> -P optimize_interrupt.cmake
cmake_minimum_required(VERSION 3.22)
foreach(var TUNE SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "optimize_interrupt.cmake: -D${var}=... is required")
  endif()
endforeach()
find_program(SH sh)
if(NOT SH)
  message(STATUS "SKIPPED: no POSIX sh (needed to send SIGINT)")
  return()
endif()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
set(cmd "${TUNE}" optimize --plant "${SRC}/data/plants/paper-table2.json" --out "${WORK}/g.json"
    --checkpoint "${WORK}/ckpt.json" --checkpoint-every 5 --duration 0.6 --step-time 0.2 --steady-window 0.1
    --global-evals 100000 --local-evals 20 --threads 2 --quiet)
# SIGINT goes to a run that would take minutes once its first checkpoint exists: by then the handler is
# installed whatever the machine's load (a fixed delay raced the start-up on a loaded CI machine). The
# shell gives up after 60 s so a run that never checkpoints fails instead of hanging.
set(interrupt [=[
"$@" &
pid=$!
n=0
while [ ! -f "$CKPT" ] && [ $n -lt 600 ]; do sleep 0.1; n=$((n+1)); done
kill -INT $pid
wait $pid
]=])
execute_process(COMMAND "${CMAKE_COMMAND}" -E env "CKPT=${WORK}/ckpt.json" "${SH}" -c "${interrupt}" sh ${cmd}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 120)
if(NOT rc EQUAL 130)
  message(FATAL_ERROR "SIGINT: expected exit 130, got ${rc}\n${out}\n${err}")
endif()
string(FIND "${err}" "interrupted" at)
if(at EQUAL -1)
  message(FATAL_ERROR "SIGINT: no 'interrupted' note on stderr: ${err}")
endif()
foreach(f g.json ckpt.json)
  if(NOT EXISTS "${WORK}/${f}")
    message(FATAL_ERROR "SIGINT: ${f} was not written")
  endif()
endforeach()
file(READ "${WORK}/g.json" g)
string(JSON interrupted GET "${g}" tuning interrupted)
if(NOT interrupted)
  message(FATAL_ERROR "tuning.interrupted: expected true, got ${interrupted}")
endif()
file(READ "${WORK}/ckpt.json" c)
string(JSON evals GET "${c}" evaluations)
if(evals LESS 1)
  message(FATAL_ERROR "checkpoint: ${evals} evaluations")
endif()
file(GLOB temporaries "${WORK}/*.tmp.*")
if(temporaries)
  message(FATAL_ERROR "temporaries left behind: ${temporaries}")
endif()

execute_process(COMMAND ${cmd} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 120)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "resume: exit ${rc}\n${out}\n${err}")
endif()
file(READ "${WORK}/g.json" g)
string(JSON resumed GET "${g}" tuning resumed)
string(JSON total GET "${g}" tuning evaluations)
string(JSON stage GET "${g}" tuning stages 0 stage)
if(NOT resumed OR NOT stage STREQUAL "local" OR NOT total GREATER evals)
  message(FATAL_ERROR "resume: resumed ${resumed}, first stage ${stage}, ${total} evaluations after ${evals}")
endif()
message(STATUS "optimize_interrupt: passed (${evals} evaluations before SIGINT, ${total} after resuming)")
