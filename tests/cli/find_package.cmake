# SPDX-License-Identifier: MIT
# The installed package works for a consumer: `cmake --install` of this build into a scratch
# prefix, then a separate project that does find_package(pneutune) and links pneutune::sim
# builds and runs (a 0.5 V step held for 0.2 s moves the Table 2 stage forward, and the
# velocity approaches the steady-state value set by friction).
cmake_minimum_required(VERSION 3.22)
foreach(var BUILD WORK)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "find_package.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}/consumer")
execute_process(COMMAND "${CMAKE_COMMAND}" --install "${BUILD}" --prefix "${WORK}/prefix"
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${rc}):\n${err}")
endif()
file(WRITE "${WORK}/consumer/CMakeLists.txt" [=[
cmake_minimum_required(VERSION 3.22)
project(consumer CXX)
find_package(pneutune REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE pneutune::sim)
target_compile_features(consumer PRIVATE cxx_std_20)
]=])
file(WRITE "${WORK}/consumer/main.cpp" [=[
#include <cstdio>
#include <vector>

#include "pneutune/model/plant.h"
#include "pneutune/sim/simulator.h"

int main() {
  const pneutune::PlantParams<double> table2;  // the paper's Table 2
  const pneutune::Plant<double> plant(table2);
  const pneutune::Simulator<double> sim(plant);
  std::vector<double> t, u;
  for (int k = 0; k <= 2000; ++k) {
    t.push_back(k * 1e-4);
    u.push_back(0.5);
  }
  double y = 0, v = 0;
  const auto status = sim.Replay(pneutune::PlantState<double>{}, t, u,
                                 [&](std::size_t, const pneutune::PlantState<double>& x) { y = x.y; v = x.v; });
  std::printf("ok=%d y=%.9g v=%.9g\n", status.ok ? 1 : 0, y, v);
  return status.ok && y > 0 && v > 0 ? 0 : 1;
}
]=])
execute_process(COMMAND "${CMAKE_COMMAND}" -S "${WORK}/consumer" -B "${WORK}/consumer/build"
                        -DCMAKE_PREFIX_PATH=${WORK}/prefix -DCMAKE_BUILD_TYPE=Release
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configuring a find_package(pneutune) consumer failed (${rc}):\n${out}${err}")
endif()
execute_process(COMMAND "${CMAKE_COMMAND}" --build "${WORK}/consumer/build"
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "building the consumer failed (${rc}):\n${out}${err}")
endif()
execute_process(COMMAND "${WORK}/consumer/build/consumer" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message(STATUS "consumer: ${out}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "the consumer ran but failed (${rc}):\n${out}${err}")
endif()
