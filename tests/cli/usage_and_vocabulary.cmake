# SPDX-License-Identifier: MIT
# Issue 13's first list, each bullet a check that would have caught it:
# - exit codes: every CLI usage error exits 2 (not CLI11's 104/106/109/114) naming the flag;
#   an unknown command lists the valid ones; --help and --version exit 0;
# - one vocabulary: --list-vars units = the exported header's units (g_d 1/s^2, b0 1/s);
#   REQUIRED shown on optimize's required options; --quiet = no progress on stderr, results still
#   printed (simulate, compare, replay, optimize); chattering in V/s in simulate and compare, the
#   metrics file's chattering_V in V and chattering_V_per_s in V/s;
#   compare --title reaches the plot; compare takes simulate's experiment flags (--dt,
#   --reference, --quantization); the metrics file's sample count is the run's; --threads -1
#   refused.
cmake_minimum_required(VERSION 3.22)
foreach(var IDENTIFY TUNE SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "usage_and_vocabulary.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
set(plant "${SRC}/data/plants/paper-table2.json")
set(gains "${SRC}/data/gains/default-ppc-smc.json")
set(log "${SRC}/tests/data/replay_step_10khz.csv")

# expect(<name> <rc> <substring> <exe> <args>...): exit code and a substring of stdout+stderr.
function(expect name want_rc want exe)
  execute_process(COMMAND "${exe}" ${ARGN} WORKING_DIRECTORY "${WORK}" RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err TIMEOUT 120)
  if(NOT rc EQUAL want_rc)
    message(FATAL_ERROR "${name}: exit ${rc}, expected ${want_rc}:\n${out}${err}")
  endif()
  string(FIND "${out}${err}" "${want}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "${name}: output lacks \"${want}\":\n${out}${err}")
  endif()
  set(${name}_out "${out}" PARENT_SCOPE)
  set(${name}_err "${err}" PARENT_SCOPE)
endfunction()

# ---- exit codes
expect(unknown_tune 2 "unknown command 'frobnicate'; the commands are: simulate, export, optimize, compare"
       "${TUNE}" frobnicate)
expect(unknown_identify 2 "unknown command 'frob'; the commands are: replay, fit, diff" "${IDENTIFY}" frob)
expect(no_command 2 "the commands are: replay, fit, diff" "${IDENTIFY}")
expect(unknown_flag 2 "--no-such-flag" "${TUNE}" simulate --plant "${plant}" --gains "${gains}" --out x.csv
       --no-such-flag)
expect(missing_required 2 "--input is required" "${IDENTIFY}" replay --plant "${plant}" --out x.csv)
expect(not_a_number 2 "--max-iterations" "${IDENTIFY}" fit --plant "${plant}" --log "${log}" --max-iterations abc)
expect(extra_positional 2 "stray" "${TUNE}" compare --plant "${plant}" --gains "${gains}" stray)
expect(threads_fit 2 "--threads" "${IDENTIFY}" fit --plant "${plant}" --log "${log}" --threads -1)
expect(threads_optimize 2 "--threads" "${TUNE}" optimize --plant "${plant}" --out g.json --threads -1)
expect(threads_compare 2 "--threads" "${TUNE}" compare --plant "${plant}" --gains "${gains}" --threads -1)
expect(help_tune 0 "optimize" "${TUNE}" --help)
expect(help_sub 0 "--units" "${IDENTIFY}" fit --help)
expect(version 0 "pneutune-identify" "${IDENTIFY}" --version)
if(EXISTS "${WORK}/g.json" OR EXISTS "${WORK}/x.csv")
  message(FATAL_ERROR "a refused command wrote an output")
endif()

# ---- REQUIRED on optimize's required options (they are not CLI11-required: --list-vars runs alone)
expect(optimize_help 0 "REQUIRED" "${TUNE}" optimize --help)
foreach(flag --plant --out)
  if(NOT optimize_help_out MATCHES "\n *${flag} [^\n]*REQUIRED")
    message(FATAL_ERROR "optimize --help: ${flag} is not marked REQUIRED:\n${optimize_help_out}")
  endif()
endforeach()

# ---- units: --list-vars and the exported header agree, variable by variable
expect(list_vars 0 "g_d" "${TUNE}" optimize --list-vars --controller ppc-smc)
expect(header 0 "" "${TUNE}" export --gains "${gains}" --header "${WORK}/gains.h")
file(READ "${WORK}/gains.h" header)
string(REPLACE "\n" ";" lines "${list_vars_out}")
set(compared 0)
foreach(line IN LISTS lines)
  if(line MATCHES "^  ([A-Za-z_0-9]+) +\\[[^]]*\\] ([^ ]+) (log|lin)")
    set(name "${CMAKE_MATCH_1}")
    set(unit "${CMAKE_MATCH_2}")
    string(TOUPPER "${name}" upper)
    if(header MATCHES "\\[([^]\n]*)\\] \\(paper: [^\n]*\n#define PNEUTUNE_${upper} ")
      if(NOT CMAKE_MATCH_1 STREQUAL unit)
        message(FATAL_ERROR "${name}: --list-vars says [${unit}], the header [${CMAKE_MATCH_1}]")
      endif()
      math(EXPR compared "${compared} + 1")
    endif()
  endif()
endforeach()
if(compared LESS 8)
  message(FATAL_ERROR "compared the units of only ${compared} variables:\n${list_vars_out}\n${header}")
endif()
foreach(want "g_d +\\[[^]]*\\] 1/s\\^2 " "b0 +\\[[^]]*\\] 1/s ")
  if(NOT list_vars_out MATCHES "${want}")
    message(FATAL_ERROR "--list-vars: no match for ${want}:\n${list_vars_out}")
  endif()
endforeach()

# ---- --quiet: no progress on stderr, results still printed; the metrics' samples are the run's
expect(sim_quiet 0 "30001 samples at 10000 Hz" "${TUNE}" simulate --plant "${plant}" --gains "${gains}"
       --out "${WORK}/trace.csv" --metrics "${WORK}/m.json" --quiet)
if(NOT sim_quiet_err STREQUAL "")
  message(FATAL_ERROR "simulate --quiet wrote to stderr:\n${sim_quiet_err}")
endif()
if(NOT sim_quiet_out MATCHES "settling time +[0-9.]+ s \\(±2 % band = ±20 um\\)"
   OR NOT sim_quiet_out MATCHES "chattering [0-9.e+-]+ V/s")
  message(FATAL_ERROR "simulate --quiet: no metrics, a settling time without its band, or chattering not "
                      "in V/s:\n${sim_quiet_out}")
endif()
file(READ "${WORK}/m.json" metrics)
string(JSON samples GET "${metrics}" samples)
if(NOT samples EQUAL 30001)
  message(FATAL_ERROR "metrics file: samples = ${samples}, the run has 30001 (console: ${sim_quiet_out})")
endif()
# One unit per key: chattering_V is the total variation [V], chattering_V_per_s what the console
# prints in V/s (both printed: "chattering <V/s> V/s (total variation <V> V)").
string(JSON chat_v GET "${metrics}" chattering_V)
string(JSON chat_v_s GET "${metrics}" chattering_V_per_s)
if(NOT sim_quiet_out MATCHES "chattering ([0-9.e+-]+) V/s \\(total variation ([0-9.e+-]+) V\\)")
  message(FATAL_ERROR "simulate: chattering not printed in V/s with its total variation in V:\n${sim_quiet_out}")
endif()
set(console_v_s "${CMAKE_MATCH_1}")
set(console_v "${CMAKE_MATCH_2}")
# A 3 s run: the index [V/s] is a third of the total variation [V], in the file and on the console.
if(NOT chat_v_s LESS chat_v OR NOT console_v_s LESS console_v)
  message(FATAL_ERROR "chattering: ${chat_v_s} V/s is not below ${chat_v} V over a 3 s run (console: "
                      "${console_v_s} V/s, ${console_v} V)")
endif()
string(JSON scored GET "${metrics}" scored_samples)
if(NOT sim_quiet_out MATCHES "\\(${scored} scored from the step on\\)")
  message(FATAL_ERROR "scored_samples ${scored} is not what the console says:\n${sim_quiet_out}")
endif()

# ---- compare: simulate's experiment flags, --title into the plot, --quiet prints the table
expect(cmp 0 "chattering [V/s]" "${TUNE}" compare --plant "${plant}" --gains "${gains}" --out-dir "${WORK}/cmp"
       --dt 2e-4 --duration 1.5 --step-time 0.5 --reference smooth-step --rise-time 0.02 --quantization 1e-7
       --steady-window 0.2 --title "Lab stage, run 7" --plot-stride 20 --quiet)
if(NOT cmp_err STREQUAL "")
  message(FATAL_ERROR "compare --quiet wrote to stderr:\n${cmp_err}")
endif()
if(NOT cmp_out MATCHES "1.5 s run at 5000 Hz")
  message(FATAL_ERROR "compare --dt 2e-4 --duration 1.5 not applied:\n${cmp_out}")
endif()
file(READ "${WORK}/cmp/compare.md" md)
string(FIND "${md}" "### Lab stage, run 7" at)
if(at EQUAL -1)
  message(FATAL_ERROR "compare.md lacks the title:\n${md}")
endif()
file(READ "${WORK}/cmp/compare.gp" gp)
string(FIND "${gp}" "multiplot layout 4,1 title 'Lab stage, run 7 (" at)
if(at EQUAL -1)
  message(FATAL_ERROR "compare --title does not reach the plot script:\n${gp}")
endif()
expect(cmp_bad_ref 2 "reference" "${TUNE}" compare --plant "${plant}" --gains "${gains}" --out-dir "${WORK}/cmp2"
       --reference zigzag)

# ---- optimize --quiet: no progress lines, the summary still printed
expect(opt_quiet 0 "optimize: wrote" "${TUNE}" optimize --plant "${plant}" --out "${WORK}/g.json" --duration 0.6
       --step-time 0.2 --steady-window 0.1 --global-evals 10 --local-evals 5 --progress-interval 0 --quiet)
if(NOT opt_quiet_err STREQUAL "" OR NOT opt_quiet_out MATCHES "cost: start")
  message(FATAL_ERROR "optimize --quiet: stderr '${opt_quiet_err}', stdout:\n${opt_quiet_out}")
endif()

# ---- replay --quiet: the same meaning
expect(replay_quiet 0 "y fit" "${IDENTIFY}" replay --plant "${plant}" --input "${log}" --out "${WORK}/sim.csv" --quiet)
if(NOT replay_quiet_err STREQUAL "")
  message(FATAL_ERROR "replay --quiet wrote to stderr:\n${replay_quiet_err}")
endif()
message(STATUS "usage and vocabulary: all checks passed (${compared} units compared)")
