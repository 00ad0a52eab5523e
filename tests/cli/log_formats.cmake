# SPDX-License-Identifier: MIT
# Logs as DSPs write them (issue 13): a log in ms and mm, ';'-separated, with a comment line
# before the header, is read with --columns/--units (separator and comments by default) into the
# same SI data as the original, fitted, and the way it was read is in the fit section's
# provenance. Also: a failure to write one output (--report) does not drop another (--out).
cmake_minimum_required(VERSION 3.22)
foreach(var IDENTIFY SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "log_formats.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
set(plant "${SRC}/data/plants/paper-table2.json")
set(si "${SRC}/tests/data/replay_step_10khz.csv")
set(dsp "${SRC}/tests/data/replay_step_ms_mm.csv")  # the same log: t [ms]; u [V]; y [mm], a '#' line
set(dsp_flags --columns t=t_ms,y=y_mm --units t=ms,y=mm)

function(run name)
  execute_process(COMMAND "${IDENTIFY}" ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 300)
  set(${name}_rc "${rc}" PARENT_SCOPE)
  set(${name}_out "${out}${err}" PARENT_SCOPE)
endfunction()

# ---- replay: the ms/mm log gives the SI log's simulated trace (y, v, p, z, h columns)
run(si replay --plant "${plant}" --input "${si}" --out "${WORK}/si.csv")
run(dsp replay --plant "${plant}" --input "${dsp}" ${dsp_flags} --out "${WORK}/dsp.csv")
if(NOT si_rc EQUAL 0 OR NOT dsp_rc EQUAL 0)
  message(FATAL_ERROR "replay failed:\n${si_out}\n${dsp_out}")
endif()
foreach(kind si dsp)
  file(STRINGS "${WORK}/${kind}.csv" rows)
  list(TRANSFORM rows REPLACE "^[^,]*,[^,]*," "")  # drop t and u (printed as logged, scaled)
  set(${kind}_rows "${rows}")
endforeach()
if(NOT si_rows STREQUAL dsp_rows)
  message(FATAL_ERROR "the ms/mm log does not replay as its SI original")
endif()
string(FIND "${dsp_out}" "read with units t=ms,u=V,y=mm,r=mm,p=Pa (converted to SI), separator ;, 1 comment line(s)" at)
if(at EQUAL -1)
  message(FATAL_ERROR "replay does not say how it read the log:\n${dsp_out}")
endif()
string(REGEX MATCH "y fit [0-9.]+ %" si_fit "${si_out}")
string(FIND "${dsp_out}" "${si_fit}" at)
if(at EQUAL -1 OR si_fit STREQUAL "")
  message(FATAL_ERROR "fit differs: SI '${si_fit}', ms/mm:\n${dsp_out}")
endif()

# ---- fit: the format is in the fit section's per-log provenance
# (the flags apply to every log of the command, --validate ones too). The held-out log is the
# DSP log's first 150 ms: a fitted log is refused as a held-out one.
file(READ "${dsp}" dsp_text)
string(FIND "${dsp_text}" "\n150.0;" cut)
math(EXPR cut "${cut} + 1")
string(SUBSTRING "${dsp_text}" 0 ${cut} held_out_text)
file(WRITE "${WORK}/dsp-held-out.csv" "${held_out_text}")
run(fit fit --plant "${plant}" --log "${dsp}" ${dsp_flags} --validate "${WORK}/dsp-held-out.csv"
    --free K_air,sigma2 --out "${WORK}/fit.json" --quiet)
if(NOT EXISTS "${WORK}/fit.json")
  message(FATAL_ERROR "fit wrote no fit.json (exit ${fit_rc}):\n${fit_out}")
endif()
file(READ "${WORK}/fit.json" j)
foreach(check "logs;0;format;units=t=ms,u=V,y=mm,r=mm,p=Pa" "logs;0;format;separator=<SEMI>"
        "logs;0;format;comment=#" "logs;0;format;comment_lines=1" "logs;0;format;columns=t=t_ms,y=y_mm"
        "validation;0;format;units=t=ms,u=V,y=mm,r=mm,p=Pa" "validation;0;format;separator=<SEMI>")
  string(REPLACE "=" ";" parts "${check}")
  list(GET parts 0 1 2 3 path_)
  list(SUBLIST parts 4 -1 want)
  list(JOIN want "=" want)
  string(REPLACE "<SEMI>" ";" want "${want}")
  string(JSON got ERROR_VARIABLE jerr GET "${j}" fit ${path_})
  if(NOT got STREQUAL want)
    message(FATAL_ERROR "fit.json fit.${path_}: '${got}' (${jerr}), expected '${want}'")
  endif()
endforeach()

# ---- fit --quiet --report F: the report goes to F only, not also to the console
run(quiet fit --plant "${plant}" --log "${si}" --free K_air,sigma2 --out "${WORK}/quiet.json"
    --report "${WORK}/quiet-report.txt" --quiet)
if(NOT quiet_rc EQUAL 0 OR NOT EXISTS "${WORK}/quiet-report.txt")
  message(FATAL_ERROR "fit --quiet --report: exit ${quiet_rc}:\n${quiet_out}")
endif()
file(READ "${WORK}/quiet-report.txt" quiet_report)
if(quiet_out MATCHES "free set: " OR NOT quiet_report MATCHES "free set: ")
  message(FATAL_ERROR "fit --quiet --report: the report belongs in the file only; printed:\n${quiet_out}")
endif()

# ---- --threads above the machine's cores: taken, with a note; the fit records both numbers
cmake_host_system_information(RESULT cores QUERY NUMBER_OF_LOGICAL_CORES)
math(EXPR many "2 * ${cores} + 1")
run(many fit --plant "${plant}" --log "${si}" --free K_air,sigma2 --out "${WORK}/many.json" --threads ${many})
if(NOT many_rc EQUAL 0 OR NOT many_out MATCHES "note: --threads ${many} exceeds the [0-9]+ cores of this machine")
  message(FATAL_ERROR "fit --threads ${many} on ${cores} cores: exit ${many_rc}, expected a note:\n${many_out}")
endif()
file(READ "${WORK}/many.json" many_json)
string(JSON many_threads GET "${many_json}" fit options threads)
string(JSON many_available GET "${many_json}" fit options threads_available)
if(NOT many_threads EQUAL many OR NOT many_available GREATER 0)
  message(FATAL_ERROR "fit.options: threads ${many_threads} (expected ${many}), threads_available ${many_available}")
endif()

# ---- one failed output does not drop the other: --report /dev/full passes the up-front checks (a
# device is written directly; as root its folder /dev is writable) and fails on the write; --out must
# still be written and the exit non-zero. (A path in /proc served once; it is now refused up front.)
run(probe replay --plant "${plant}" --input "${si}" --out /dev/full)
if(NOT EXISTS /dev/full OR probe_out MATCHES "folder /dev is not writable")
  message(STATUS "not root or no /dev/full: the late-failure case cannot be made here (the other checks ran)")
else()
  run(partial fit --plant "${plant}" --log "${si}" --free K_air,sigma2 --out "${WORK}/partial.json"
      --report /dev/full --quiet)
  if(partial_rc EQUAL 0 OR NOT partial_out MATCHES "/dev/full: write failed")
    message(FATAL_ERROR "a failed --report: exit ${partial_rc}, expected non-zero naming it:\n${partial_out}")
  endif()
  if(NOT EXISTS "${WORK}/partial.json")
    message(FATAL_ERROR "a failed --report dropped --out:\n${partial_out}")
  endif()
  # --quiet with --report prints the report only when writing it failed: here it did.
  if(NOT partial_out MATCHES "free set: ")
    message(FATAL_ERROR "a failed --report under --quiet: the report was lost (not printed either):\n${partial_out}")
  endif()
endif()
message(STATUS "log formats: ms/mm/';'/comment log read as its SI original, provenance recorded")
