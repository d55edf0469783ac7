magvis_module(sim SOURCES kinematic_trajectory.cpp imu_error_sim.cpp free_inertial.cpp profiles.cpp
  calibration_flight.cpp
  DEPS magvis::ins magvis::mag magvis::sample)
