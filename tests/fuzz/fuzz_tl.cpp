// libFuzzer entry: any bytes as a Tolles-Lawson coefficient file
// (config/tl_coefficients.hpp), read as `magvis compensate` reads it; a file
// that reads must write and read back. Seeds: fuzz_seeds tl.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "fuzz_support.hpp"
#include "magvis/config/tl_coefficients.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace magvis;
  const std::string p = fuzz::writeScratch("tl.yaml", data, size);
  auto c = config::readTlCoefficients(p);
  fuzz::checkError(c);
  if (!c) return 0;
  const std::string again = (fuzz::scratchDir() / "tl_again.yaml").string();
  auto w = config::writeTlCoefficients(again, *c);
  auto r = w ? config::readTlCoefficients(again) : Result<config::TlCoefficientFile>(w.error());
  if (!r) {
    std::fprintf(stderr, "a coefficient file that read does not write and read back: %s\n", r.error().message.c_str());
    std::abort();
  }
  return 0;
}
