// libFuzzer entry: any bytes as a flat flight in CSV (a header row of column
// names, one row per sample), through every flat-flight reader
// (fuzz_flat.hpp). Seeds: fuzz_seeds flight_csv.
#include <cstddef>
#include <cstdint>

#include "fuzz_flat.hpp"
#include "fuzz_h5.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  magvis::fuzz::readFlatFlight(magvis::fuzz::writeScratch("flight.csv", data, size));
  magvis::fuzz::checkNoOpenHdf5Objects();
  return 0;
}
