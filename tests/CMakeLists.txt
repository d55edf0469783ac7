add_library(magvis_test_support INTERFACE)
target_include_directories(magvis_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

magvis_test(core_time_test SOURCES core/time_test.cpp DEPS magvis::core)
magvis_test(core_result_test SOURCES core/result_test.cpp DEPS magvis::core)
magvis_test(geo_wgs84_test SOURCES geo/wgs84_test.cpp DEPS magvis::geo)
magvis_test(geo_attitude_test SOURCES geo/attitude_test.cpp
  DEPS magvis::geo magvis::io magvis_test_support)
magvis_test(io_h5_test SOURCES io/h5_test.cpp DEPS magvis::io)
magvis_test(ins_strapdown_test SOURCES ins/strapdown_test.cpp
  DEPS magvis::ins magvis::sim LABELS integration)
magvis_test(ins_pinson_test SOURCES ins/pinson_test.cpp DEPS magvis::ins magvis::sim)
magvis_test(ins_pinson_mc_test SOURCES ins/pinson_mc_test.cpp
  DEPS magvis::ins magvis::sim LABELS integration)
magvis_test(ins_magnav_compat_test SOURCES ins/magnav_compat_test.cpp
  DEPS magvis::ins magvis::io magvis_test_support)
magvis_test(ins_imu_errors_test SOURCES ins/imu_errors_test.cpp DEPS magvis::ins)
magvis_test(sim_kinematic_trajectory_test SOURCES sim/kinematic_trajectory_test.cpp DEPS magvis::sim)
magvis_test(sim_imu_error_sim_test SOURCES sim/imu_error_sim_test.cpp DEPS magvis::sim)
