magvis_module(sim SOURCES kinematic_trajectory.cpp imu_error_sim.cpp free_inertial.cpp profiles.cpp reference_imagery.cpp camera_sim.cpp
  calibration_flight.cpp flight_plan.cpp scenario.cpp sensors.cpp terrain.cpp flight_simulator.cpp magnetic_world.cpp
  crustal_truth.cpp survey_sim.cpp
  DEPS magvis::ins magvis::mag magvis::sample magvis::vision)
