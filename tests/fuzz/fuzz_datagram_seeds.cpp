// Writes one valid datagram of every message type into a folder: the seed
// corpus of fuzz_datagram, so the fuzzer starts past the magic, channel
// names and fingerprints.
#include <cstdio>
#include <string>

#include "magvis/net/codec.hpp"

int main(int argc, char** argv) {
  using namespace magvis::net;
  if (argc != 2) {
    std::fprintf(stderr, "usage: fuzz_datagram_seeds FOLDER\n");
    return 2;
  }
  const WireSample samples[] = {magvis::ImuSample{},  magvis::ScalarMagSample{}, magvis::VectorMagSample{},
                                magvis::BaroSample{}, magvis::PositionFix{},     magvis::CameraFrameInfo{},
                                magvis::Solution{}};
  for (const WireSample& s : samples) {
    const auto d = encodeDatagram(s, 1, 1, 1);
    const std::string path = std::string(argv[1]) + "/seed_" + toString(messageTypeOf(s));
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (f == nullptr || std::fwrite(d.data(), 1, d.size(), f) != d.size()) {
      std::fprintf(stderr, "%s: cannot write\n", path.c_str());
      return 1;
    }
    std::fclose(f);
  }
  return 0;
}
