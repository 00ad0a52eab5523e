# SPDX-License-Identifier: MIT
cmake_minimum_required(VERSION 3.22)
project(pneutune VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PNEUTUNE_WERROR "Treat warnings as errors" OFF)
option(PNEUTUNE_SANITIZE "Build with AddressSanitizer + UBSan" OFF)
set(PNEUTUNE_IS_TOP_LEVEL ${PROJECT_IS_TOP_LEVEL})
option(PNEUTUNE_BUILD_TESTS "Build tests and benchmarks" ${PNEUTUNE_IS_TOP_LEVEL})

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(NLopt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Threads REQUIRED)
# Optional: with MPI, `mpirun -np N pneutune-tune optimize` spreads each evaluation over N ranks.
option(PNEUTUNE_MPI "Use MPI when found (multi-process tuning)" ON)
if(PNEUTUNE_MPI)
  find_package(MPI COMPONENTS CXX QUIET)
endif()
if(MPI_CXX_FOUND)
  set(PNEUTUNE_HAVE_MPI ON)
  message(STATUS "pneutune: MPI ${MPI_CXX_VERSION} found: mpirun spreads tuning over ranks")
else()
  set(PNEUTUNE_HAVE_MPI OFF)
  message(STATUS "pneutune: MPI not found: tuning runs in one process (threads)")
endif()

add_library(pneutune_warnings INTERFACE)
target_compile_options(pneutune_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       $<$<BOOL:${PNEUTUNE_WERROR}>:-Werror>)
if(PNEUTUNE_SANITIZE)
  target_compile_options(pneutune_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                         -fno-sanitize-recover=all)
  target_link_options(pneutune_warnings INTERFACE -fsanitize=address,undefined)
  # Under ASan Eigen uses its own aligned allocator while the prebuilt libceres frees with free():
  # The GNU C library's malloc is already 16-byte aligned, so tell Eigen to use it (avoids a bad-free report).
  target_compile_definitions(pneutune_warnings INTERFACE EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

configure_file(cmake/version.h.in ${PROJECT_BINARY_DIR}/generated/pneutune/version.h @ONLY)

# One library per part, each with its own include root, so that a part's headers and sources see
# only the parts it may use: model ← control ← sim ← io ← identify, tune ← app, and metrics
# (below sim) on its own. docs/architecture.md, "Layout", lists what each part owns.
include(cmake/PneutuneParts.cmake)
pneutune_add_part(model)
pneutune_add_part(control DEPENDS model Eigen3::Eigen)
pneutune_add_part(metrics)
pneutune_add_part(sim DEPENDS model control metrics)
pneutune_add_part(io DEPENDS model control metrics sim nlohmann_json::nlohmann_json)
# The C controller of `export --c-source`: the files of src/io/dsp/, embedded as they are.
set(PNEUTUNE_DSP_DIR ${PROJECT_SOURCE_DIR}/src/io/dsp)
set(_dsp_embedded ${PROJECT_BINARY_DIR}/generated/dsp_templates.cpp)
add_custom_command(
  OUTPUT ${_dsp_embedded}
  COMMAND ${CMAKE_COMMAND} -DHEADER=${PNEUTUNE_DSP_DIR}/pneutune_controller.h
          -DSOURCE=${PNEUTUNE_DSP_DIR}/pneutune_controller.c -DOUT=${_dsp_embedded}
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedDspSources.cmake
  DEPENDS ${PNEUTUNE_DSP_DIR}/pneutune_controller.h ${PNEUTUNE_DSP_DIR}/pneutune_controller.c
          ${PROJECT_SOURCE_DIR}/cmake/EmbedDspSources.cmake
  COMMENT "Embedding the DSP controller's C sources" VERBATIM)
target_sources(pneutune_io PRIVATE ${_dsp_embedded})
target_include_directories(pneutune_io PRIVATE ${PROJECT_SOURCE_DIR}/src/io)
pneutune_add_part(identify DEPENDS model sim io Ceres::ceres)
pneutune_add_part(tune DEPENDS model control metrics sim io NLopt::nlopt Threads::Threads)
if(PNEUTUNE_HAVE_MPI)
  target_link_libraries(pneutune_tune PRIVATE MPI::MPI_CXX)
  target_compile_definitions(pneutune_tune PRIVATE PNEUTUNE_HAVE_MPI=1)
endif()
# app: what the two command-line programs share (exit codes, command-line parsing). Not installed.
pneutune_add_part(app STATIC NO_INSTALL DEPENDS io)
target_include_directories(pneutune_app PUBLIC $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>)
if(TARGET CLI11::CLI11)
  target_link_libraries(pneutune_app PUBLIC CLI11::CLI11)
endif()

file(GLOB PNEUTUNE_IDENTIFY_APP CONFIGURE_DEPENDS identify/*.cpp)
add_executable(pneutune-identify ${PNEUTUNE_IDENTIFY_APP})
target_link_libraries(pneutune-identify PRIVATE pneutune_identify pneutune_app pneutune_warnings)
file(GLOB PNEUTUNE_TUNE_APP CONFIGURE_DEPENDS tune/*.cpp)
add_executable(pneutune-tune ${PNEUTUNE_TUNE_APP})
target_link_libraries(pneutune-tune PRIVATE pneutune_tune pneutune_app pneutune_warnings)
if(TARGET CLI11::CLI11)
  target_link_libraries(pneutune-identify PRIVATE CLI11::CLI11)
  target_link_libraries(pneutune-tune PRIVATE CLI11::CLI11)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS ${PNEUTUNE_INSTALLED_PARTS} EXPORT pneutuneTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS pneutune-identify pneutune-tune RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/pneutune DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_BINARY_DIR}/generated/pneutune/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pneutune)
install(EXPORT pneutuneTargets NAMESPACE pneutune:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pneutune)
configure_package_config_file(cmake/pneutuneConfig.cmake.in ${PROJECT_BINARY_DIR}/pneutuneConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pneutune)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/pneutuneConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/pneutuneConfig.cmake ${PROJECT_BINARY_DIR}/pneutuneConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/pneutune)

if(PNEUTUNE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
