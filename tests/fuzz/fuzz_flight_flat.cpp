// libFuzzer entry: any bytes as a MagNav.jl / SGL flat flight in HDF5 (or
// MATLAB v5: the same readers), through every flat-flight reader
// (fuzz_flat.hpp). Seeds: fuzz_seeds flight_flat.
#include <cstddef>
#include <cstdint>

#include "fuzz_flat.hpp"
#include "fuzz_h5.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  magvis::fuzz::readFlatFlight(magvis::fuzz::writeScratch("flight.h5", data, size));
  magvis::fuzz::checkNoOpenHdf5Objects();
  return 0;
}
