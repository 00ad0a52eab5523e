# SPDX-License-Identifier: MIT
# `pneutune-tune export --c-source DIR`: the controller as C99 for the DSP.
# - For ppc-smc, pi-d and pdd2 the two files are the files of src/io/dsp/ with only the marker
#   lines replaced (what the firmware gets is what the repository and tests/dsp compile).
# - gcc and clang (each that is installed) x double and float (-DPNEUTUNE_SINGLE_PRECISION=1):
#   pneutune_controller.c and a firmware-like caller compile with
#   -std=c99 -pedantic -Wall -Wextra -Wconversion -Wdouble-promotion -Werror, link with libm only,
#   and run: 30,000 steps of a 1 mm step on a stage that does not move give a finite u within the
#   DAC range at every sample.
# - The embedded facts of docs/deployment.md, "Deploying to the DSP" (gcc -O2): no writable data (.data and
#   .bss empty: no globals), the only undefined symbols are libm's and memcpy/memset, every stack
#   frame is static and all of them together (a bound on the deepest call chain: no recursion) are
#   at most 512 bytes; .text and the frames are printed.
# - Bad input: --c-source naming a file, --c-source without --plant, a gains file of an unknown
#   controller, --header naming a file that --c-source writes: a non-zero exit and an error naming
#   the flag or the key.
# Reports SKIPPED (ctest: skipped) when neither gcc nor clang is found, or only one of them, after
# the checks that could run.
# cmake -DTUNE=<exe> -DSRC=<repo> -DWORK=<scratch> -P export_c_source.cmake
cmake_minimum_required(VERSION 3.22)
foreach(var TUNE SRC WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "export_c_source.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
set(ENV{SOURCE_DATE_EPOCH} 0)
set(plant "${SRC}/data/plants/paper-table2.json")
set(flags -std=c99 -pedantic -Wall -Wextra -Wconversion -Wdouble-promotion -Werror)

# ---- bad input
function(expect_failure name want)
  execute_process(COMMAND "${TUNE}" export ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(rc EQUAL 0)
    message(FATAL_ERROR "${name}: exit 0, expected a failure:\n${out}${err}")
  endif()
  string(FIND "${out}${err}" "${want}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "${name}: the error lacks \"${want}\":\n${out}${err}")
  endif()
endfunction()
file(WRITE "${WORK}/a-file" "not a folder\n")
expect_failure(c_source_is_a_file "--c-source ${WORK}/a-file: exists and is not a folder" --gains
               "${SRC}/data/gains/default-ppc-smc.json" --plant "${plant}" --c-source "${WORK}/a-file")
expect_failure(c_source_without_plant "--c-source: needs --plant" --gains "${SRC}/data/gains/start-pdd2.json"
               --c-source "${WORK}/no-plant")
if(EXISTS "${WORK}/no-plant/pneutune_controller.c")
  message(FATAL_ERROR "c_source_without_plant: wrote a controller anyway")
endif()
file(MAKE_DIRECTORY "${WORK}/same")
expect_failure(header_is_a_c_source_file "is a file that --c-source" --gains "${SRC}/data/gains/start-pdd2.json"
               --plant "${plant}" --header "${WORK}/same/pneutune_controller.h" --c-source "${WORK}/same")
file(READ "${SRC}/data/gains/default-ppc-smc.json" j)
string(JSON j SET "${j}" controller "\"ppc-smd\"")
file(WRITE "${WORK}/unknown-controller.json" "${j}")
expect_failure(unknown_controller "controller" --gains "${WORK}/unknown-controller.json" --plant "${plant}"
               --c-source "${WORK}/unknown")

# ---- the files are the repository's, markers replaced
file(READ "${SRC}/src/io/dsp/pneutune_controller.h" tmpl_h)
file(READ "${SRC}/src/io/dsp/pneutune_controller.c" tmpl_c)
function(check_template name generated template marker)
  string(FIND "${template}" "${marker}" at)
  string(SUBSTRING "${template}" 0 ${at} before)
  string(LENGTH "${marker}" n)
  math(EXPR after_at "${at} + ${n}")
  string(SUBSTRING "${template}" ${after_at} -1 after)
  string(FIND "${generated}" "${before}" b)
  string(FIND "${generated}" "${after}" a REVERSE)
  string(LENGTH "${generated}" len_g)
  string(LENGTH "${after}" len_a)
  math(EXPR want_a "${len_g} - ${len_a}")
  if(NOT b EQUAL 0 OR NOT a EQUAL want_a)
    message(FATAL_ERROR "${name}: is not src/io/dsp's file with ${marker} replaced")
  endif()
endfunction()

file(WRITE "${WORK}/firmware.c" "/* A firmware-like caller: the header alone, the flags of the firmware. */
#include <stdio.h>
#include \"pneutune_controller.h\"

int main(void) {
  pneutune_ctrl c;
  int k, bad = 0;
  pneutune_real u_max = 0;
  pneutune_ctrl_reset(&c, 0);
  for (k = 0; k < 30000; ++k) {
    const pneutune_real t = (pneutune_real)k * (pneutune_real)PNEUTUNE_CTRL_DT_S;
    const pneutune_real r = t >= 1 ? (pneutune_real)1e-3 : 0;
    const pneutune_real u = pneutune_ctrl_step(&c, t, r, 0, 0, 0);
    if (!(u >= -5 && u <= 5)) ++bad;
    if (u > u_max) u_max = u;
  }
  printf(\"steps %d, out of range %d, max u %.3f V\\n\", k, bad, (double)u_max);
  return bad == 0 ? 0 : 1;
}
")

set(compilers "")
set(missing "")
foreach(cc gcc clang)
  find_program(CC_${cc} NAMES ${cc})
  if(CC_${cc})
    list(APPEND compilers ${cc})
  else()
    list(APPEND missing ${cc})
  endif()
endforeach()
find_program(SIZE NAMES size)
find_program(NM NAMES nm)

foreach(case "ppc-smc|default-ppc-smc.json" "pi-d|start-pi-d.json" "pdd2|start-pdd2.json")
  string(REPLACE "|" ";" case "${case}")
  list(GET case 0 name)
  list(GET case 1 gains)
  set(dir "${WORK}/${name}")
  file(MAKE_DIRECTORY "${dir}")
  execute_process(COMMAND "${TUNE}" export --gains "${SRC}/data/gains/${gains}" --plant "${plant}" --header
                          "${dir}/gains.h" --c-source "${dir}" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${name}: export --c-source failed (${rc}): ${out}${err}")
  endif()
  foreach(f gains.h pneutune_controller.h pneutune_controller.c)
    if(NOT EXISTS "${dir}/${f}")
      message(FATAL_ERROR "${name}: export --header --c-source did not write ${f}")
    endif()
  endforeach()
  file(READ "${dir}/pneutune_controller.h" gen_h)
  file(READ "${dir}/pneutune_controller.c" gen_c)
  check_template("${name} pneutune_controller.h" "${gen_h}" "${tmpl_h}" "/* @PNEUTUNE_CONFIG@ */")
  check_template("${name} pneutune_controller.c" "${gen_c}" "${tmpl_c}" "/* @PNEUTUNE_CONSTANTS@ */")
  string(TOUPPER "${name}" kind)
  string(REPLACE "-" "_" kind "${kind}")
  string(FIND "${gen_h}" "#define PNEUTUNE_CTRL_${kind} 1" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "${name}: pneutune_controller.h does not select PNEUTUNE_CTRL_${kind}")
  endif()

  foreach(cc IN LISTS compilers)
    foreach(single 0 1)
      set(tag "${name}-${cc}-${single}")
      execute_process(COMMAND "${CC_${cc}}" ${flags} -O2 -DPNEUTUNE_SINGLE_PRECISION=${single} -fstack-usage -c
                              pneutune_controller.c -o "${tag}.o"
                      WORKING_DIRECTORY "${dir}" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
      if(NOT rc EQUAL 0)
        message(FATAL_ERROR "${tag}: pneutune_controller.c does not compile with ${flags}:\n${out}${err}")
      endif()
      execute_process(COMMAND "${CC_${cc}}" ${flags} -O2 -DPNEUTUNE_SINGLE_PRECISION=${single} "-I${dir}"
                              "${WORK}/firmware.c" "${tag}.o" -lm -o "${tag}.exe"
                      WORKING_DIRECTORY "${dir}" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
      if(NOT rc EQUAL 0)
        message(FATAL_ERROR "${tag}: a caller of pneutune_controller.h does not build:\n${out}${err}")
      endif()
      execute_process(COMMAND "${dir}/${tag}.exe" RESULT_VARIABLE rc OUTPUT_VARIABLE run ERROR_VARIABLE err)
      string(STRIP "${run}" run)
      if(NOT rc EQUAL 0)
        message(FATAL_ERROR "${tag}: the caller's run failed: ${run}${err}")
      endif()
      set(facts "")
      if(SIZE)
        execute_process(COMMAND "${SIZE}" -A "${tag}.o" WORKING_DIRECTORY "${dir}" OUTPUT_VARIABLE sz)
        set(sections "")
        foreach(sec .text .rodata .data .bss)
          string(REPLACE "." "\\." re "${sec}")
          set(v 0)
          string(REGEX MATCHALL "(^|\n)${re}[.a-zA-Z0-9_]* +[0-9]+" lines "${sz}")
          foreach(l IN LISTS lines)
            string(REGEX MATCH "[0-9]+$" n "${l}")
            math(EXPR v "${v} + ${n}")
          endforeach()
          set(${sec}_size ${v})
          string(APPEND sections " ${sec} ${v}")
        endforeach()
        if(NOT .data_size EQUAL 0 OR NOT .bss_size EQUAL 0)
          message(FATAL_ERROR "${tag}: writable data in the object (.data ${.data_size}, .bss ${.bss_size}): globals?\n${sz}")
        endif()
        string(APPEND facts " bytes:${sections};")
      endif()
      if(cc STREQUAL "gcc")
        file(READ "${dir}/${tag}.su" su)
        string(REGEX MATCHALL "[^\n]+" frames "${su}")
        set(worst 0)
        set(total 0)
        foreach(fr IN LISTS frames)
          if(NOT fr MATCHES "\t([0-9]+)\t(static|dynamic|bounded)$")
            message(FATAL_ERROR "${tag}: unexpected -fstack-usage line: ${fr}")
          endif()
          set(n ${CMAKE_MATCH_1})
          if(NOT CMAKE_MATCH_2 STREQUAL "static")
            message(FATAL_ERROR "${tag}: a stack frame that is not static: ${fr}")
          endif()
          if(n GREATER worst)
            set(worst ${n})
          endif()
          math(EXPR total "${total} + ${n}")
        endforeach()
        # No recursion: the frames of all functions together bound the deepest call chain.
        if(total GREATER 512)
          message(FATAL_ERROR "${tag}: stack frames of ${total} bytes in all (expected at most 512):\n${su}")
        endif()
        string(APPEND facts " stack: largest frame ${worst} bytes, all frames ${total} bytes;")
      endif()
      if(NM)
        execute_process(COMMAND "${NM}" -u "${tag}.o" WORKING_DIRECTORY "${dir}" OUTPUT_VARIABLE undefined)
        string(REGEX MATCHALL "[A-Za-z_][A-Za-z0-9_]*\n" syms "${undefined}")
        foreach(s IN LISTS syms)
          string(STRIP "${s}" s)
          if(NOT s MATCHES "^(expf?|expm1f?|logf?|sqrtf?|cbrtf?|memcpy|memset|_GLOBAL_OFFSET_TABLE_)$")
            message(FATAL_ERROR "${tag}: calls ${s}, which is not libm's or memcpy/memset")
          endif()
        endforeach()
      endif()
      message(STATUS "${tag}: compiles, links, runs (${run});${facts}")
    endforeach()
  endforeach()
endforeach()

if(NOT compilers)
  message(STATUS "SKIPPED: neither gcc nor clang found: the exported C was not compiled")
elseif(missing)
  message(STATUS "SKIPPED: ${missing} not found: the exported C was compiled with ${compilers} only")
endif()
