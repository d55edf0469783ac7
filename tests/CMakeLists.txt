add_library(magvis_test_support INTERFACE)
target_include_directories(magvis_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

magvis_test(core_time_test SOURCES core/time_test.cpp DEPS magvis::core)
magvis_test(core_result_test SOURCES core/result_test.cpp DEPS magvis::core)
magvis_test(geo_wgs84_test SOURCES geo/wgs84_test.cpp DEPS magvis::geo)
magvis_test(geo_attitude_test SOURCES geo/attitude_test.cpp
  DEPS magvis::geo magvis::io magvis_test_support)
magvis_test(mag_main_field_test SOURCES mag/main_field_test.cpp
  DEPS magvis::mag magvis_test_support)
magvis_test(mag_map_test SOURCES mag/map_test.cpp
  DEPS magvis::mag magvis::io magvis_test_support)
magvis_test(mag_continuation_test SOURCES mag/continuation_test.cpp
  DEPS magvis::mag magvis::io magvis_test_support)
magvis_test(mag_map_stack_test SOURCES mag/map_stack_test.cpp DEPS magvis::mag)
magvis_test(mag_synthetic_map_test SOURCES mag/synthetic_map_test.cpp DEPS magvis::mag)
magvis_test(io_h5_test SOURCES io/h5_test.cpp DEPS magvis::io)
magvis_test(io_map_file_test SOURCES io/map_file_test.cpp DEPS magvis::io)
magvis_test(ins_strapdown_test SOURCES ins/strapdown_test.cpp
  DEPS magvis::ins magvis::sim LABELS integration)
magvis_test(ins_pinson_test SOURCES ins/pinson_test.cpp DEPS magvis::ins magvis::sim)
magvis_test(ins_pinson_mc_test SOURCES ins/pinson_mc_test.cpp
  DEPS magvis::ins magvis::sim LABELS integration)
magvis_test(ins_magnav_compat_test SOURCES ins/magnav_compat_test.cpp
  DEPS magvis::ins magvis::io magvis_test_support)
magvis_test(ins_nav_error_test SOURCES ins/nav_error_test.cpp DEPS magvis::ins)
magvis_test(ins_imu_errors_test SOURCES ins/imu_errors_test.cpp DEPS magvis::ins)
magvis_test(sim_kinematic_trajectory_test SOURCES sim/kinematic_trajectory_test.cpp DEPS magvis::sim)
magvis_test(sim_imu_error_sim_test SOURCES sim/imu_error_sim_test.cpp DEPS magvis::sim)

# The command line: the demo with a perfect IMU must end both runs within
# 0.5 m of the truth, horizontally and vertically; bad options are refused.
add_test(NAME app_ins_demo_perfect COMMAND magvis ins-demo)
set_tests_properties(app_ins_demo_perfect PROPERTIES LABELS integration
  PASS_REGULAR_EXPRESSION "final: horizontal 0\\.[0-4][0-9]* m, down -?0\\.[0-4][0-9]* m[^\n]*\n.*final: horizontal 0\\.[0-4][0-9]* m, down -?0\\.[0-4][0-9]* m")
add_test(NAME app_ins_demo_rejects_bad_grade COMMAND magvis ins-demo --imu superb)
set_tests_properties(app_ins_demo_rejects_bad_grade PROPERTIES LABELS unit WILL_FAIL TRUE)
