magvis_module(io SOURCES h5.cpp
  DEPS magvis::core
  EXTERNAL HDF5::HDF5)
