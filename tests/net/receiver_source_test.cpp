// A Receiver as a SampleSource (net/receiver_source.hpp), on LCM's in-process
// memq:// bus: the sensor samples and camera frames in the order sent,
// solutions skipped and counted, the end after the idle time.
#include "magvis/net/receiver_source.hpp"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "net_fixture.hpp"

namespace magvis::net {
namespace {

using test::kAllTypes;
using test::randomSample;
using test::sameSample;

TEST(ReceiverSource, GivesEverySampleInTheOrderSentAndEndsOnSilence) {
  auto bus = LcmBus::open("memq://", 3);
  ASSERT_TRUE(bus.ok()) << bus.error().message;
  std::mt19937_64 rng(21);
  std::vector<WireSample> sent;
  for (int k = 0; k < 5; ++k)
    for (MessageType t : kAllTypes) sent.push_back(randomSample(t, rng));
  for (const WireSample& s : sent) ASSERT_TRUE((*bus)->send(s).ok());

  ReceiverSource source(**bus, milliseconds(50));
  std::vector<WireSample> got;
  for (;;) {
    auto item = source.next();
    ASSERT_TRUE(item) << item.error().message;
    if (!*item) break;
    std::visit(
        [&](const auto& x) {
          using T = std::decay_t<decltype(x)>;
          if constexpr (std::is_same_v<T, Sample>) {
            std::visit(
                [&](const auto& y) {
                  if constexpr (!std::is_same_v<std::decay_t<decltype(y)>, InsSolutionSample>) got.emplace_back(y);
                },
                x);
          } else if constexpr (std::is_same_v<T, CameraFrameInfo>) {
            got.emplace_back(x);
          }
        },
        **item);
  }
  // Every message but the solutions, bit for bit, in the order sent.
  std::vector<WireSample> expected;
  for (const WireSample& s : sent)
    if (!std::holds_alternative<Solution>(s)) expected.push_back(s);
  ASSERT_EQ(got.size(), expected.size());
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_TRUE(sameSample(expected[i], got[i])) << "message " << i;
  EXPECT_EQ(source.solutionsSkipped(), 5u);
  EXPECT_EQ(source.decoder().decoded(), sent.size());
  EXPECT_EQ(source.decoder().refusedTotal(), 0u);
}

}  // namespace
}  // namespace magvis::net
