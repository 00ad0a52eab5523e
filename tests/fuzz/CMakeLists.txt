# SPDX-License-Identifier: MIT
# libFuzzer harnesses for the input readers (issue 7). Clang only:
#   cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DPNEUTUNE_BUILD_TESTS=ON -DPNEUTUNE_FUZZ=ON
#   cmake --build build-fuzz --target pneutune_fuzzers
# or simply tests/fuzz/run_fuzzers.sh. Each harness links pneutune_io; io and the parts whose checks
# the readers call (control, sim) are then compiled with coverage instrumentation (fuzzer-no-link)
# and ASan + UBSan so that the fuzzer is guided by, and checks, the reader code itself and not
# only the harness.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "PNEUTUNE_FUZZ=ON needs clang (libFuzzer), got ${CMAKE_CXX_COMPILER_ID}: "
                      "configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

set(_san -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
foreach(_part io control sim)
  target_compile_options(pneutune_${_part} PRIVATE -fsanitize=fuzzer-no-link ${_san})
  # Bounds-checked std::vector/std::string operator[] etc. (no ABI change).
  target_compile_definitions(pneutune_${_part} PRIVATE _GLIBCXX_ASSERTIONS)
  # Anything linking an instrumented part needs the sanitizer runtimes (which also provide the
  # coverage callbacks), so that the other targets of this build tree still link.
  target_link_options(pneutune_${_part} INTERFACE -fsanitize=address,undefined)
endforeach()

add_custom_target(pneutune_fuzzers)
set(_harnesses fuzz_log_csv fuzz_plant_json)
if(EXISTS ${PROJECT_SOURCE_DIR}/include/pneutune/io/gains_json.h)
  list(APPEND _harnesses fuzz_gains_json)
endif()
foreach(_h ${_harnesses})
  add_executable(${_h} ${_h}.cpp)
  target_compile_options(${_h} PRIVATE -fsanitize=fuzzer ${_san})
  target_compile_definitions(${_h} PRIVATE _GLIBCXX_ASSERTIONS)
  target_link_options(${_h} PRIVATE -fsanitize=fuzzer ${_san})
  target_link_libraries(${_h} PRIVATE pneutune_io pneutune_warnings)
  add_dependencies(pneutune_fuzzers ${_h})
endforeach()
