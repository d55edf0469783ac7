#include "magvis/sim/scenario.hpp"

namespace magvis::sim {

std::uint64_t streamSeed(std::uint64_t master, std::uint64_t stream) {
  // SplitMix64 (Steele, Lea & Flood 2014) of the combined value: well-mixed,
  // distinct streams for distinct (master, stream) pairs.
  std::uint64_t z = master * 0x9E3779B97F4A7C15ULL + stream + 0x632BE59BD9B4E019ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

}  // namespace magvis::sim
