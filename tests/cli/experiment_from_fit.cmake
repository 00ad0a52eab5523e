# SPDX-License-Identifier: MIT
# The stage's own sample period and noise carried from the fit to the tuning and the header: a
# plant fitted to 1 kHz logs whose fit estimated 2 µm of noise makes `optimize` tune at 1e-3 s and
# 2e-6 m unless --dt/--noise say otherwise, and says where each came from in the gains file;
# `export` writes that period into the header, and refuses gains tuned at another period for this
# plant unless --dt is given.
# cmake -DTUNE=<exe> -DSRC=<repo> -DWORK=<scratch> -P experiment_from_fit.cmake
cmake_minimum_required(VERSION 3.22)
foreach(var TUNE SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "experiment_from_fit.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")

# A plant file with a fit section that describes two 1 kHz logs (the time stamps' rounding as a
# real CSV gives it) with 2.0 and 2.2 µm of estimated noise: the median is 2.2e-6 (upper median).
file(READ "${SRC}/data/plants/paper-table2.json" j)
string(JSON j SET "${j}" fit "{\"logs\": [{\"median_dt_s\": 0.0009999999999998899, \"noise_floor_m\": 2.0e-6},
                                          {\"median_dt_s\": 0.001, \"noise_floor_m\": 2.2e-6}]}")
file(WRITE "${WORK}/fitted-1khz.json" "${j}")

function(run_ok)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 300)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "exit ${rc}: ${ARGN}\n${out}\n${err}")
  endif()
  set(err "${err}" PARENT_SCOPE)
endfunction()

set(short --global-evals 6 --local-evals 3 --duration 0.6 --step-time 0.2 --steady-window 0.1 --threads 2)
run_ok("${TUNE}" optimize --plant "${WORK}/fitted-1khz.json" --controller pi-d --init "${SRC}/data/gains/start-pi-d.json"
       ${short} --out "${WORK}/g-1khz.json")
string(FIND "${err}" "sample period 0.001 s, as ${WORK}/fitted-1khz.json's logs" at)
if(at EQUAL -1)
  message(FATAL_ERROR "optimize did not say it took the logs' sample period:\n${err}")
endif()
file(READ "${WORK}/g-1khz.json" g)
string(JSON dt GET "${g}" tuning experiment dt_s)
string(JSON noise GET "${g}" tuning experiment lvdt_noise_rms_m)
string(JSON dt_origin GET "${g}" tuning experiment_origin dt_s)
if(NOT dt STREQUAL "0.001" OR NOT noise MATCHES "^2\\.20*1?e-06$" OR NOT dt_origin MATCHES "fitted-1khz.json: fit.logs \\(2 logs\\)")
  message(FATAL_ERROR "tuned at dt ${dt}, noise ${noise} (${dt_origin}); expected 0.001 s and 2.2e-06 m from the logs")
endif()

# Given explicitly, the flags win, and the file says so.
run_ok("${TUNE}" optimize --plant "${WORK}/fitted-1khz.json" --controller pi-d --init "${SRC}/data/gains/start-pi-d.json"
       ${short} --dt 2e-4 --noise 1e-6 --out "${WORK}/g-given.json")
file(READ "${WORK}/g-given.json" g)
string(JSON dt GET "${g}" tuning experiment dt_s)
string(JSON dt_origin GET "${g}" tuning experiment_origin dt_s)
string(JSON noise_origin GET "${g}" tuning experiment_origin lvdt_noise_rms_m)
if(NOT dt MATCHES "^0\\.00020*1?$" OR NOT dt_origin STREQUAL "--dt" OR NOT noise_origin STREQUAL "--noise")
  message(FATAL_ERROR "--dt 2e-4 --noise 1e-6: tuned at ${dt} (${dt_origin}, ${noise_origin})")
endif()

# export: the header is for the period tuned at, and says where it came from.
run_ok("${TUNE}" export --gains "${WORK}/g-1khz.json" --plant "${WORK}/fitted-1khz.json" --header "${WORK}/g.h")
file(READ "${WORK}/g.h" h)
if(NOT h MATCHES "#define PNEUTUNE_DT \\((0\\.001|1e-03)\\)" OR NOT h MATCHES "fitted-1khz.json: fit.logs")
  message(FATAL_ERROR "header for the 1 kHz stage: no PNEUTUNE_DT (0.001) with its origin:\n${h}")
endif()
# An untuned gains file takes the plant's logs' period.
run_ok("${TUNE}" export --gains "${SRC}/data/gains/start-pi-d.json" --plant "${WORK}/fitted-1khz.json"
       --header "${WORK}/untuned.h")
file(READ "${WORK}/untuned.h" h)
if(NOT h MATCHES "#define PNEUTUNE_DT \\((0\\.001|1e-03)\\)")
  message(FATAL_ERROR "untuned gains for the 1 kHz stage: expected PNEUTUNE_DT (0.001):\n${h}")
endif()
# Gains tuned at 2e-4 s for a 1 kHz stage: refused, naming both periods, unless --dt is given.
execute_process(COMMAND "${TUNE}" export --gains "${WORK}/g-given.json" --plant "${WORK}/fitted-1khz.json"
                        --header "${WORK}/wrong.h" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "tuned at dt (0.0002|2e-04) s, but .*fitted-1khz.json's fitted logs were sampled at 0.001 s"
   OR EXISTS "${WORK}/wrong.h")
  message(FATAL_ERROR "gains tuned at 2e-4 s exported for a 1 kHz stage: exit ${rc}\n${err}")
endif()
run_ok("${TUNE}" export --gains "${WORK}/g-given.json" --plant "${WORK}/fitted-1khz.json" --dt 2e-4
       --header "${WORK}/forced.h")
message(STATUS "experiment_from_fit: passed")
