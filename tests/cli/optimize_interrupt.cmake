# SPDX-License-Identifier: MIT
# Ctrl-C during `optimize`: SIGINT makes it write the best gains so far and the checkpoint and
# exit with 130; the same command then resumes from the checkpoint in the stage it stopped in (the
# global one: it replays the recorded evaluations) and ends with the gains of an uninterrupted run,
# bit for bit. The same checkpoint given to a run with another reference is refused (exit 2),
# naming the checkpoint and the first field that differs.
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
    --global-evals 400 --local-evals 20 --threads 2 --quiet)
# SIGINT goes to the run once its first checkpoint (5 evaluations) exists: by then the handler is
# installed whatever the machine's load (a fixed delay raced the start-up on a loaded CI machine),
# and 395 of its 400 global evaluations (~10 ms each) are still to come. The shell gives up after
# 60 s so a run that never checkpoints fails instead of hanging.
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

string(JSON stopped_stage GET "${c}" stage)

# Another run (smooth-step reference) is refused by the checkpoint, which stays as it was.
file(WRITE "${WORK}/smooth.json" "{\"reference\": \"smooth-step\"}")
execute_process(COMMAND ${cmd} --experiment "${WORK}/smooth.json" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err
                TIMEOUT 120)
if(NOT rc EQUAL 2)
  message(FATAL_ERROR "mismatched checkpoint: expected exit 2, got ${rc}\n${out}\n${err}")
endif()
string(FIND "${err}" "${WORK}/ckpt.json: written for another run: problem.experiment.reference" at)
if(at EQUAL -1)
  message(FATAL_ERROR "mismatched checkpoint: the message does not name the checkpoint and experiment.reference:\n${err}")
endif()
file(READ "${WORK}/ckpt.json" c2)
if(NOT c2 STREQUAL c)
  message(FATAL_ERROR "mismatched checkpoint: the refused run changed the checkpoint")
endif()

execute_process(COMMAND ${cmd} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 120)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "resume: exit ${rc}\n${out}\n${err}")
endif()
string(FIND "${err}" "resuming ${WORK}/ckpt.json: stopped in the ${stopped_stage} stage after ${evals} evaluations" at)
if(at EQUAL -1)
  message(FATAL_ERROR "resume: no 'resuming <checkpoint>: stopped in the ... stage after N evaluations' on screen:\n${err}")
endif()
file(READ "${WORK}/g.json" g)
string(JSON resumed GET "${g}" tuning resumed)
string(JSON replayed GET "${g}" tuning resumed_from replayed)
string(JSON total GET "${g}" tuning evaluations)
string(JSON stage GET "${g}" tuning stages 0 stage)
if(NOT resumed OR NOT stage STREQUAL "global" OR NOT replayed EQUAL evals OR NOT total GREATER evals)
  message(FATAL_ERROR "resume: resumed ${resumed}, first stage ${stage}, ${replayed} replayed, ${total} evaluations after ${evals}")
endif()

# The uninterrupted run: the same gains, to the last bit.
set(fresh ${cmd})
list(TRANSFORM fresh REPLACE "${WORK}/g.json" "${WORK}/g-fresh.json")
list(TRANSFORM fresh REPLACE "${WORK}/ckpt.json" "${WORK}/ckpt-fresh.json")
execute_process(COMMAND ${fresh} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 120)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "uninterrupted run: exit ${rc}\n${out}\n${err}")
endif()
file(READ "${WORK}/g-fresh.json" gf)
string(JSON gains_resumed GET "${g}" gains)
string(JSON gains_fresh GET "${gf}" gains)
string(JSON total_fresh GET "${gf}" tuning evaluations)
string(JSON cost_resumed GET "${g}" tuning best_cost)
string(JSON cost_fresh GET "${gf}" tuning best_cost)
if(NOT gains_resumed STREQUAL gains_fresh OR NOT total EQUAL total_fresh OR NOT cost_resumed STREQUAL cost_fresh)
  message(FATAL_ERROR "resumed and uninterrupted runs differ: ${total} vs ${total_fresh} evaluations, cost "
                      "${cost_resumed} vs ${cost_fresh}\n${gains_resumed}\n${gains_fresh}")
endif()
message(STATUS "optimize_interrupt: passed (${evals} evaluations before SIGINT in the ${stopped_stage} stage, "
               "${total} after resuming, equal to the uninterrupted run)")
