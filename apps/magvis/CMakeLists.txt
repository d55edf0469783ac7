# The default scenario is compiled in (magvis demo needs no file).
set(DEFAULT_SCENARIO_FILE ${PROJECT_SOURCE_DIR}/scenarios/default.yaml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${DEFAULT_SCENARIO_FILE})
file(READ ${DEFAULT_SCENARIO_FILE} MAGVIS_DEFAULT_SCENARIO)
configure_file(default_scenario.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/default_scenario.cpp @ONLY)

# The command line: wiring over the session library and the modules below it.
add_executable(magvis main.cpp ins_demo.cpp map_cmd.cpp field_cmd.cpp calibrate_cmd.cpp
  compensate_cmd.cpp simulate_cmd.cpp demo_cmd.cpp run_cmd.cpp report_cmd.cpp vision_cmd.cpp
  serve_cmd.cpp replay_cmd.cpp convert_cmd.cpp stop_signals.cpp
  ${CMAKE_CURRENT_BINARY_DIR}/default_scenario.cpp)
target_include_directories(magvis PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(magvis PRIVATE magvis::session magvis::ins magvis::sim magvis::mag magvis::io magvis::config
  magvis::engine magvis::eval magvis::vision magvis::net CLI11::CLI11 magvis_warnings)

# `cmake --install build [--prefix P]`: the command line and the magnetic
# model it finds by itself beside it (P/share/magvis/magnetic, with its
# provenance).
include(GNUInstallDirs)
install(TARGETS magvis RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/magnetic DESTINATION ${CMAKE_INSTALL_DATADIR}/magvis)
