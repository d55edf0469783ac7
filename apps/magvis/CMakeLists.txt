add_executable(magvis main.cpp ins_demo.cpp)
target_link_libraries(magvis PRIVATE magvis::ins magvis::sim CLI11::CLI11 magvis_warnings)
