add_executable(magvis main.cpp ins_demo.cpp map_cmd.cpp field_cmd.cpp calibrate_cmd.cpp
  compensate_cmd.cpp simulate_cmd.cpp)
target_link_libraries(magvis PRIVATE magvis::ins magvis::sim magvis::mag magvis::io CLI11::CLI11 magvis_warnings)
