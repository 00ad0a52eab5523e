# SPDX-License-Identifier: MIT
find_package(GTest REQUIRED)
find_package(benchmark QUIET)
include(GoogleTest)

# One test executable per part (tests/<part>/*_test.cpp); each *_test.cpp tests one header. The
# tests of the parts below io may use io's readers for their fixtures, and Ceres for its Jet type.
foreach(lib model control metrics sim io identify tune)
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${lib}/*_test.cpp)
  if(_srcs)
    add_executable(pneutune_${lib}_tests ${_srcs})
    target_link_libraries(pneutune_${lib}_tests PRIVATE pneutune_${lib} pneutune_warnings GTest::gtest_main)
    target_compile_definitions(pneutune_${lib}_tests PRIVATE
      PNEUTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PNEUTUNE_BINARY_DIR="${PROJECT_BINARY_DIR}")
    if(lib MATCHES "^(model|control|metrics|sim|io)$")
      target_link_libraries(pneutune_${lib}_tests PRIVATE pneutune_io Ceres::ceres)
    endif()
    gtest_discover_tests(pneutune_${lib}_tests DISCOVERY_TIMEOUT 60
                         WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  endif()
endforeach()

# The include direction is enforced by the build: a part that includes a part above it does not
# compile. Each case compiles (syntax only) a file that includes one of the part's headers and then a
# forbidden one, with exactly the include path the part's own sources get (taken from a carrier
# target that is never built, so the test runs no build of the tree). It passes only when the
# compiler rejects the forbidden include by name, and so not for any other error.
foreach(_case "model;io/error" "control;sim/simulator" "metrics;sim/experiment" "sim;io/json_fields"
              "io;identify/fit" "identify;tune/tuner")
  list(GET _case 0 _part)
  list(GET _case 1 _forbidden)
  string(REPLACE "/" "_" _tag "${_part}_includes_${_forbidden}")
  file(GLOB _own CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/pneutune/${_part}/*.h)
  list(GET _own 0 _first)
  get_filename_component(_first ${_first} NAME)
  set(_tu ${CMAKE_CURRENT_BINARY_DIR}/layering/${_tag}.cpp)
  file(CONFIGURE OUTPUT ${_tu}
       CONTENT "#include \"pneutune/${_part}/${_first}\"\n#include \"pneutune/${_forbidden}.h\"\n" @ONLY)
  add_library(pneutune_layering_${_tag} OBJECT EXCLUDE_FROM_ALL ${_tu})
  target_link_libraries(pneutune_layering_${_tag} PRIVATE pneutune_${_part})
  set(_dirs "$<TARGET_PROPERTY:pneutune_layering_${_tag},INCLUDE_DIRECTORIES>")
  add_test(NAME build.layering_${_tag}
           COMMAND ${CMAKE_CXX_COMPILER} -std=c++20 -fsyntax-only "$<$<BOOL:${_dirs}>:-I$<JOIN:${_dirs},;-I>>" ${_tu}
           COMMAND_EXPAND_LISTS)
  set_tests_properties(build.layering_${_tag} PROPERTIES
    PASS_REGULAR_EXPRESSION "pneutune/${_forbidden}\\.h['\"]?:? (No such file|file not found)")
endforeach()

# The exported C controller (docs/deployment.md, "Deploying to the DSP"): written at build time by the exporter
# itself for the shipped gains (model copy: the Table 2 plant), each export compiled as C99 with the
# firmware's warning flags in double and in float, with its entry points renamed (c_case.c.in) so
# that all of them link into the tests and the benchmark. The _count variants wrap the libm calls
# with counters.
set(_dsp_out ${CMAKE_CURRENT_BINARY_DIR}/dsp)
set(_dsp_shims)
set(_table2 ${PROJECT_SOURCE_DIR}/data/plants/paper-table2.json)
set(_gains_dir ${PROJECT_SOURCE_DIR}/data/gains)
set(_dsp_data ${CMAKE_CURRENT_SOURCE_DIR}/data/dsp)
# name | gains file | model copy | variants (the branches the shipped files do not reach: an ideal
# valve, n != 1/2, no anti-windup, the clamp of h; tests/data/dsp/README.md)
foreach(_case "ppc|${_gains_dir}/default-ppc-smc.json|${_table2}|d;f;count"
              "pid|${_gains_dir}/start-pi-d.json|${_table2}|d;f;count"
              "pdd2|${_gains_dir}/start-pdd2.json|${_table2}|d;f;count"
              "ppc_ideal|${_gains_dir}/default-ppc-smc.json|${_dsp_data}/ideal-valve-plant.json|d"
              "ppc_naw|${_dsp_data}/ppc-smc-no-anti-windup.json|${_table2}|d"
              "ppc_tight|${_dsp_data}/ppc-smc-tight-envelope.json|${_table2}|d"
              "pid_ideal|${_gains_dir}/start-pi-d.json|${_dsp_data}/ideal-valve-plant.json|d"
              "ppc_fit|${_gains_dir}/default-ppc-smc.json|${_dsp_data}/fitted-lab.json|d"
              "ppc_tuned|${_dsp_data}/tuned-ppc-smc.json|${_dsp_data}/fitted-lab.json|d;f")
  string(REPLACE "|" ";" _case "${_case}")
  list(GET _case 0 _name)
  list(GET _case 1 _gains)
  list(GET _case 2 _model)
  list(SUBLIST _case 3 -1 _variants)
  set(_dir ${_dsp_out}/${_name})
  add_custom_command(
    OUTPUT ${_dir}/pneutune_controller.h ${_dir}/pneutune_controller.c
    COMMAND ${CMAKE_COMMAND} -E env SOURCE_DATE_EPOCH=0 $<TARGET_FILE:pneutune-tune> export
            --gains ${_gains} --plant ${_model} --c-source ${_dir} --quiet
    DEPENDS pneutune-tune ${_gains} ${_model}
    COMMENT "Exporting the ${_name} controller as C" VERBATIM)
  set(SOURCE ${_dir}/pneutune_controller.c)
  foreach(_variant ${_variants})
    set(CASE dsp_${_name}_${_variant})
    set(COUNTING "")
    if(_variant STREQUAL "count")
      configure_file(${CMAKE_CURRENT_SOURCE_DIR}/dsp/c_counting.h.in ${_dsp_out}/${CASE}_counting.h @ONLY)
      set(COUNTING "#include \"${_dsp_out}/${CASE}_counting.h\"")
    endif()
    configure_file(${CMAKE_CURRENT_SOURCE_DIR}/dsp/c_case.c.in ${_dsp_out}/${CASE}.c @ONLY)
    set_source_files_properties(${_dsp_out}/${CASE}.c PROPERTIES OBJECT_DEPENDS
                                "${_dir}/pneutune_controller.c;${_dir}/pneutune_controller.h")
    if(_variant STREQUAL "f")
      set_source_files_properties(${_dsp_out}/${CASE}.c PROPERTIES COMPILE_DEFINITIONS PNEUTUNE_SINGLE_PRECISION=1)
    endif()
    list(APPEND _dsp_shims ${_dsp_out}/${CASE}.c)
  endforeach()
  list(APPEND _dsp_generated ${_dir}/pneutune_controller.c)
endforeach()
add_custom_target(pneutune_dsp_export DEPENDS ${_dsp_generated})
add_library(pneutune_dsp_c STATIC ${_dsp_shims})
add_dependencies(pneutune_dsp_c pneutune_dsp_export)
set_target_properties(pneutune_dsp_c PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
target_compile_options(pneutune_dsp_c PRIVATE -pedantic -Wall -Wextra -Wconversion -Wdouble-promotion -Werror
                       -ffp-contract=off)
target_link_libraries(pneutune_dsp_c PRIVATE pneutune_warnings)  # -Wshadow, and the sanitizers when on
find_library(PNEUTUNE_LIBM m)
if(PNEUTUNE_LIBM)
  target_link_libraries(pneutune_dsp_c PUBLIC ${PNEUTUNE_LIBM})
endif()
file(GLOB _dsp_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/dsp/*_test.cpp)
add_executable(pneutune_dsp_tests ${_dsp_tests})
target_link_libraries(pneutune_dsp_tests PRIVATE pneutune_dsp_c pneutune_tune pneutune_io pneutune_warnings
                      GTest::gtest_main)
target_include_directories(pneutune_dsp_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/dsp)
target_compile_definitions(pneutune_dsp_tests PRIVATE PNEUTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(pneutune_dsp_tests DISCOVERY_TIMEOUT 60 WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
# A real float firmware's stage log for cli.check_deploy_float: the float build of the default
# PPC-SMC in closed loop on the simulated Table 2 stage, written as a log (tests/dsp/float_firmware_log.cpp).
add_executable(pneutune_dsp_float_log ${CMAKE_CURRENT_SOURCE_DIR}/dsp/float_firmware_log.cpp)
target_link_libraries(pneutune_dsp_float_log PRIVATE pneutune_dsp_c pneutune_sim pneutune_io pneutune_warnings)
target_include_directories(pneutune_dsp_float_log PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/dsp)
target_compile_definitions(pneutune_dsp_float_log PRIVATE PNEUTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(benchmark_FOUND)
  file(GLOB _bench CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  if(_bench)
    add_executable(pneutune_bench ${_bench})
    target_link_libraries(pneutune_bench PRIVATE pneutune_identify pneutune_tune pneutune_dsp_c
                          benchmark::benchmark_main)
    target_include_directories(pneutune_bench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/dsp)
    target_compile_definitions(pneutune_bench PRIVATE PNEUTUNE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
  if(PNEUTUNE_HAVE_MPI)  # run under mpirun: rank 0 benchmarks, the other ranks serve its rounds
    add_executable(pneutune_mpi_bench ${CMAKE_CURRENT_SOURCE_DIR}/bench/mpi/mpi_tune_bench.cpp)
    target_link_libraries(pneutune_mpi_bench PRIVATE pneutune_tune pneutune_warnings benchmark::benchmark)
  endif()
endif()

# Command-line tests (README examples, bad-input corpus): scripts in tests/cli/.
file(GLOB _cli CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cmake)
foreach(_script ${_cli})
  get_filename_component(_name ${_script} NAME_WE)
  add_test(NAME cli.${_name}
           COMMAND ${CMAKE_COMMAND} -DIDENTIFY=$<TARGET_FILE:pneutune-identify>
                   -DTUNE=$<TARGET_FILE:pneutune-tune> -DSRC=${PROJECT_SOURCE_DIR} -DBUILD=${PROJECT_BINARY_DIR}
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/cli_${_name} -DHAVE_MPI=${PNEUTUNE_HAVE_MPI}
                   -DDSP_FLOAT_LOG=$<TARGET_FILE:pneutune_dsp_float_log>
                   "-DMPIEXEC=${MPIEXEC_EXECUTABLE}" -P ${_script})
endforeach()
# Reports skipped (not passed) when pneutune was built without MPI or mpirun is missing.
set_tests_properties(cli.optimize_mpi PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED: ")

# libFuzzer harnesses (clang only): cmake -DCMAKE_CXX_COMPILER=clang++ -DPNEUTUNE_FUZZ=ON
option(PNEUTUNE_FUZZ "Build libFuzzer harnesses (needs clang)" OFF)
if(PNEUTUNE_FUZZ)
  add_subdirectory(fuzz)
endif()

# A cli script that cannot run here (a tool or build option missing) prints "SKIPPED: <why>" and
# stops, or prints it last when only part of it could run: ctest then reports the test skipped,
# never passed. Scripts print it only after every check that ran has passed, because a match marks
# the test skipped whatever its exit code.
foreach(_script ${_cli})
  get_filename_component(_name ${_script} NAME_WE)
  set_tests_properties(cli.${_name} PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED: ")
endforeach()
