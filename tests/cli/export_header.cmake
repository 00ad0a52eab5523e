# SPDX-License-Identifier: MIT
# `pneutune-tune export` writes a C99 header that compiles with cc -std=c99 -Wall -Wextra -pedantic -Werror and
# whose values read back bit-identical to the --json export's header_constants, with the
# provenance block (source SHA-256 equal to `cmake -E sha256sum` of the gains file); outputs are
# checked before any is written; --quiet still prints the results.
# cmake -DIDENTIFY=<exe> -DTUNE=<exe> -DSRC=<repo> -DWORK=<scratch> -P export_header.cmake
cmake_minimum_required(VERSION 3.22)
foreach(var TUNE SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "export_header.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
find_program(CC NAMES cc gcc clang)
if(NOT CC)
  message(STATUS "SKIPPED: no C compiler found")
  return()
endif()

foreach(g paper-table2-ppc-smc default-ppc-smc start-pi-d start-pdd2)
  set(gains "${SRC}/data/gains/${g}.json")
  execute_process(
    COMMAND "${CMAKE_COMMAND}" -E env SOURCE_DATE_EPOCH=1752537600
            "${TUNE}" export --gains "${gains}" --header "${WORK}/${g}.h" --json "${WORK}/${g}.json"
            --plant "${SRC}/data/plants/paper-table2.json"
    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "export ${g} failed (${rc}): ${out}${err}")
  endif()
  file(READ "${WORK}/${g}.h" header)
  file(SHA256 "${gains}" sha)
  foreach(expected "#ifndef PNEUTUNE_GAINS_H" "SHA-256:         ${sha}" "Date (UTC):        2025-07-15T00:00:00Z"
                   "Tool version:      pneutune-tune" "#endif /* PNEUTUNE_GAINS_H */")
    string(FIND "${header}" "${expected}" pos)
    if(pos EQUAL -1)
      message(FATAL_ERROR "${g}.h lacks '${expected}'")
    endif()
  endforeach()

  # A C program printing every constant of the JSON's header_constants.
  file(READ "${WORK}/${g}.json" json)
  string(JSON consts GET "${json}" export header_constants)
  string(JSON n LENGTH "${consts}")
  math(EXPR last "${n} - 1")
  set(body "")
  foreach(i RANGE ${last})
    string(JSON name MEMBER "${consts}" ${i})
    string(APPEND body "  printf(\"%s %.17g\\n\", \"${name}\", (double)${name});\n")
  endforeach()
  file(WRITE "${WORK}/${g}.c" "#include <stdio.h>\n#include \"${g}.h\"\nint main(void) {\n${body}  return 0;\n}\n")
  execute_process(COMMAND "${CC}" -std=c99 -Wall -Wextra -pedantic -Werror "${g}.c" -o "${g}.exe"
                  WORKING_DIRECTORY "${WORK}" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${g}.h does not compile as C99 with -Wall -Werror: ${out}${err}")
  endif()
  execute_process(COMMAND "${WORK}/${g}.exe" RESULT_VARIABLE rc OUTPUT_VARIABLE printed)
  string(REPLACE "\n" ";" printed "${printed}")
  set(count 0)
  foreach(line IN LISTS printed)
    if(line STREQUAL "")
      continue()
    endif()
    string(REPLACE " " ";" parts "${line}")
    list(GET parts 0 name)
    list(GET parts 1 value)
    string(JSON expected GET "${consts}" ${name})
    # Compare as numbers: %.17g and JSON may spell the same double differently (1e-06 vs 1e-6).
    # CMake compares doubles with strtod, so equal spellings of one double compare EQUAL.
    if(NOT value EQUAL expected)
      message(FATAL_ERROR "${g}: ${name} = ${value} in C, ${expected} in the JSON")
    endif()
    math(EXPR count "${count} + 1")
  endforeach()
  if(NOT count EQUAL n)
    message(FATAL_ERROR "${g}: printed ${count} constants, expected ${n}")
  endif()
endforeach()

# Outputs are checked before anything is written: a --header in a missing folder is refused with
# exit 2 naming the flag, and the --json is not written either.
execute_process(COMMAND "${TUNE}" export --gains "${SRC}/data/gains/default-ppc-smc.json"
                        --header "${WORK}/no-such-folder/gains.h" --json "${WORK}/early.json"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 2 OR NOT err MATCHES "--header" OR EXISTS "${WORK}/early.json")
  message(FATAL_ERROR "export with --header in a missing folder: exit ${rc}, json written: ${out}${err}")
endif()
# --quiet means what it means everywhere (no progress; results still printed).
execute_process(COMMAND "${TUNE}" export --gains "${SRC}/data/gains/default-ppc-smc.json"
                        --header "${WORK}/quiet.h" --quiet
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "export: wrote .*quiet.h" OR NOT err STREQUAL "")
  message(FATAL_ERROR "export --quiet: exit ${rc}, stdout '${out}', stderr '${err}'")
endif()
