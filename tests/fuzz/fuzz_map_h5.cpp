// libFuzzer entry: any bytes as a MagNav.jl HDF5 map (io/map_file.hpp), read
// as `magvis` reads a map file (readMap, mapFileInfo) and through
// readMapH5Into (`magvis map upward`). Seeds: fuzz_seeds map_h5.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "fuzz_map.hpp"
#include "fuzz_h5.hpp"
#include "fuzz_support.hpp"
#include "magvis/io/map_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace magvis;
  const std::string p = fuzz::writeScratch("map.h5", data, size);
  // readMap sends an HDF5 file without a `map` dataset to GDAL: fuzz_map_gdal's
  // ground; here the HDF5 reader alone.
  auto m = io::readMapH5(p);
  fuzz::checkError(m);
  if (m) fuzz::exerciseMap(*m);
  fuzz::checkError(io::mapFileInfo(p));
  std::vector<double> values;
  auto g = io::readMapH5Into(p, [&](const mag::MapGrid& h) -> Result<double*> {
    const auto n = static_cast<std::size_t>(h.nx) * static_cast<std::size_t>(h.ny);
    if (h.nx <= 0 || h.ny <= 0 || n > (std::size_t{1} << 24)) return Error{"fuzz: grid too large for the buffer"};
    values.assign(n, 0.0);
    return values.data();
  });
  fuzz::checkError(g);
  magvis::fuzz::checkNoOpenHdf5Objects();
  return 0;
}
