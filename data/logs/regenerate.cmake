# SPDX-License-Identifier: MIT
# Regenerates the shipped synthetic lab-stage logs (data/logs/*.csv) with pneutune's own
# closed-loop simulator: the "lab stage" (data/plants/lab-stage-true.json) driven by the working
# default PPC-SMC gains whose model copy is the paper's Table 2 plant — what a lab would log
# before identification. Used by `./setup.sh logs` and by the ctest cli.data_logs_reproducible.
#   cmake -DTUNE=<pneutune-tune> -DSRC=<repo> -DOUT=<dir> -P data/logs/regenerate.cmake
# name, step [m], noise seed
set(cases p1mm 1e-3 11 m2mm -2e-3 12 p3mm 3e-3 13 m5mm -5e-3 14)
list(LENGTH cases n)
math(EXPR last "${n} - 1")
foreach(i RANGE 0 ${last} 3)
  math(EXPR j "${i} + 1")
  math(EXPR k "${i} + 2")
  list(GET cases ${i} name)
  list(GET cases ${j} step)
  list(GET cases ${k} seed)
  execute_process(
    COMMAND ${TUNE} simulate --plant ${SRC}/data/plants/lab-stage-true.json
            --model ${SRC}/data/plants/paper-table2.json --gains ${SRC}/data/gains/default-ppc-smc.json
            --step ${step} --noise 1e-6 --quantization 1e-7 --seed ${seed} --as-log --quiet
            --out ${OUT}/lab-step-${name}.csv
    RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "simulate for lab-step-${name} failed (${rc}): ${err}")
  endif()
endforeach()
