magvis_module(io SOURCES h5.cpp map_file.cpp
  DEPS magvis::core magvis::mag
  EXTERNAL HDF5::HDF5)
