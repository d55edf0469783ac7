// libFuzzer entry: any bytes as a magvis-flight file (io/flight_reader.hpp):
// opened and streamed to the end two rows at a time, as `magvis run` and
// `magvis replay` read it, its scenario text parsed, its map and its
// magnetometer columns read (`magvis calibrate`, `compensate`). Seeds:
// fuzz_seeds flight_h5.
#include <cstddef>
#include <cstdint>

#include "fuzz_map.hpp"
#include "fuzz_h5.hpp"
#include "fuzz_support.hpp"
#include "magvis/config/scenario_file.hpp"
#include "magvis/io/flight_file.hpp"
#include "magvis/io/flight_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace magvis;
  const std::string p = fuzz::writeScratch("flight.h5", data, size);
  {  // the reader closes the file before checkNoOpenHdf5Objects
    auto r = io::FlightReader::open(p, 2);
    fuzz::checkError(r);
    if (r) {
      const io::FlightHeader& h = (*r)->header();
      fuzz::checkError(config::parseScenario(h.scenario_yaml, p + " /scenario"));
      if (h.map) fuzz::exerciseMap(*h.map);
      for (;;) {
        auto n = (*r)->next();
        fuzz::checkError(n);
        if (!n || !*n) break;
      }
    }
  }
  auto m = io::readFlightMap(p);
  fuzz::checkError(m);
  if (m) fuzz::exerciseMap(*m);
  fuzz::checkError(io::readMagnetometerColumns(p, "flux_a", "mag_1_uc"));
  magvis::fuzz::checkNoOpenHdf5Objects();
  return 0;
}
