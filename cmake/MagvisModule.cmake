# Precompiled headers. Every library target reuses one precompiled header of
# the standard library and Eigen (magvis_pch_lib), every test one that adds
# GoogleTest (magvis_pch_test, tests/CMakeLists.txt): the headers are parsed
# once per build instead of once per translation unit. They only add
# includes, so a source still compiles without them (MAGVIS_PCH=OFF).
set(MAGVIS_PCH_STD <algorithm> <array> <cmath> <cstdint> <cstdio> <functional> <limits> <memory> <optional>
    <sstream> <string> <utility> <variant> <vector>)

# magvis_pch_target(<name> [DEPS ...] HEADERS ...): a small static library
# whose only job is to own a precompiled header for others to reuse.
function(magvis_pch_target name)
  cmake_parse_arguments(P "" "" "DEPS;HEADERS" ${ARGN})
  set(src ${CMAKE_CURRENT_BINARY_DIR}/${name}.cpp)
  file(WRITE ${src} "// The owner of the ${name} precompiled header (cmake/MagvisModule.cmake).\n")
  add_library(${name} STATIC ${src})
  target_link_libraries(${name} PRIVATE ${P_DEPS} magvis_warnings)
  target_precompile_headers(${name} PRIVATE ${P_HEADERS})
endfunction()

function(magvis_use_pch target pch)
  if(MAGVIS_PCH)
    target_precompile_headers(${target} REUSE_FROM ${pch})
  endif()
endfunction()

# magvis_module(<name> SOURCES ... [DEPS ...] [EXTERNAL ...])
# One library target per module: magvis_<name>, aliased magvis::<name>.
function(magvis_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS;EXTERNAL" ${ARGN})
  set(target magvis_${name})
  if(M_SOURCES)
    add_library(${target} STATIC ${M_SOURCES})
    target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR}/src)
    target_link_libraries(${target} PUBLIC ${M_DEPS} ${M_EXTERNAL} PRIVATE magvis_warnings)
    magvis_use_pch(${target} magvis_pch_lib)
  else()
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE ${PROJECT_SOURCE_DIR}/src)
    target_link_libraries(${target} INTERFACE ${M_DEPS} ${M_EXTERNAL})
  endif()
  add_library(magvis::${name} ALIAS ${target})
endfunction()

# magvis_test(<name> SOURCES ... DEPS ... [LABELS ...] [PREFIX <prefix>] [RUN_SERIAL])
# A GoogleTest executable registered with gtest_discover_tests. The vendored
# reference data are found through MAGVIS_TEST_DATA_DIR (tests/data) and
# MAGVIS_DATA_DIR (data: the bundled magnetic model). PREFIX is put
# before each discovered test name (e.g. "vision." so `ctest -R vision` selects
# a module's tests). RUN_SERIAL: ctest runs these tests alone (timing tests).
function(magvis_test name)
  cmake_parse_arguments(T "RUN_SERIAL" "PREFIX" "SOURCES;DEPS;LABELS" ${ARGN})
  if(NOT T_LABELS)
    set(T_LABELS unit)
  endif()
  # MAGVIS_TEST_LABELS (a list; empty: all) keeps only the tests with one of
  # these labels: the sanitizer pass builds and runs the unit tests alone. The
  # others stay targets (so their callers' target_* calls hold) but are not
  # built by default nor registered.
  set(keep TRUE)
  if(MAGVIS_TEST_LABELS)
    set(keep FALSE)
    foreach(l IN LISTS T_LABELS)
      if(l IN_LIST MAGVIS_TEST_LABELS)
        set(keep TRUE)
      endif()
    endforeach()
  endif()
  if(keep)
    add_executable(${name} ${T_SOURCES})
  else()
    add_executable(${name} EXCLUDE_FROM_ALL ${T_SOURCES})
  endif()
  target_link_libraries(${name} PRIVATE ${T_DEPS} GTest::gtest GTest::gtest_main magvis_warnings)
  magvis_use_pch(${name} magvis_pch_test)
  if(NOT keep)
    return()
  endif()
  target_compile_definitions(${name} PRIVATE
    MAGVIS_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data" MAGVIS_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
  set(prefix_args)
  if(T_PREFIX)
    set(prefix_args TEST_PREFIX "${T_PREFIX}")
  endif()
  set(serial_args)
  if(T_RUN_SERIAL)
    set(serial_args RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${name}
    ${prefix_args}
    PROPERTIES LABELS "${T_LABELS}" ${serial_args}
    DISCOVERY_TIMEOUT 60)
endfunction()
