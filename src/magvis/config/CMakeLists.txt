# YAML → option structs through one schema engine (schema.hpp): scenarios,
# run configurations (filter, engine, vision, magnetic model), Tolles-Lawson
# coefficient files, fault plans. DEPS: the modules whose option structs it fills.
magvis_module(config SOURCES schema.cpp sections.cpp run_config.cpp filter_config.cpp main_field_config.cpp
  scenario_file.cpp tl_coefficients.cpp fault_plan.cpp
  DEPS magvis::core magvis::ins magvis::mag magvis::engine magvis::vision magvis::sim magvis::net
  EXTERNAL yaml-cpp)
