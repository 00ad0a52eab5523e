# SPDX-License-Identifier: MIT
# Every `$ pneutune-…` command shown in README.md and in docs/*.md runs, in order, from one scratch
# folder that sees the repository's data/ and tests/data/ (symlinks), and must exit 0 (or the code
# its line names with a trailing "# exit N"). A `$ cp FROM TO` line copies a file in that folder
# (as a reader copies a shipped plant file to edit). Any other line, including commands without a
# leading "$ " (the MPI and Slurm blocks), is not run.
#
# The files run in this order: README.md, then the docs pages a reader follows (identification,
# tuning, deployment), then every other docs/*.md in name order, so a page may use the files an
# earlier one wrote (fit.json, gains-ppc-smc.json). A new page is picked up without a change here.
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK}/tests)
file(CREATE_LINK ${SRC}/data ${WORK}/data SYMBOLIC)
file(CREATE_LINK ${SRC}/tests/data ${WORK}/tests/data SYMBOLIC)

set(pages README.md)
foreach(page identification tuning deployment)
  if(NOT EXISTS ${SRC}/docs/${page}.md)
    message(FATAL_ERROR "docs/${page}.md is missing")
  endif()
  list(APPEND pages docs/${page}.md)
endforeach()
file(GLOB docs RELATIVE ${SRC} ${SRC}/docs/*.md)
list(SORT docs)
foreach(page IN LISTS docs)
  list(FIND pages ${page} at)
  if(at EQUAL -1)
    list(APPEND pages ${page})
  endif()
endforeach()

# The least each file shows, so an example lost in an edit fails here rather than going untested.
set(least_README.md 16)
set(least_docs/identification.md 5)
set(least_docs/tuning.md 7)
set(least_docs/deployment.md 4)

set(total 0)
foreach(page IN LISTS pages)
  file(STRINGS ${SRC}/${page} lines REGEX "^\\$ (pneutune-|cp )")
  list(LENGTH lines n)
  if(DEFINED least_${page} AND n LESS least_${page})
    message(FATAL_ERROR "${page}: expected at least ${least_${page}} '$ pneutune-' example commands, found ${n}")
  endif()
  foreach(line IN LISTS lines)
    string(REGEX REPLACE "^\\$ " "" cmd "${line}")
    # A command the page documents as ending with another exit code says so: `... # exit 3`.
    set(expect 0)
    if(cmd MATCHES "[ ]+# exit ([0-9]+)$")
      set(expect ${CMAKE_MATCH_1})
      string(REGEX REPLACE "[ ]+# exit [0-9]+$" "" cmd "${cmd}")
    endif()
    separate_arguments(args UNIX_COMMAND "${cmd}")
    list(GET args 0 exe)
    list(REMOVE_AT args 0)
    if(exe STREQUAL "pneutune-identify")
      set(exe ${IDENTIFY})
    elseif(exe STREQUAL "pneutune-tune")
      set(exe ${TUNE})
    elseif(exe STREQUAL "cp")
      list(LENGTH args nargs)
      if(NOT nargs EQUAL 2)
        message(FATAL_ERROR "${page}: `$ cp` takes two files: ${line}")
      endif()
      set(exe ${CMAKE_COMMAND} -E copy)
    else()
      message(FATAL_ERROR "${page}: unknown program in: ${line}")
    endif()
    message(STATUS "${page}: ${cmd}")
    execute_process(COMMAND ${exe} ${args} WORKING_DIRECTORY ${WORK} RESULT_VARIABLE rc
                    OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 600)
    if(NOT rc EQUAL expect)
      message(FATAL_ERROR "${page} example failed (exit ${rc}, expected ${expect}): ${cmd}\n${out}\n${err}")
    endif()
  endforeach()
  math(EXPR total "${total} + ${n}")
endforeach()
message(STATUS "${total} examples ran (README.md and docs/*.md)")

# A handful of figures the pages state, checked against what the examples above wrote: the page must
# still say `stated` (line breaks read as spaces), and `file` (in the scratch folder) must match `regex`. A figure that changes
# fails here until the page is brought up to date.
set(figures 0)
function(check_figure page stated file regex)
  file(READ ${SRC}/${page} text)
  string(REGEX REPLACE "[ \n]+" " " text "${text}")  # a line break in the page reads as a space
  string(FIND "${text}" "${stated}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "${page} no longer says \"${stated}\": update the check in readme_examples.cmake")
  endif()
  file(READ ${WORK}/${file} got)
  if(NOT got MATCHES "${regex}")
    message(FATAL_ERROR "${page} says \"${stated}\", but ${file} does not match \"${regex}\":\n${got}")
  endif()
  math(EXPR n "${figures} + 1")
  set(figures ${n} PARENT_SCOPE)
endfunction()
check_figure(README.md "`fit: ok: fitted 8 parameters to 4 log(s); worst fit 99.74 %`" fit.txt
             "^fit: ok: fitted 8 parameters to 4 log\\(s\\); worst fit 99\\.74 %")
check_figure(README.md "`\"settling_time_s\": 0.2398`" metrics.json "\"settling_time_s\": 0\\.2398,")
set(idp docs/identification.md)
check_figure(${idp} "| sigma0 [N/m] | 15000 | 19998 | 13 |" fit.txt "sigma0 +15000 +19998\\.[0-4][0-9]* +13\\.[0-4]")
check_figure(${idp} "| sigma2 [N·s/m] | 174 | 230.05 | 0.08 |" fit.txt "sigma2 +174 +230\\.04[5-9][0-9]* +0\\.08[0-4]")
check_figure(${idp} "| T_air [s] | 0.080 | 0.060010 | 0.00002 |" fit.txt
             "T_air +0\\.08 +0\\.0600(09[5-9]|10[0-4])[0-9]* +(1\\.[5-9]|2\\.[0-4])[0-9]*e-05")
check_figure(${idp} "| K_air [Pa/V] | 42000 | 52009 | 18 |" fit.txt "K_air +42000 +52009\\.[0-4][0-9]* +18\\.[0-4]")
check_figure(${idp} "Fit % 99.74–99.96 on every log" fit.txt "worst fit 99\\.74 %.*lab-step-m5mm\\.csv +30001 +99\\.96")
check_figure(${idp} "residual σ = 1.00 µm (the LVDT noise), 70 Ceres iterations" fit.txt
             "residual sigma 1e-06 m, 70 iterations")
check_figure(docs/architecture.md "a +1 mm step on Table 2 settles in 0.24 s (±2 % band), steady-state error 0.06 µm, |u| ≤ 1.9 V"
             metrics.json "\"max_abs_u_V\": 1\\.8[5-9].*\"settling_time_s\": 0\\.2(3[5-9]|4[0-4]).*\"steady_state_error_m\": (5\\.[5-9]|6\\.[0-4])[0-9]*e-08")
message(STATUS "${figures} figures of the pages match what the examples wrote")
