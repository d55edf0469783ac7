magvis_module(mag SOURCES main_field.cpp map.cpp continuation.cpp map_stack.cpp synthetic_map.cpp butterworth.cpp
  tolles_lawson.cpp
  DEPS magvis::geo
  EXTERNAL PkgConfig::FFTW3)
