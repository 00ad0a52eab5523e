# SPDX-License-Identifier: MIT
# The shipped logs in data/logs/ are reproduced bit for bit by their documented command
# (data/logs/regenerate.cmake). If the model's numerics change on purpose, regenerate them with
# `./setup.sh logs` and commit the new files.
#
# The logs were made on x86-64 with the GNU C library, which picks its exp, expm1 and log at run time: the
# FMA variants on a CPU with FMA and AVX2, the plain ones otherwise, and the two can differ in the
# last bit. On a CPU without them the regenerated u moves by about 1e-15 V (measured with
# GLIBC_TUNABLES=glibc.cpu.hwcaps=-FMA: 46 and 3,496 rows of two logs, at most 2.2e-15 V), so a
# bit-for-bit check cannot be made there and the test reports itself skipped.
set(_variant_reason "")
cmake_host_system_information(RESULT _arch QUERY OS_PLATFORM)  # (script mode has no CMAKE_HOST_*)
if(NOT _arch MATCHES "^(x86_64|AMD64|amd64)$")
  set(_variant_reason "this is ${_arch}, not x86-64")
elseif(EXISTS /proc/cpuinfo)
  file(STRINGS /proc/cpuinfo _flags REGEX "^flags" LIMIT_COUNT 1)
  if(NOT _flags MATCHES " fma( |$)" OR NOT _flags MATCHES " avx2( |$)")
    set(_variant_reason "this CPU lacks FMA or AVX2")
  endif()
endif()
if(_variant_reason STREQUAL "" AND "$ENV{GLIBC_TUNABLES}" MATCHES "hwcaps=[^:]*-(FMA|AVX2)(_Usable)?(,|:|$)")
  set(_variant_reason "GLIBC_TUNABLES turns off FMA or AVX2")
endif()
if(NOT _variant_reason STREQUAL "")
  message(STATUS "SKIPPED: the shipped logs were made with the GNU C library's FMA variants of exp/expm1/log "
                 "(x86-64 with FMA and AVX2), and ${_variant_reason}: the regenerated u can differ "
                 "in its last bits, so a bit-for-bit comparison is not possible here")
  return()
endif()
file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
execute_process(COMMAND ${CMAKE_COMMAND} -DTUNE=${TUNE} -DSRC=${SRC} -DOUT=${WORK}
                        -P ${SRC}/data/logs/regenerate.cmake RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "regenerate.cmake failed: ${err}")
endif()
file(GLOB shipped ${SRC}/data/logs/*.csv)
list(LENGTH shipped n)
if(n LESS 4)
  message(FATAL_ERROR "expected at least 4 shipped logs in data/logs, found ${n}")
endif()
foreach(f ${shipped})
  get_filename_component(name ${f} NAME)
  if(NOT EXISTS ${WORK}/${name})
    message(FATAL_ERROR "${name} is shipped but regenerate.cmake does not make it")
  endif()
  execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${f} ${WORK}/${name} RESULT_VARIABLE same)
  if(NOT same EQUAL 0)
    message(FATAL_ERROR "data/logs/${name} differs from its regeneration (${WORK}/${name}): "
                        "the model or simulate changed; run ./setup.sh logs and commit")
  endif()
endforeach()
message(STATUS "${n} shipped logs reproduced bit for bit")
