#include "magvis/net/receiver_source.hpp"

#include <type_traits>
#include <variant>

namespace magvis::net {

Result<std::optional<FlightItem>> ReceiverSource::next() {
  while (queue_.empty()) {
    auto n = receiver_.receive(idle_, [this](const RawMessage& raw) {
      DecodeResult d = decoder_.decode(raw);
      if (!d.ok()) return;
      std::visit(
          [this](const auto& x) {
            using T = std::decay_t<decltype(x)>;
            if constexpr (std::is_same_v<T, Solution>)
              ++solutions_skipped_;
            else if constexpr (std::is_same_v<T, CameraFrameInfo>)
              queue_.emplace_back(x);
            else
              queue_.emplace_back(Sample(x));
          },
          d.value().sample);
    });
    if (!n) return n.error();
    if (*n == 0) return std::optional<FlightItem>{};  // silent for `idle`: the end
  }
  std::optional<FlightItem> item = std::move(queue_.front());
  queue_.pop_front();
  return item;
}

}  // namespace magvis::net
