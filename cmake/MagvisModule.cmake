# magvis_module(<name> SOURCES ... [DEPS ...] [EXTERNAL ...])
# One library target per module: magvis_<name>, aliased magvis::<name>.
function(magvis_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS;EXTERNAL" ${ARGN})
  set(target magvis_${name})
  if(M_SOURCES)
    add_library(${target} STATIC ${M_SOURCES})
    target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR}/src)
    target_link_libraries(${target} PUBLIC ${M_DEPS} ${M_EXTERNAL} PRIVATE magvis_warnings)
  else()
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE ${PROJECT_SOURCE_DIR}/src)
    target_link_libraries(${target} INTERFACE ${M_DEPS} ${M_EXTERNAL})
  endif()
  add_library(magvis::${name} ALIAS ${target})
endfunction()

# magvis_test(<name> SOURCES ... DEPS ... [LABELS ...] [PREFIX <prefix>] [RUN_SERIAL])
# A GoogleTest executable registered with gtest_discover_tests. Tests that need
# ../shared read MAGVIS_SHARED_DIR from the environment (set here to the cache
# value unless the caller's environment already overrides it). PREFIX is put
# before each discovered test name (e.g. "vision." so `ctest -R vision` selects
# a module's tests). RUN_SERIAL: ctest runs these tests alone (timing tests).
function(magvis_test name)
  cmake_parse_arguments(T "RUN_SERIAL" "PREFIX" "SOURCES;DEPS;LABELS" ${ARGN})
  if(NOT T_LABELS)
    set(T_LABELS unit)
  endif()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_DEPS} GTest::gtest GTest::gtest_main magvis_warnings)
  target_compile_definitions(${name} PRIVATE
    MAGVIS_SHARED_DIR_DEFAULT="${MAGVIS_SHARED_DIR}")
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
