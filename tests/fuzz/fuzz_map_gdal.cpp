// libFuzzer entry: any bytes as a raster map through GDAL (io/map_gdal.cpp:
// GeoTIFF, netCDF, Surfer GRD, GXF, ...; GDAL tells the format by content),
// read as `magvis` reads a raster map (readMapGdal, rasterMapInfo): as it is,
// with the altitude given (--alt, for files without an ALT band), and with a
// CRS too (--crs EPSG:32615, for files that name none: the resampling path).
// GDAL itself is not instrumented. Seeds: fuzz_seeds map_gdal.
#include <cstddef>
#include <cstdint>

#include "fuzz_map.hpp"
#include "fuzz_support.hpp"
#include "magvis/io/map_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace magvis;
  const std::string p = fuzz::writeScratch("map.tif", data, size);
  fuzz::checkError(io::rasterMapInfo(p));
  for (int pass = 0; pass < 3; ++pass) {
    io::MapReadOptions o;
    if (pass > 0) o.alt_m = 300.0;
    if (pass > 1) o.crs = "EPSG:32615";
    auto m = io::readMapGdal(p, o);
    fuzz::checkError(m);
    if (m) fuzz::exerciseMap(*m);
  }
  return 0;
}
