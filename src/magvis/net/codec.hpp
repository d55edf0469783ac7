#pragma once
// Wire codec of the samples that travel between processes (ARCHITECTURE.md §1):
// one LCM message type per sample type (src/magvis/net/lcm/*.lcm, package
// magvis_lcm), one fixed LCM channel per type.
//
// Payload = the LCM encoding of the message: the type's 64-bit fingerprint
// (big-endian), then the fields in declaration order, big-endian, without
// padding. Every magvis message has a fixed size (fixed arrays, no strings),
// so a payload of any other length is refused: shorter is `truncated`, longer
// `bad_size`. Every message starts with header_t {int64 seq, int32 source,
// int64 t_ns}: seq counts per (channel, source) from 0, one per message; t_ns
// is the sample time on the magvis::Time scale.
//
// Datagram (UDP unicast, one message per datagram) = LCM's small-message UDP
// framing, so the packets are the same as LCM's own for messages this small:
//
//   offset  size  field
//   0       4     magic 0x4c433032 ("LC02"), big-endian uint32
//   4       4     datagram sequence number, big-endian uint32 (the sender's
//                 datagram counter; loss is accounted on header.seq instead)
//   8       n+1   channel name, n ≤ 63 bytes, NUL-terminated
//   9+n     ...   payload (above), up to the end of the datagram
//
// The decoder takes untrusted bytes: it never reads outside [bytes, bytes +
// size) and never throws on content. It refuses what is structurally wrong
// (length, fingerprint, magic, channel) and passes every value through as is,
// NaN and infinities included: judging values is the engine's job (it counts
// them).
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "magvis/sample/imu_sample.hpp"
#include "magvis/sample/samples.hpp"
#include "magvis/sample/solution.hpp"

namespace magvis::net {

using WireSample = std::variant<ImuSample, ScalarMagSample, VectorMagSample, BaroSample, PositionFix, CameraFrameInfo,
                                Solution>;

/// One per WireSample alternative, in the same order.
enum class MessageType { imu, scalar_mag, vector_mag, baro, position_fix, camera_frame, solution };
constexpr std::size_t kMessageTypeCount = 7;

/// "imu", "scalar_mag", ... (the enumerator's name).
const char* toString(MessageType type);
/// The fixed LCM channel of a type: "MAGVIS_IMU", "MAGVIS_SCALAR_MAG",
/// "MAGVIS_VECTOR_MAG", "MAGVIS_BARO", "MAGVIS_POSITION_FIX",
/// "MAGVIS_CAMERA_FRAME", "MAGVIS_SOLUTION".
const char* channelName(MessageType type);
/// The type carried on `channel`, or false if it is not a magvis channel.
bool messageTypeOfChannel(std::string_view channel, MessageType* type);
MessageType messageTypeOf(const WireSample& sample);
/// Size of the LCM encoding of a type's message, fingerprint included [bytes].
std::size_t payloadSize(MessageType type);

/// LCM's limit on channel names (its UDP framing reserves 64 bytes, NUL included).
constexpr std::size_t kMaxChannelLength = 63;
constexpr std::uint32_t kDatagramMagic = 0x4c433032;  ///< "LC02"

enum class DecodeErrorKind {
  unknown_channel,  ///< not one of the MAGVIS_* channels (or empty)
  truncated,        ///< fewer bytes than the message or the framing needs
  bad_fingerprint,  ///< the fingerprint is not the channel's type's
  bad_size,         ///< more bytes than the message (trailing bytes)
  bad_magic,        ///< a datagram that does not start with "LC02"
  bad_channel,      ///< a datagram whose channel name is not NUL-terminated within 64 bytes
};
constexpr std::size_t kDecodeErrorKindCount = 6;
const char* toString(DecodeErrorKind kind);

struct DecodeError {
  DecodeErrorKind kind = DecodeErrorKind::truncated;
  std::string message;  ///< names the channel, the field or length, the value
};

/// A decoded message: its type, header and sample (t from header.t_ns).
struct Decoded {
  MessageType type = MessageType::imu;
  std::int64_t seq = 0;
  std::int32_t source = 0;
  WireSample sample;
};

class [[nodiscard]] DecodeResult {
 public:
  DecodeResult(Decoded d) : v_(std::move(d)) {}      // NOLINT(implicit)
  DecodeResult(DecodeError e) : v_(std::move(e)) {}  // NOLINT(implicit)
  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  const Decoded& value() const { return std::get<Decoded>(v_); }
  Decoded& value() { return std::get<Decoded>(v_); }
  const DecodeError& error() const { return std::get<DecodeError>(v_); }

 private:
  std::variant<Decoded, DecodeError> v_;
};

/// LCM encoding of `sample` with header {seq, source, sample.t}, fingerprint
/// first; payloadSize(messageTypeOf(sample)) bytes. Unsigned ids (sensor,
/// source of a fix, camera, frame seq, health) travel as the same bit pattern
/// in LCM's signed integers.
std::vector<std::uint8_t> encodePayload(const WireSample& sample, std::int64_t seq, std::int32_t source);

/// Decodes a payload received on `channel` (the channel gives the type).
DecodeResult decodePayload(std::string_view channel, const std::uint8_t* bytes, std::size_t size);

/// One datagram (format above) carrying `sample` on its type's channel.
std::vector<std::uint8_t> encodeDatagram(const WireSample& sample, std::int64_t seq, std::int32_t source,
                                         std::uint32_t datagram_seq);
/// Frames an already encoded payload on `channel` (at most kMaxChannelLength bytes).
std::vector<std::uint8_t> frameDatagram(std::string_view channel, const std::uint8_t* payload, std::size_t size,
                                        std::uint32_t datagram_seq);

/// Reads the magic and the channel, then decodePayload on the rest.
DecodeResult decodeDatagram(const std::uint8_t* bytes, std::size_t size);

}  // namespace magvis::net
