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
