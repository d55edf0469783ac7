// libFuzzer entry: any bytes as an LCM log file (net/log.hpp, LCM's eventlog
// reader), read to the end as `magvis serve --in file://LOG` reads it, every
// event's payload decoded by its channel (net/codec.hpp). LCM's C library is
// not instrumented. Seeds: fuzz_seeds lcm_log.
#include <cstddef>
#include <cstdint>

#include "fuzz_support.hpp"
#include "magvis/net/codec.hpp"
#include "magvis/net/log.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace magvis;
  const std::string p = fuzz::writeScratch("stream.lcmlog", data, size);
  auto r = net::LogReader::open(p);
  fuzz::checkError(r);
  if (!r) return 0;
  for (;;) {
    auto e = r->next();
    fuzz::checkError(e);
    if (!e || !*e) break;
    const net::LogEvent& ev = **e;
    const net::DecodeResult d = net::decodePayload(ev.channel, ev.data.data(), ev.data.size());
    if (!d.ok() && d.error().message.empty()) std::abort();
  }
  return 0;
}
