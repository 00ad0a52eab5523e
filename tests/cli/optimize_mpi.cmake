# SPDX-License-Identifier: MIT
# `mpirun -np N pneutune-tune optimize`: the scenarios of each evaluation are spread over the ranks
# and gathered into fixed slots on rank 0, so 2 and 3 ranks give the gains and cost of the 1-rank
# run exactly (same bits); a SIGTERM to one worker rank stops the whole run with the best gains so
# far written and exit 143. Skipped when pneutune was built without MPI or mpirun is missing.
# cmake -DTUNE=<exe> -DSRC=<repo> -DWORK=<scratch> -DHAVE_MPI=ON -DMPIEXEC=<mpirun> -P optimize_mpi.cmake
cmake_minimum_required(VERSION 3.22)
foreach(var TUNE SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "optimize_mpi.cmake: -D${var}=... is required")
  endif()
endforeach()
if(NOT HAVE_MPI)
  message(STATUS "SKIPPED: pneutune was built without MPI (install libopenmpi-dev and reconfigure)")
  return()
endif()
if(NOT MPIEXEC OR NOT EXISTS "${MPIEXEC}")
  message(STATUS "SKIPPED: MPI launcher not found (MPIEXEC='${MPIEXEC}')")
  return()
endif()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")

# CI runs as root: OpenMPI refuses that unless told (flag and environment), and the machine may
# have fewer cores than ranks (--oversubscribe also makes idle ranks yield the core).
set(mpi_env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1)
set(mpi_flags --allow-run-as-root --oversubscribe)
# A small problem: 4 scenarios (±1, ±3 mm) of 0.6 s runs; 60 + 20 evaluations.
set(args optimize --plant "${SRC}/data/plants/paper-table2.json" --controller ppc-smc --duration 0.6
    --step-time 0.2 --steady-window 0.1 --global-evals 60 --local-evals 20 --seed 3 --quiet)

function(read_result file out_gains out_cost out_evals out_ranks)
  file(READ "${file}" g)
  string(JSON gains GET "${g}" gains)
  string(JSON cost GET "${g}" tuning best_cost)
  string(JSON evals GET "${g}" tuning evaluations)
  string(JSON ranks GET "${g}" tuning run mpi_ranks)
  set(${out_gains} "${gains}" PARENT_SCOPE)
  set(${out_cost} "${cost}" PARENT_SCOPE)
  set(${out_evals} "${evals}" PARENT_SCOPE)
  set(${out_ranks} "${ranks}" PARENT_SCOPE)
endfunction()

# Without and with --early-stop: a stopped run depends only on its own scenario and the incumbent
# rank 0 broadcasts with the gains, so the ranks stop at the same samples as the 1-rank run.
foreach(es off on)
  # 1 rank: the binary run directly (no launcher: MPI is not even initialized), 2 threads.
  execute_process(COMMAND "${TUNE}" ${args} --early-stop ${es} --threads 2 --out "${WORK}/g1${es}.json" RESULT_VARIABLE rc
                  OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 300)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "1 rank: exit ${rc}\n${out}\n${err}")
  endif()
  read_result("${WORK}/g1${es}.json" gains1 cost1 evals1 ranks1)
  file(READ "${WORK}/g1${es}.json" _g)
  string(JSON stops1 GET "${_g}" tuning early_stops evaluations)
  if(es STREQUAL "on" AND stops1 EQUAL 0)
    message(FATAL_ERROR "early stop on: no evaluation was stopped early (the test then checks nothing)")
  endif()
  if(NOT ranks1 EQUAL 1)
    message(FATAL_ERROR "1 rank: tuning.run.mpi_ranks: expected 1, got ${ranks1}")
  endif()

  # 2 ranks (2 scenarios each, 1 thread) and 3 ranks (2 + 1 + 1 scenarios, uneven slots).
  foreach(np 2 3)
    execute_process(COMMAND ${CMAKE_COMMAND} -E env ${mpi_env} "${MPIEXEC}" ${mpi_flags} -np ${np} "${TUNE}" ${args}
                            --early-stop ${es} --threads 1 --out "${WORK}/g${np}${es}.json"
                    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 300)
    if(NOT rc EQUAL 0)
      message(FATAL_ERROR "${np} ranks: exit ${rc}\n${out}\n${err}")
    endif()
    read_result("${WORK}/g${np}${es}.json" gains cost evals ranks)
    file(READ "${WORK}/g${np}${es}.json" _g)
    string(JSON stops GET "${_g}" tuning early_stops evaluations)
    if(NOT stops EQUAL stops1)
      message(FATAL_ERROR "${np} ranks, early stop ${es}: ${stops} evaluations stopped early, 1 rank: ${stops1}")
    endif()
    if(NOT ranks EQUAL np)
      message(FATAL_ERROR "${np} ranks: tuning.run.mpi_ranks: expected ${np}, got ${ranks}")
    endif()
    if(NOT gains STREQUAL gains1)
      message(FATAL_ERROR "${np} ranks, early stop ${es}: gains differ from the 1-rank run\n1: ${gains1}\n${np}: ${gains}")
    endif()
    if(NOT cost STREQUAL cost1 OR NOT evals STREQUAL evals1)
      message(FATAL_ERROR "${np} ranks: cost ${cost} after ${evals} evaluations, 1 rank: ${cost1} after ${evals1}")
    endif()
    file(GLOB extra "${WORK}/*.tmp.*")
    if(extra)
      message(FATAL_ERROR "${np} ranks: temporaries left behind: ${extra}")
    endif()
  endforeach()
endforeach()

# A bad input on the ranks: every rank names it, and all end with exit 2 (MPI_Abort) instead of
# waiting for a round that never comes.
execute_process(COMMAND ${CMAKE_COMMAND} -E env ${mpi_env} "${MPIEXEC}" ${mpi_flags} -np 2 "${TUNE}" optimize
                        --plant "${WORK}/missing.json" --out "${WORK}/never.json"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 120)
string(FIND "${err}" "missing.json" named)
if(NOT rc EQUAL 2 OR named EQUAL -1 OR EXISTS "${WORK}/never.json")
  message(FATAL_ERROR "bad input on 2 ranks: expected exit 2 naming the file, got ${rc}\n${err}")
endif()

# SIGTERM to the worker rank only (as a scheduler or a user on another node would): rank 0 learns
# of it with the next round, stops, writes the best gains so far and the checkpoint, exits 143.
find_program(SH sh)
if(NOT SH)
  message(STATUS "optimize_mpi: no sh, the interrupt case is not run")
else()
  set(long optimize --plant "${SRC}/data/plants/paper-table2.json" --duration 0.6 --step-time 0.2
      --steady-window 0.1 --global-evals 100000 --local-evals 20 --threads 1 --quiet
      --out "${WORK}/gi.json" --checkpoint "${WORK}/ci.json" --checkpoint-every 5)
  string(REPLACE ";" " " long_text "${long}")
  set(MPI_ENV "${mpi_env}")
  string(REPLACE ";" " " MPI_ENV "${MPI_ENV}")
  string(CONFIGURE [=[
@CMAKE_COMMAND@ -E env @MPI_ENV@ '@MPIEXEC@' --allow-run-as-root --oversubscribe -np 2 '@TUNE@' @long_text@ &
launcher=$!
# Find rank 1 among the processes the launcher started (OMPI_COMM_WORLD_RANK in its environment).
worker=''
for i in $(seq 1 100); do
  for p in $(ls /proc | grep -E '^[0-9]+$'); do
    if tr '\0' '\n' < /proc/$p/environ 2>/dev/null | grep -qx OMPI_COMM_WORLD_RANK=1; then
      if tr '\0' ' ' < /proc/$p/cmdline 2>/dev/null | grep -q '@WORK@/gi.json'; then worker=$p; fi
    fi
  done
  [ -n "$worker" ] && break
  sleep 0.1
done
[ -z "$worker" ] && { echo 'rank 1 not found'; kill $launcher; exit 97; }
# Rank 0's first checkpoint means both ranks are in the tuning rounds, handlers installed (a fixed
# delay raced the start-up on a loaded machine).
n=0
while [ ! -f '@WORK@/ci.json' ] && [ $n -lt 600 ]; do sleep 0.1; n=$((n+1)); done
kill -TERM $worker
wait $launcher
]=] script @ONLY)
  file(WRITE "${WORK}/interrupt.sh" "${script}")
  execute_process(COMMAND "${SH}" "${WORK}/interrupt.sh" RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err TIMEOUT 120)
  if(NOT rc EQUAL 143)
    message(FATAL_ERROR "SIGTERM to rank 1: expected exit 143, got ${rc}\n${out}\n${err}")
  endif()
  foreach(f gi.json ci.json)
    if(NOT EXISTS "${WORK}/${f}")
      message(FATAL_ERROR "SIGTERM to rank 1: ${f} was not written\n${err}")
    endif()
  endforeach()
  file(READ "${WORK}/gi.json" g)
  string(JSON interrupted GET "${g}" tuning interrupted)
  string(JSON ievals GET "${g}" tuning evaluations)
  if(NOT interrupted OR ievals GREATER_EQUAL 100020)
    message(FATAL_ERROR "SIGTERM to rank 1: tuning.interrupted ${interrupted} after ${ievals} evaluations")
  endif()
endif()
message(STATUS "optimize_mpi: passed (2 and 3 ranks = 1 rank: cost ${cost1} after ${evals1} evaluations; "
               "SIGTERM to rank 1 stopped the run after ${ievals} evaluations)")
