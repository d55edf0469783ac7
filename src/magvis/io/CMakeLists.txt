magvis_module(io SOURCES h5.cpp map_file.cpp config.cpp tl_coefficients.cpp flat_flight.cpp flat_ins.cpp flight_file.cpp flight_reader.cpp solution_writer.cpp scenario_file.cpp filter_config.cpp vision_files.cpp
  DEPS magvis::core magvis::mag magvis::sim magvis::engine magvis::vision
  EXTERNAL HDF5::HDF5 yaml-cpp)
