// The wire codec: bit-exact round trips of every type, refusal of every
// structural defect by kind, and random input that never crashes.
#include "magvis/net/codec.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <string>

#include "net_fixture.hpp"

namespace magvis::net {
namespace {

using test::kAllTypes;
using test::randomSample;
using test::sameSample;

TEST(Codec, ChannelsAndNamesAreFixedAndDistinct) {
  std::set<std::string> channels;
  for (MessageType t : kAllTypes) {
    MessageType back{};
    ASSERT_TRUE(messageTypeOfChannel(channelName(t), &back)) << toString(t);
    EXPECT_EQ(back, t);
    channels.insert(channelName(t));
  }
  EXPECT_EQ(channels.size(), kMessageTypeCount);
  EXPECT_STREQ(channelName(MessageType::imu), "MAGVIS_IMU");
  EXPECT_STREQ(channelName(MessageType::solution), "MAGVIS_SOLUTION");
  EXPECT_STREQ(toString(MessageType::position_fix), "position_fix");
  MessageType t{};
  EXPECT_FALSE(messageTypeOfChannel("MAGVIS_IMU2", &t));
  EXPECT_FALSE(messageTypeOfChannel("", &t));
}

TEST(Codec, PayloadSizesAreTheLcmLayout) {
  // fingerprint 8 + header (8 + 4 + 8) = 28, then the fields without padding.
  EXPECT_EQ(payloadSize(MessageType::imu), 28u + 8 + 6 * 8);
  EXPECT_EQ(payloadSize(MessageType::scalar_mag), 28u + 8 + 4);
  EXPECT_EQ(payloadSize(MessageType::vector_mag), 28u + 3 * 8 + 4);
  EXPECT_EQ(payloadSize(MessageType::baro), 28u + 8);
  EXPECT_EQ(payloadSize(MessageType::position_fix), 28u + 8 + 3 * 8 + 9 * 8 + 1 + 4 + 8);
  EXPECT_EQ(payloadSize(MessageType::camera_frame), 28u + 8 + 3 * 4 + 8);
  EXPECT_EQ(payloadSize(MessageType::solution), 28u + 3 * 8 + 3 * 8 + 4 * 8 + 18 * 8 + 4 + 8 + 45 * 8);
}

TEST(Codec, EveryTypeRoundTripsBitExactlyIncludingNonFinite) {
  std::mt19937_64 rng(11);
  for (int k = 0; k < 300; ++k) {
    for (MessageType type : kAllTypes) {
      const WireSample s = randomSample(type, rng);
      const std::int64_t seq = static_cast<std::int64_t>(rng());
      const auto source = static_cast<std::int32_t>(rng());
      const std::vector<std::uint8_t> p = encodePayload(s, seq, source);
      ASSERT_EQ(p.size(), payloadSize(type));
      const DecodeResult d = decodePayload(channelName(type), p.data(), p.size());
      ASSERT_TRUE(d.ok()) << d.error().message;
      EXPECT_EQ(d.value().type, type);
      EXPECT_EQ(d.value().seq, seq);
      EXPECT_EQ(d.value().source, source);
      ASSERT_TRUE(sameSample(s, d.value().sample)) << toString(type);
      // The datagram carries the same message.
      const std::vector<std::uint8_t> g = encodeDatagram(s, seq, source, 7);
      const DecodeResult dg = decodeDatagram(g.data(), g.size());
      ASSERT_TRUE(dg.ok()) << dg.error().message;
      ASSERT_TRUE(sameSample(s, dg.value().sample));
      EXPECT_EQ(dg.value().seq, seq);
    }
  }
  // A plain NaN and an infinity reach the other side as they were.
  ScalarMagSample m{Time::fromNanoseconds(5), std::numeric_limits<double>::quiet_NaN(), 2};
  auto p = encodePayload(m, 0, 1);
  auto d = decodePayload("MAGVIS_SCALAR_MAG", p.data(), p.size());
  ASSERT_TRUE(d.ok());
  EXPECT_TRUE(std::isnan(std::get<ScalarMagSample>(d.value().sample).value_nT));
  BaroSample b{Time::fromNanoseconds(5), std::numeric_limits<double>::infinity()};
  p = encodePayload(b, 0, 1);
  d = decodePayload("MAGVIS_BARO", p.data(), p.size());
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(std::get<BaroSample>(d.value().sample).alt_m, std::numeric_limits<double>::infinity());
}

TEST(Codec, TheEncodingIsBigEndianFingerprintThenHeader) {
  BaroSample b{Time::fromNanoseconds(0x0102030405060708), 1.0};
  const auto p = encodePayload(b, 0x1112131415161718, 0x21222324);
  ASSERT_EQ(p.size(), 36u);
  const std::array<std::uint8_t, 28> header_and_time = {
      0,    0,    0,    0,    0,    0,    0,    0,      // fingerprint (checked below)
      0x11, 0x12, 0x13, 0x14, 0x15, 0x16, 0x17, 0x18,   // seq
      0x21, 0x22, 0x23, 0x24,                           // source
      0x01, 0x02, 0x03, 0x04, 0x05, 0x06, 0x07, 0x08};  // t_ns
  for (std::size_t i = 8; i < 28; ++i) EXPECT_EQ(p[i], header_and_time[i]) << "byte " << i;
  // 1.0 = 0x3ff0000000000000
  EXPECT_EQ(p[28], 0x3f);
  EXPECT_EQ(p[29], 0xf0);
  // Fingerprints differ between types (the channel alone does not make a payload valid).
  const auto q = encodePayload(ScalarMagSample{}, 0, 0);
  EXPECT_NE(std::vector<std::uint8_t>(p.begin(), p.begin() + 8), std::vector<std::uint8_t>(q.begin(), q.begin() + 8));
}

TEST(Codec, EveryTruncationOfEveryTypeIsRefusedAsTruncated) {
  std::mt19937_64 rng(3);
  int refused = 0;
  for (MessageType type : kAllTypes) {
    const auto p = encodePayload(randomSample(type, rng), 42, 3);
    for (std::size_t n = 0; n < p.size(); ++n) {
      // A copy of exactly n bytes, so a read past it would be caught by ASan.
      const std::vector<std::uint8_t> cut(p.begin(), p.begin() + static_cast<std::ptrdiff_t>(n));
      const DecodeResult d = decodePayload(channelName(type), cut.data(), cut.size());
      ASSERT_FALSE(d.ok()) << toString(type) << " " << n;
      EXPECT_EQ(d.error().kind, DecodeErrorKind::truncated) << toString(type) << " " << n << ": " << d.error().message;
      ++refused;
      // The same through the datagram framing.
      const auto g = frameDatagram(channelName(type), cut.data(), cut.size(), 0);
      const std::vector<std::uint8_t> gc(g.begin(), g.end());
      const DecodeResult dg = decodeDatagram(gc.data(), gc.size());
      ASSERT_FALSE(dg.ok());
      EXPECT_EQ(dg.error().kind, DecodeErrorKind::truncated);
    }
  }
  // sum of all payload sizes: 84 + 40 + 56 + 36 + 145 + 56 + 624 (the solution: 264 + 45 × 8 of cov_nav)
  EXPECT_EQ(refused, 1041);
  // The message names the channel, the length and the expected length.
  const auto p = encodePayload(BaroSample{}, 0, 0);
  const auto d = decodePayload("MAGVIS_BARO", p.data(), 20);
  EXPECT_EQ(d.error().message, "MAGVIS_BARO (baro_t): 20 bytes, message is 36");
  // Truncations of the framing itself.
  const auto g = encodeDatagram(BaroSample{}, 0, 0, 0);
  for (std::size_t n = 0; n < 8 + std::string("MAGVIS_BARO").size() + 1; ++n) {
    const std::vector<std::uint8_t> gc(g.begin(), g.begin() + static_cast<std::ptrdiff_t>(n));
    const auto r = decodeDatagram(gc.data(), gc.size());
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.error().kind, DecodeErrorKind::truncated) << n << ": " << r.error().message;
  }
}

TEST(Codec, AFlippedFingerprintByteIsRefusedAsBadFingerprint) {
  for (MessageType type : kAllTypes) {
    std::mt19937_64 rng(5);
    const auto good = encodePayload(randomSample(type, rng), 1, 1);
    for (std::size_t i = 0; i < 8; ++i) {
      for (std::uint8_t mask : {std::uint8_t{0x01}, std::uint8_t{0x80}}) {
        auto p = good;
        p[i] ^= mask;
        const auto d = decodePayload(channelName(type), p.data(), p.size());
        ASSERT_FALSE(d.ok());
        EXPECT_EQ(d.error().kind, DecodeErrorKind::bad_fingerprint) << toString(type) << " byte " << i;
      }
    }
  }
  // A valid payload on the wrong channel is a fingerprint mismatch too.
  const auto p = encodePayload(ImuSample{}, 0, 0);
  const auto d = decodePayload("MAGVIS_SOLUTION", p.data(), p.size());
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.error().kind, DecodeErrorKind::bad_fingerprint);
  EXPECT_NE(d.error().message.find("MAGVIS_SOLUTION (solution_t): fingerprint 0x"), std::string::npos)
      << d.error().message;
}

TEST(Codec, TrailingBytesAreRefusedAsBadSize) {
  for (MessageType type : kAllTypes) {
    for (std::size_t extra : {1u, 7u, 300u}) {
      std::mt19937_64 rng(9);
      auto p = encodePayload(randomSample(type, rng), 0, 0);
      p.resize(p.size() + extra, 0);
      const auto d = decodePayload(channelName(type), p.data(), p.size());
      ASSERT_FALSE(d.ok());
      EXPECT_EQ(d.error().kind, DecodeErrorKind::bad_size) << toString(type) << " +" << extra;
      EXPECT_NE(d.error().message.find("(" + std::to_string(extra) + " trailing bytes)"), std::string::npos);
    }
  }
}

TEST(Codec, DatagramFramingIsLcmsSmallMessageFormat) {
  const auto g = encodeDatagram(BaroSample{Time::fromNanoseconds(1), 2.0}, 0, 0, 0x01020304);
  ASSERT_EQ(g.size(), 8u + 12 + 36);
  const std::array<std::uint8_t, 8> head = {'L', 'C', '0', '2', 1, 2, 3, 4};
  for (std::size_t i = 0; i < head.size(); ++i) EXPECT_EQ(g[i], head[i]) << i;
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(g.data() + 8)), "MAGVIS_BARO");

  auto bad = g;
  bad[3] = '3';
  auto r = decodeDatagram(bad.data(), bad.size());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().kind, DecodeErrorKind::bad_magic);
  EXPECT_EQ(r.error().message, "datagram magic 0x4c433033, expected 0x4c433032 (\"LC02\")");

  const std::uint8_t other[] = {'L', 'C', '0', '2', 0, 0, 0, 0, 'F', 'O', 'O', 0, 1, 2};
  r = decodeDatagram(other, sizeof other);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().kind, DecodeErrorKind::unknown_channel);
  EXPECT_EQ(r.error().message, "channel 'FOO' is not a magvis channel");

  std::vector<std::uint8_t> long_name(8 + 100, 'A');
  std::copy(head.begin(), head.end(), long_name.begin());
  r = decodeDatagram(long_name.data(), long_name.size());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().kind, DecodeErrorKind::bad_channel);
  EXPECT_EQ(decodeDatagram(nullptr, 0).error().kind, DecodeErrorKind::truncated);
}

TEST(Codec, RandomBytesNeverCrashAndAreCountedByKind) {
  std::mt19937_64 rng(2024);
  std::array<int, kDecodeErrorKindCount> kinds{};
  int decoded = 0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    std::vector<std::uint8_t> bytes;
    const int mode = k % 4;
    if (mode == 0) {
      // pure noise of any length up to 400 bytes
      bytes.resize(rng() % 400);
      for (auto& b : bytes) b = static_cast<std::uint8_t>(rng());
    } else {
      // a valid datagram with some bytes changed, cut or extended
      const auto type = kAllTypes[rng() % kMessageTypeCount];
      bytes = encodeDatagram(randomSample(type, rng), 0, 0, 0);
      const int flips = static_cast<int>(rng() % 4);
      for (int f = 0; f < flips; ++f) bytes[rng() % bytes.size()] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
      if (mode == 2) bytes.resize(rng() % (bytes.size() + 1));
      if (mode == 3 && rng() % 2 == 0) bytes.resize(bytes.size() + rng() % 16, 0xAB);
    }
    const std::vector<std::uint8_t> exact(bytes);  // exact-size heap copy
    const DecodeResult r = decodeDatagram(exact.data(), exact.size());
    if (r.ok()) {
      ++decoded;
    } else {
      ++kinds[static_cast<std::size_t>(r.error().kind)];
      EXPECT_FALSE(r.error().message.empty());
    }
  }
  int refused = 0;
  for (int c : kinds) refused += c;
  EXPECT_EQ(decoded + refused, n);
  // Flipped bits inside fields are values, not structure: some decode.
  EXPECT_GT(decoded, 500);
  EXPECT_GT(kinds[static_cast<std::size_t>(DecodeErrorKind::bad_magic)], 4000);
  EXPECT_GT(kinds[static_cast<std::size_t>(DecodeErrorKind::truncated)], 2000);
  EXPECT_GT(kinds[static_cast<std::size_t>(DecodeErrorKind::bad_size)], 500);
  EXPECT_GT(kinds[static_cast<std::size_t>(DecodeErrorKind::bad_fingerprint)], 100);
  EXPECT_GT(kinds[static_cast<std::size_t>(DecodeErrorKind::unknown_channel)], 100);
}

}  // namespace
}  // namespace magvis::net
