# SPDX-License-Identifier: MIT
# Golden fit on closed-loop logs made by the tuning tool (issue 4 acceptance):
#   pneutune-tune simulate --plant data/plants/lab-stage-true.json --gains data/gains/default-ppc-smc.json \
#       --as-log --step S --out log.csv                      (S = +5, -3, +8 mm; 1 µm LVDT noise)
#   pneutune-identify fit --plant data/plants/paper-table2.json --log ... --out fit.json
# lab-stage-true.json is Table 2 with the default-free parameters moved 20-40 %. Its valve pole
# (T_air = 0.060 s) and mechanical pole (m/sigma2 = 0.065 s) nearly coincide: the pole-swap trap.
# Checks: sigma2, K_air, T_air within 2 %, u_bias within 5 mV, Fc and Fs within 10 % (or listed as
# undetermined), fit % > 99.5 on every log and on a held-out log, the fit section, the plots.
cmake_minimum_required(VERSION 3.22)
foreach(var IDENTIFY TUNE SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "fit_closed_loop.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
set(truth "${SRC}/data/plants/lab-stage-true.json")

set(logs "")
set(i 0)
foreach(step 5e-3 -3e-3 8e-3 1e-3)
  math(EXPR i "${i} + 1")
  execute_process(
    COMMAND "${TUNE}" simulate --plant "${truth}" --gains "${SRC}/data/gains/default-ppc-smc.json" --as-log
            --step ${step} --seed ${i} --out "${WORK}/log${i}.csv" --quiet
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "simulate --as-log --step ${step} failed (${rc}):\n${out}${err}")
  endif()
endforeach()

execute_process(
  COMMAND "${IDENTIFY}" fit --plant "${SRC}/data/plants/paper-table2.json" --log "${WORK}/log1.csv"
          --log "${WORK}/log2.csv" --log "${WORK}/log3.csv" --validate "${WORK}/log4.csv"
          --out "${WORK}/fit.json" --plot "${WORK}/plots" --report "${WORK}/report.txt"
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "fit failed (${rc}):\n${out}${err}")
endif()
message(STATUS "${out}")
# Progress per iteration on stderr: cost, gradient norm, time.
if(NOT err MATCHES "iter [0-9]+  cost [0-9.e+]+  \\|g\\| [0-9.e+]+ .* s")
  message(FATAL_ERROR "no per-iteration progress on stderr:\n${err}")
endif()
foreach(want "95 % interval" "correlation" "parameters at a bound" "validation" "fit: wrote ${WORK}/fit.json")
  string(FIND "${out}" "${want}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "report lacks \"${want}\":\n${out}")
  endif()
endforeach()
file(READ "${WORK}/report.txt" report)
string(FIND "${out}" "${report}" at)
if(NOT at EQUAL 0)
  message(FATAL_ERROR "--report file is not the printed report")
endif()

file(READ "${WORK}/fit.json" json)
string(JSON undetermined GET "${json}" fit undetermined)
# Bounds from the acceptance: 2 % of the truth for sigma2 (230), K_air (52000), T_air (0.06);
# 5 mV around u_bias = 0.012 V; 10 % of Fc = 0.55 and Fs = 0.6 (unless listed undetermined).
macro(check_range key lo hi)
  string(JSON v GET "${json}" fit estimates ${key})
  if(v LESS ${lo} OR v GREATER ${hi})
    message(FATAL_ERROR "${key} = ${v}, expected within [${lo}, ${hi}]\n${out}")
  endif()
endmacro()
check_range(sigma2 225.4 234.6)
check_range(K_air 50960 53040)
check_range(T_air 0.0588 0.0612)
check_range(u_bias 0.007 0.017)
string(JSON fc GET "${json}" friction Fc)
string(JSON fs GET "${json}" friction Fs)
if(NOT undetermined MATCHES "Fc" AND (fc LESS 0.495 OR fc GREATER 0.605))
  message(FATAL_ERROR "Fc = ${fc}, expected within 10 % of 0.55")
endif()
if(NOT undetermined MATCHES "Fc|dF" AND (fs LESS 0.54 OR fs GREATER 0.66))
  message(FATAL_ERROR "Fs = ${fs}, expected within 10 % of 0.6")
endif()

# The fit section (docs/file-formats.md): free set, estimates, standard errors, fit %, files with SHA-256,
# tool, date, termination.
foreach(key free estimates standard_errors correlation logs tool date termination cost iterations)
  string(JSON t ERROR_VARIABLE jerr TYPE "${json}" fit ${key})
  if(jerr)
    message(FATAL_ERROR "fit section lacks '${key}': ${jerr}")
  endif()
endforeach()
string(JSON tool GET "${json}" fit tool)
if(NOT tool MATCHES "^pneutune-identify [0-9]+\\.[0-9]+")
  message(FATAL_ERROR "fit.tool = '${tool}'")
endif()
string(JSON nlogs LENGTH "${json}" fit logs)
if(NOT nlogs EQUAL 3)
  message(FATAL_ERROR "fit.logs has ${nlogs} entries, expected 3")
endif()
math(EXPR last "${nlogs} - 1")
foreach(k RANGE ${last})
  string(JSON sha GET "${json}" fit logs ${k} sha256)
  string(JSON pct GET "${json}" fit logs ${k} fit_percent)
  if(NOT sha MATCHES "^[0-9a-f]+$")
    message(FATAL_ERROR "log ${k}: sha256 '${sha}'")
  endif()
  string(LENGTH "${sha}" len)
  if(NOT len EQUAL 64)
    message(FATAL_ERROR "log ${k}: sha256 has ${len} characters")
  endif()
  if(NOT pct GREATER 99.5)
    message(FATAL_ERROR "log ${k}: fit ${pct} %, expected > 99.5 %")
  endif()
endforeach()
string(JSON vpct GET "${json}" fit validation 0 fit_percent)
if(NOT vpct GREATER 99.5)
  message(FATAL_ERROR "held-out log: fit ${vpct} %, expected > 99.5 %")
endif()
# The fitted file is a valid plant file: replay accepts it.
execute_process(
  COMMAND "${IDENTIFY}" replay --plant "${WORK}/fit.json" --input "${WORK}/log4.csv" --out "${WORK}/replay.csv" --quiet
  RESULT_VARIABLE rc OUTPUT_VARIABLE rout ERROR_VARIABLE rerr)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "replay does not accept the fitted plant file (${rc}):\n${rout}${rerr}")
endif()
# Plots: gnuplot-nox is a dependency (setup.sh); without it the report says so.
find_program(GNUPLOT gnuplot)
foreach(k 1 2 3 4)
  if(NOT EXISTS "${WORK}/plots/log${k}-fit.csv")
    message(FATAL_ERROR "plot data ${WORK}/plots/log${k}-fit.csv missing")
  endif()
  # The images: PNG through the terminal compare uses (pngcairo or png), and an SVG beside it.
  foreach(ext png svg)
    if(GNUPLOT AND NOT EXISTS "${WORK}/plots/log${k}-fit.${ext}")
      message(FATAL_ERROR "gnuplot is installed but ${WORK}/plots/log${k}-fit.${ext} is missing")
    endif()
  endforeach()
endforeach()
if(NOT GNUPLOT AND NOT out MATCHES "gnuplot is not installed")
  message(FATAL_ERROR "no gnuplot and no note about it in the report")
endif()
# Last, once every other check has passed: without gnuplot the SVG check did not run, and ctest
# reports the test skipped rather than passed (SKIP_REGULAR_EXPRESSION, tests/CMakeLists.txt).
if(NOT GNUPLOT)
  message(STATUS "SKIPPED: gnuplot not installed, the plot images were not checked (all else passed)")
endif()
