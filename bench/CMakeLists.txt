add_executable(bench_ins bench_ins.cpp)
target_link_libraries(bench_ins PRIVATE magvis::ins magvis::sim benchmark::benchmark magvis_warnings)
