magvis_module(ins SOURCES imu_errors.cpp strapdown.cpp pinson.cpp magnav_compat.cpp nav_error.cpp
  DEPS magvis::geo magvis::sample)
