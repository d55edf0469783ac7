find_package(nlohmann_json 3.10 REQUIRED)
magvis_module(session SOURCES flight_setup.cpp run_output.cpp vision_report.cpp vision_aid.cpp summary.cpp session.cpp
  run_result.cpp run_scenario.cpp run_flight.cpp run_flat.cpp serve.cpp map_stack_cost.cpp
  vision_tools.cpp compensation_tools.cpp replay.cpp map_tools.cpp simulate_tools.cpp flight_writers.cpp
  DEPS magvis::engine magvis::sim magvis::vision magvis::io magvis::config magvis::eval magvis::net
  EXTERNAL nlohmann_json::nlohmann_json)
