// libFuzzer entry: any bytes as a MagNav.jl CSV map folder (io/map_file.hpp),
// cut at every NUL byte into the folder's files in the order xx.csv, yy.csv,
// alt.csv, map.csv, mask.csv, std.csv (fewer parts: the later files are
// absent; more: the rest is ignored), read by readMap as `magvis` does.
// Seeds: fuzz_seeds map_csv.
#include <cstddef>
#include <cstdint>
#include <filesystem>

#include "fuzz_map.hpp"
#include "fuzz_support.hpp"
#include "magvis/io/map_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace magvis;
  namespace fs = std::filesystem;
  static const char* const kFiles[] = {"xx.csv", "yy.csv", "alt.csv", "map.csv", "mask.csv", "std.csv"};
  const fs::path dir = fuzz::scratchDir() / "map";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto parts = fuzz::splitInput(data, size, '\0');
  for (std::size_t i = 0; i < parts.size() && i < 6; ++i) fuzz::writeScratch(std::string("map/") + kFiles[i], parts[i]);
  auto m = io::readMap(dir.string());
  fuzz::checkError(m);
  if (m) fuzz::exerciseMap(*m);
  return 0;
}
