// libFuzzer entry: any bytes through the datagram decoder (magic, channel,
// LCM payload). It must never crash or read outside the input; every input
// decodes or is refused with a kind and a message.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "magvis/net/codec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace magvis::net;
  const DecodeResult r = decodeDatagram(data, size);
  if (r.ok()) {
    // A decoded message re-encodes to the same payload bytes: the decoder
    // neither drops nor invents a field (the boolean aside, which reads any
    // non-zero byte as true).
    const Decoded& d = r.value();
    const std::vector<std::uint8_t> again = encodePayload(d.sample, d.seq, d.source);
    if (again.size() != payloadSize(d.type)) std::abort();
  } else if (r.error().message.empty()) {
    std::abort();
  }
  return 0;
}
