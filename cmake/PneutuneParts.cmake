# SPDX-License-Identifier: MIT
# pneutune_add_part(<name> [STATIC] [NO_INSTALL] [DEPENDS <part or target>...])
#
# One library per part: pneutune_<name> (alias pneutune::<name>) from src/<name>/*.cpp, or an
# INTERFACE library when the part is headers only. Its headers are include/pneutune/<name>/*.h.
#
# The include direction is enforced by the build, not by convention: each part gets an include
# root of its own in the build tree, <build>/parts/<name>/pneutune/<name> (a link to the source
# folder), and sees only its own root and those of the parts it DEPENDS on. So a model header
# that includes "pneutune/io/..." does not compile. Every header is also compiled alone
# (pneutune_<name>_headers, built with the tests), which catches a violation in a headers-only
# part and a header that leans on what its includer included before it.
function(pneutune_add_part name)
  cmake_parse_arguments(PART "STATIC;NO_INSTALL" "" "DEPENDS" ${ARGN})
  set(lib pneutune_${name})
  set(root ${PROJECT_BINARY_DIR}/parts/${name})
  set(headers_dir ${PROJECT_SOURCE_DIR}/include/pneutune/${name})
  if(NOT IS_DIRECTORY ${headers_dir})
    message(FATAL_ERROR "pneutune_add_part(${name}): no folder include/pneutune/${name}")
  endif()
  file(MAKE_DIRECTORY ${root}/pneutune)
  if(NOT IS_SYMLINK ${root}/pneutune/${name})
    file(CREATE_LINK ${headers_dir} ${root}/pneutune/${name} SYMBOLIC)
  endif()

  file(GLOB sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${name}/*.cpp)
  if(sources)
    if(PART_STATIC)
      add_library(${lib} STATIC ${sources})
    else()
      add_library(${lib} ${sources})
    endif()
    set(scope PUBLIC)
    set_target_properties(${lib} PROPERTIES POSITION_INDEPENDENT_CODE ON)
    target_link_libraries(${lib} PRIVATE $<BUILD_INTERFACE:pneutune_warnings>)
  else()
    add_library(${lib} INTERFACE)
    set(scope INTERFACE)
  endif()
  add_library(pneutune::${name} ALIAS ${lib})
  set_target_properties(${lib} PROPERTIES EXPORT_NAME ${name})
  target_compile_features(${lib} ${scope} cxx_std_20)
  target_include_directories(${lib} ${scope} $<BUILD_INTERFACE:${root}> $<INSTALL_INTERFACE:include>)
  foreach(dep ${PART_DEPENDS})
    if(TARGET pneutune_${dep})
      target_link_libraries(${lib} ${scope} pneutune_${dep})
    else()
      target_link_libraries(${lib} ${scope} ${dep})
    endif()
  endforeach()

  if(NOT PART_NO_INSTALL)
    set(PNEUTUNE_INSTALLED_PARTS ${PNEUTUNE_INSTALLED_PARTS} ${lib} PARENT_SCOPE)
  endif()

  if(PNEUTUNE_BUILD_TESTS)
    file(GLOB headers CONFIGURE_DEPENDS ${headers_dir}/*.h)
    set(checks)
    foreach(h ${headers})
      get_filename_component(stem ${h} NAME_WE)
      set(check ${PROJECT_BINARY_DIR}/parts/header-checks/${name}/${stem}.cpp)
      file(CONFIGURE OUTPUT ${check} CONTENT "#include \"pneutune/${name}/${stem}.h\"\n" @ONLY)
      list(APPEND checks ${check})
    endforeach()
    if(checks)
      add_library(${lib}_headers OBJECT ${checks})
      target_link_libraries(${lib}_headers PRIVATE ${lib} pneutune_warnings)
    endif()
  endif()
endfunction()
