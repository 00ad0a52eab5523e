# SPDX-License-Identifier: MIT
# Bad inputs to `pneutune-identify fit`: each must end with a clear one-line message and a non-zero
# exit code (2 = bad input, 4 = the fit ran but explains nothing), never a crash or "internal
# error", and must not leave an output file (--out) behind. The logs are generated here.
cmake_minimum_required(VERSION 3.22)
foreach(var IDENTIFY SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "fit_bad_inputs.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
set(plant "${SRC}/data/plants/paper-table2.json")
set(good "${SRC}/tests/data/replay_step_10khz.csv")

# u constant (no excitation), 400 rows.
set(rows "t,u,y\n")
foreach(k RANGE 399)
  string(APPEND rows "${k}e-4,0.1,0.0\n")
endforeach()
file(WRITE "${WORK}/flat.csv" "${rows}")
# Too short: 50 rows.
set(rows "t,u,y\n")
foreach(k RANGE 49)
  string(APPEND rows "${k}e-4,0.${k},0.0\n")
endforeach()
file(WRITE "${WORK}/short.csv" "${rows}")
# A log the model cannot follow: a 0.5 V drive pulse (which moves the stage by millimetres) and a
# measured y that is a 0.5 mm sawtooth unrelated to it.
set(rows "t,u,y\n")
foreach(k RANGE 1999)
  math(EXPR saw "(${k} % 200) * 25")
  set(u 0)
  if(k GREATER 200 AND k LESS 600)
    set(u 0.5)
  endif()
  string(APPEND rows "${k}e-4,${u},${saw}e-7\n")
endforeach()
file(WRITE "${WORK}/unrelated.csv" "${rows}")

set(failures "")
# run_case(<name> <expected exit> <expected substring> <args...>)
function(run_case name want_rc want_msg)
  set(out_file "${WORK}/${name}-out.json")
  execute_process(COMMAND "${IDENTIFY}" fit ${ARGN} --quiet RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  set(all "${out}${err}")
  if(NOT rc EQUAL ${want_rc})
    set(failures "${failures}\n${name}: exit ${rc}, expected ${want_rc}:\n${all}" PARENT_SCOPE)
    return()
  endif()
  set(all_${name} "${all}" PARENT_SCOPE)
  string(FIND "${all}" "${want_msg}" at)
  if(at EQUAL -1)
    set(failures "${failures}\n${name}: message lacks \"${want_msg}\":\n${all}" PARENT_SCOPE)
    return()
  endif()
  if(all MATCHES "internal error")
    set(failures "${failures}\n${name}: internal error:\n${all}" PARENT_SCOPE)
  endif()
  if(EXISTS "${out_file}")
    set(failures "${failures}\n${name}: ${out_file} was written" PARENT_SCOPE)
  endif()
endfunction()

run_case(free-unknown 2 "'bogus'" --plant "${plant}" --log "${good}" --free sigma2,bogus --out "${WORK}/free-unknown-out.json")
run_case(free-hardware 2 "u_max" --plant "${plant}" --log "${good}" --free sigma2,u_max --out "${WORK}/free-hardware-out.json")
run_case(tighten-below-one 2 "--tighten" --plant "${plant}" --log "${good}" --tighten 0.5 --out "${WORK}/tighten-below-one-out.json")
run_case(tighten-nan 2 "--tighten" --plant "${plant}" --log "${good}" --tighten nan --out "${WORK}/tighten-nan-out.json")
run_case(profile-unknown 2 "--profile: unknown parameter 'bogus'" --plant "${plant}" --log "${good}" --profile sigma2,bogus
         --out "${WORK}/profile-unknown-out.json")
run_case(profile-not-free 2 "--profile m: not a free parameter of this fit" --plant "${plant}" --log "${good}"
         --free sigma2,Fc --profile m --out "${WORK}/profile-not-free-out.json")
run_case(profile-twice 2 "--profile: parameter 'Fs' given twice" --plant "${plant}" --log "${good}" --profile dF,Fs
         --out "${WORK}/profile-twice-out.json")
run_case(profile-empty-name 2 "--profile 'sigma2,': empty name" --plant "${plant}" --log "${good}" --profile sigma2,
         --out "${WORK}/profile-empty-name-out.json")
run_case(bound-inverted 2 "lower < upper" --plant "${plant}" --log "${good}" --bound sigma2=300:100
         --out "${WORK}/bound-inverted-out.json")
run_case(bound-not-free 2 "not in the free set" --plant "${plant}" --log "${good}" --free sigma2 --bound Fc=0.1:1
         --out "${WORK}/bound-not-free-out.json")
run_case(bound-excludes-start 2 "outside its bounds" --plant "${plant}" --log "${good}" --free sigma2
         --bound sigma2=200:300 --out "${WORK}/bound-excludes-start-out.json")
run_case(bound-Fs 2 "bound dF instead" --plant "${plant}" --log "${good}" --bound Fs=0.4:0.5
         --out "${WORK}/bound-Fs-out.json")
run_case(loss-unknown 2 "--loss" --plant "${plant}" --log "${good}" --loss tukey --out "${WORK}/loss-unknown-out.json")
run_case(segment-negative 2 "segment_length" --plant "${plant}" --log "${good}" --segment -1
         --out "${WORK}/segment-negative-out.json")
run_case(method-unknown 2 "--method: expected oe or idim" --plant "${plant}" --log "${good}" --method ls
         --out "${WORK}/method-unknown-out.json")
run_case(idim-loss 2 "applies to --method oe only" --plant "${plant}" --log "${good}" --method idim --loss huber
         --out "${WORK}/idim-loss-out.json")
run_case(idim-cutoff-nyquist 2 "is not below half the sample rate" --plant "${plant}" --log "${good}" --method idim
         --idim-cutoff 6000 --out "${WORK}/idim-cutoff-nyquist-out.json")
run_case(idim-cutoff-negative 2 "--idim-cutoff" --plant "${plant}" --log "${good}" --method idim --idim-cutoff -5
         --out "${WORK}/idim-cutoff-negative-out.json")
run_case(no-excitation 2 "no excitation" --plant "${plant}" --log "${WORK}/flat.csv" --out "${WORK}/no-excitation-out.json")
run_case(too-short 2 "too short" --plant "${plant}" --log "${WORK}/short.csv" --out "${WORK}/too-short-out.json")
run_case(missing-log 2 "missing.csv" --plant "${plant}" --log "${WORK}/missing.csv" --out "${WORK}/missing-log-out.json")
run_case(overwrite-input 2 "" --plant "${plant}" --log "${WORK}/unrelated.csv" --out "${WORK}/unrelated.csv")
# A decimation that leaves no more residuals than unknowns (the 2000-sample log keeps 2: its first and
# last sample) is refused before the fit, which would otherwise interpolate them (cost 0, "ok").
run_case(decimate-too-far 2 "--decimate 100000: leaves 2 y residual(s) in ${good}" --plant "${plant}" --log "${good}"
         --decimate 100000 --out "${WORK}/decimate-too-far-out.json")
run_case(tighten-inf 2 "--tighten: expected a finite factor" --plant "${plant}" --log "${good}" --tighten inf
         --out "${WORK}/tighten-inf-out.json")
run_case(tighten-overflow 2 "--tighten 1e+308: times --continuity-weight 10" --plant "${plant}" --log "${good}"
         --tighten 1e308 --continuity-weight 10 --out "${WORK}/tighten-overflow-out.json")
# Two outputs at one path: the report would replace the plant file, a plot folder take its name.
run_case(report-is-out 2 "--report: must differ from --out" --plant "${plant}" --log "${good}"
         --out "${WORK}/report-is-out-out.json" --report "${WORK}/report-is-out-out.json")
run_case(plot-is-out 2 "--plot: must differ from --out" --plant "${plant}" --log "${good}"
         --out "${WORK}/plot-is-out-out.json" --plot "${WORK}/plot-is-out-out.json")
# A log given twice (by any spelling, or a copy) would count its residuals twice.
run_case(log-twice 2 "--log ${good}: the same file as --log ${good}" --plant "${plant}" --log "${good}" --log "${good}"
         --out "${WORK}/log-twice-out.json")
run_case(log-twice-spelt 2 "the same file as --log ${good}" --plant "${plant}" --log "${good}"
         --log "${SRC}/tests/data/../data/replay_step_10khz.csv" --out "${WORK}/log-twice-spelt-out.json")
file(COPY_FILE "${good}" "${WORK}/copy.csv")
run_case(log-copy 2 "--log ${WORK}/copy.csv: the same content (SHA-256) as --log ${good}" --plant "${plant}"
         --log "${good}" --log "${WORK}/copy.csv" --out "${WORK}/log-copy-out.json")
run_case(validate-is-log 2 "--validate ${good}: the same file as --log ${good}" --plant "${plant}" --log "${good}"
         --validate "${good}" --out "${WORK}/validate-is-log-out.json")
# Exit 4 withholds the plant file only: the report is written, and the message says where.
run_case(cannot-follow 4 "does not follow" --plant "${plant}" --log "${WORK}/unrelated.csv" --free sigma2,K_air,u_bias
         --out "${WORK}/cannot-follow-out.json" --report "${WORK}/cannot-follow-report.txt")
if(EXISTS "${WORK}/cannot-follow-report.txt")
  file(READ "${WORK}/cannot-follow-report.txt" report)
  if(NOT report MATCHES "^fit: FAILED")
    set(failures "${failures}\ncannot-follow: the report does not start with the verdict:\n${report}")
  endif()
else()
  set(failures "${failures}\ncannot-follow: the report (which says why the fit failed) was not written")
endif()
string(FIND "${all_cannot-follow}" "; the report, which says why, is in ${WORK}/cannot-follow-report.txt" at)
if(at EQUAL -1)
  set(failures "${failures}\ncannot-follow: the message does not say where the report is:\n${all_cannot-follow}")
endif()
execute_process(COMMAND "${IDENTIFY}" fit --help RESULT_VARIABLE rc OUTPUT_VARIABLE help ERROR_VARIABLE err)
string(REGEX REPLACE "[ \n]+" " " help "${help}")  # the footer is wrapped
if(NOT help MATCHES "4 the fit ran but does not follow a log \\(--out is not written[^)]*--report and --plot are")
  set(failures "${failures}\nfit --help: exit 4 does not say that --report and --plot are still written:\n${help}")
endif()
if(NOT EXISTS "${WORK}/unrelated.csv")
  set(failures "${failures}\noverwrite-input: the input log was destroyed")
endif()
if(failures)
  message(FATAL_ERROR "fit bad inputs:${failures}")
endif()
