// libFuzzer entry: any bytes as a survey XYZ file (io/xyz_convert.hpp),
// converted to HDF5 as `magvis convert` does (in chunks of 3 rows, to cross
// chunk boundaries, and once for line 1003.01 only); a conversion that
// succeeds must give a flat table that opens with every column readable.
// Seeds: fuzz_seeds xyz.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "fuzz_h5.hpp"
#include "fuzz_support.hpp"
#include "magvis/io/flat_table.hpp"
#include "magvis/io/xyz_convert.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace magvis;
  const std::string in = fuzz::writeScratch("flight.xyz", data, size);
  const std::string out = (fuzz::scratchDir() / "flight.h5").string();
  for (int pass = 0; pass < 2; ++pass) {
    io::XyzOptions o;
    o.chunk_rows = 3;
    if (pass == 1) o.lines = {"1003.01"};
    auto s = io::convertXyz(in, out, o);
    fuzz::checkError(s);
    if (!s) continue;
    auto t = io::FlatTable::open(out);
    if (!t) {
      std::fprintf(stderr, "the converted file does not open: %s\n", t.error().message.c_str());
      std::abort();
    }
    for (const std::string& name : t->names()) {
      auto c = t->column(name);
      if (!c) {
        std::fprintf(stderr, "a converted column does not read: %s\n", c.error().message.c_str());
        std::abort();
      }
    }
  }
  magvis::fuzz::checkNoOpenHdf5Objects();
  return 0;
}
