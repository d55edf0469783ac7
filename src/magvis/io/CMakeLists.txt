# Files: HDF5 (the RAII wrapper), maps, flat flights, the magvis-flight
# reader, solutions. Depends on nothing above mag and sample (ARCHITECTURE.md
# §2): the writers of simulations live with the session, the vision files
# with vision, and the scenario a flight file carries is handed over as YAML
# text (config parses it).
magvis_module(io SOURCES h5.cpp h5_checked_driver.cpp map_file.cpp flat_flight.cpp flat_ins.cpp flight_file.cpp flight_reader.cpp
  solution_writer.cpp map_grid_csv.cpp flat_table.cpp xyz_convert.cpp map_mat.cpp gdal_raster.cpp map_gdal.cpp
  netcdf3_check.cpp survey_file.cpp
  DEPS magvis::core magvis::geo magvis::mag magvis::sample
  EXTERNAL HDF5::HDF5 PkgConfig::MATIO GDAL::GDAL)
