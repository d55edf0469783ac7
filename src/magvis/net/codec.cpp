#include "magvis/net/codec.hpp"

#include <cstdio>
#include <cstring>
#include <tuple>

#include "magvis_lcm/baro_t.hpp"
#include "magvis_lcm/camera_frame_t.hpp"
#include "magvis_lcm/imu_t.hpp"
#include "magvis_lcm/position_fix_t.hpp"
#include "magvis_lcm/scalar_mag_t.hpp"
#include "magvis_lcm/solution_t.hpp"
#include "magvis_lcm/vector_mag_t.hpp"

namespace magvis::net {
namespace {

// LCM has only signed integers: unsigned ids travel as their bit pattern.
std::int32_t toWire(std::uint32_t u) {
  std::int32_t s;
  std::memcpy(&s, &u, sizeof s);
  return s;
}
std::uint32_t fromWire(std::int32_t s) {
  std::uint32_t u;
  std::memcpy(&u, &s, sizeof u);
  return u;
}
std::int64_t toWire64(std::uint64_t u) {
  std::int64_t s;
  std::memcpy(&s, &u, sizeof s);
  return s;
}
std::uint64_t fromWire64(std::int64_t s) {
  std::uint64_t u;
  std::memcpy(&u, &s, sizeof u);
  return u;
}

void copy3(const Vec3& v, double* out) {
  for (int i = 0; i < 3; ++i) out[i] = v[i];
}
Vec3 read3(const double* in) { return Vec3(in[0], in[1], in[2]); }

magvis_lcm::header_t makeHeader(Time t, std::int64_t seq, std::int32_t source) {
  magvis_lcm::header_t h{};
  h.seq = seq;
  h.source = source;
  h.t_ns = t.nanoseconds();
  return h;
}

// Sample type <-> LCM message type, one specialisation per WireSample alternative.
template <class S>
struct Wire;

template <>
struct Wire<ImuSample> {
  using Msg = magvis_lcm::imu_t;
  static Msg to(const ImuSample& s) {
    Msg m{};
    m.dt_ns = s.dt.nanoseconds();
    copy3(s.dtheta_b, m.dtheta_b);
    copy3(s.dv_b, m.dv_b);
    return m;
  }
  static ImuSample from(const Msg& m) {
    ImuSample s;
    s.dt = Time::fromNanoseconds(m.dt_ns);
    s.dtheta_b = read3(m.dtheta_b);
    s.dv_b = read3(m.dv_b);
    return s;
  }
};

template <>
struct Wire<ScalarMagSample> {
  using Msg = magvis_lcm::scalar_mag_t;
  static Msg to(const ScalarMagSample& s) {
    Msg m{};
    m.value_nT = s.value_nT;
    m.sensor = toWire(s.sensor);
    return m;
  }
  static ScalarMagSample from(const Msg& m) {
    ScalarMagSample s;
    s.value_nT = m.value_nT;
    s.sensor = fromWire(m.sensor);
    return s;
  }
};

template <>
struct Wire<VectorMagSample> {
  using Msg = magvis_lcm::vector_mag_t;
  static Msg to(const VectorMagSample& s) {
    Msg m{};
    copy3(s.B_b_nT, m.B_b_nT);
    m.sensor = toWire(s.sensor);
    return m;
  }
  static VectorMagSample from(const Msg& m) {
    VectorMagSample s;
    s.B_b_nT = read3(m.B_b_nT);
    s.sensor = fromWire(m.sensor);
    return s;
  }
};

template <>
struct Wire<BaroSample> {
  using Msg = magvis_lcm::baro_t;
  static Msg to(const BaroSample& s) {
    Msg m{};
    m.alt_m = s.alt_m;
    return m;
  }
  static BaroSample from(const Msg& m) {
    BaroSample s;
    s.alt_m = m.alt_m;
    return s;
  }
};

template <>
struct Wire<PositionFix> {
  using Msg = magvis_lcm::position_fix_t;
  static Msg to(const PositionFix& s) {
    Msg m{};
    m.available_ns = s.available.nanoseconds();
    m.lat_rad = s.lat_rad;
    m.lon_rad = s.lon_rad;
    m.h_m = s.h_m;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) m.cov_ned_m2[3 * r + c] = s.cov_ned_m2(r, c);
    m.has_height = s.has_height ? 1 : 0;
    m.fix_source = toWire(s.source);
    m.processing_s = s.processing_s;
    return m;
  }
  static PositionFix from(const Msg& m) {
    PositionFix s;
    s.available = Time::fromNanoseconds(m.available_ns);
    s.lat_rad = m.lat_rad;
    s.lon_rad = m.lon_rad;
    s.h_m = m.h_m;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) s.cov_ned_m2(r, c) = m.cov_ned_m2[3 * r + c];
    // LCM booleans are one byte; any non-zero byte reads as true, as LCM's own decoders do.
    s.has_height = m.has_height != 0;
    s.source = fromWire(m.fix_source);
    s.processing_s = m.processing_s;
    return s;
  }
};

template <>
struct Wire<CameraFrameInfo> {
  using Msg = magvis_lcm::camera_frame_t;
  static Msg to(const CameraFrameInfo& s) {
    Msg m{};
    m.frame_seq = toWire64(s.seq);
    m.camera = toWire(s.camera);
    m.width = s.width;
    m.height = s.height;
    m.exposure_s = s.exposure_s;
    return m;
  }
  static CameraFrameInfo from(const Msg& m) {
    CameraFrameInfo s;
    s.seq = fromWire64(m.frame_seq);
    s.camera = fromWire(m.camera);
    s.width = m.width;
    s.height = m.height;
    s.exposure_s = m.exposure_s;
    return s;
  }
};

template <>
struct Wire<Solution> {
  using Msg = magvis_lcm::solution_t;
  static Msg to(const Solution& s) {
    Msg m{};
    m.lat_rad = s.state.lla.lat_rad;
    m.lon_rad = s.state.lla.lon_rad;
    m.h_m = s.state.lla.h_m;
    copy3(s.state.v_eb_n, m.v_eb_n);
    m.q_n_b[0] = s.state.q_n_b.w();
    m.q_n_b[1] = s.state.q_n_b.x();
    m.q_n_b[2] = s.state.q_n_b.y();
    m.q_n_b[3] = s.state.q_n_b.z();
    for (int i = 0; i < kFilterStates; ++i) m.sigma[i] = s.sigma[i];
    m.health = toWire(s.health);
    m.mag_bias_nT = s.mag_bias_nT;
    int k = 0;
    for (int i = 0; i < kNavErrorStates; ++i)
      for (int j = i; j < kNavErrorStates; ++j) m.cov_nav[k++] = s.cov_nav(i, j);
    return m;
  }
  static Solution from(const Msg& m) {
    Solution s;
    s.state.lla.lat_rad = m.lat_rad;
    s.state.lla.lon_rad = m.lon_rad;
    s.state.lla.h_m = m.h_m;
    s.state.v_eb_n = read3(m.v_eb_n);
    // Coefficients as sent, not normalised: the wire does not judge values.
    s.state.q_n_b = Quat(m.q_n_b[0], m.q_n_b[1], m.q_n_b[2], m.q_n_b[3]);
    for (int i = 0; i < kFilterStates; ++i) s.sigma[i] = m.sigma[i];
    s.health = fromWire(m.health);
    s.mag_bias_nT = m.mag_bias_nT;
    int k = 0;
    for (int i = 0; i < kNavErrorStates; ++i)
      for (int j = i; j < kNavErrorStates; ++j) s.cov_nav(i, j) = s.cov_nav(j, i) = m.cov_nav[k++];
    return s;
  }
};

static_assert(sizeof(magvis_lcm::solution_t::sigma) / sizeof(double) == kFilterStates,
              "solution_t.lcm and Solution disagree on the number of error states");
static_assert(sizeof(magvis_lcm::solution_t::cov_nav) / sizeof(double) == kNavErrorStates * (kNavErrorStates + 1) / 2,
              "solution_t.lcm's cov_nav is the upper triangle of Solution::cov_nav");

template <class S>
std::size_t encodedSize() {
  // Fixed-size messages: any instance has the type's size. Computed once.
  static const std::size_t size = [] {
    typename Wire<S>::Msg m{};
    return static_cast<std::size_t>(m.getEncodedSize());
  }();
  return size;
}

template <class S>
std::vector<std::uint8_t> encodeAs(const S& s, std::int64_t seq, std::int32_t source) {
  typename Wire<S>::Msg m = Wire<S>::to(s);
  m.header = makeHeader(s.t, seq, source);
  std::vector<std::uint8_t> out(encodedSize<S>());
  // Cannot fail: the buffer has exactly the encoded size.
  m.encode(out.data(), 0, static_cast<int>(out.size()));
  return out;
}

std::uint64_t readBigEndian64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | p[i];
  return v;
}
std::uint32_t readBigEndian32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | std::uint32_t{p[3]};
}
void writeBigEndian32(std::uint32_t v, std::uint8_t* p) {
  p[0] = static_cast<std::uint8_t>(v >> 24);
  p[1] = static_cast<std::uint8_t>(v >> 16);
  p[2] = static_cast<std::uint8_t>(v >> 8);
  p[3] = static_cast<std::uint8_t>(v);
}

DecodeError fail(DecodeErrorKind kind, std::string message) { return DecodeError{kind, std::move(message)}; }

template <class S>
DecodeResult decodeAs(MessageType type, std::string_view channel, const std::uint8_t* bytes, std::size_t size) {
  using Msg = typename Wire<S>::Msg;
  const std::size_t expected = encodedSize<S>();
  // Built only for a refusal: the accepted path allocates nothing but the sample.
  auto where = [&] { return std::string(channel) + " (" + Msg::getTypeName() + ")"; };
  // Lengths are checked here, before LCM's generated decoder (whose own
  // checks take int lengths), so it only ever sees a buffer of exactly the
  // message's size.
  if (size < 8)
    return fail(DecodeErrorKind::truncated, where() + ": " + std::to_string(size) +
                                                " bytes, too short for the 8-byte fingerprint (message is " +
                                                std::to_string(expected) + " bytes)");
  const std::uint64_t fingerprint = readBigEndian64(bytes);
  const auto want = static_cast<std::uint64_t>(Msg::getHash());
  if (fingerprint != want) {
    char buf[96];
    std::snprintf(buf, sizeof buf, ": fingerprint 0x%016llx, expected 0x%016llx",
                  static_cast<unsigned long long>(fingerprint), static_cast<unsigned long long>(want));
    return fail(DecodeErrorKind::bad_fingerprint, where() + buf);
  }
  if (size < expected)
    return fail(DecodeErrorKind::truncated,
                where() + ": " + std::to_string(size) + " bytes, message is " + std::to_string(expected));
  if (size > expected)
    return fail(DecodeErrorKind::bad_size, where() + ": " + std::to_string(size) + " bytes, message is " +
                                               std::to_string(expected) + " (" + std::to_string(size - expected) +
                                               " trailing bytes)");
  Msg m{};
  if (m._decodeNoHash(bytes, 8, static_cast<int>(expected - 8)) != static_cast<int>(expected - 8))
    return fail(DecodeErrorKind::truncated, where() + ": the LCM decoder stopped before the end of the message");
  S s = Wire<S>::from(m);
  s.t = Time::fromNanoseconds(m.header.t_ns);
  if constexpr (std::is_same_v<S, Solution>) s.state.t = s.t;
  return Decoded{type, m.header.seq, m.header.source, WireSample(std::move(s))};
}

constexpr const char* kChannels[kMessageTypeCount] = {"MAGVIS_IMU",     "MAGVIS_SCALAR_MAG",   "MAGVIS_VECTOR_MAG",
                                                      "MAGVIS_BARO",    "MAGVIS_POSITION_FIX", "MAGVIS_CAMERA_FRAME",
                                                      "MAGVIS_SOLUTION"};

}  // namespace

const char* toString(MessageType type) {
  switch (type) {
    case MessageType::imu: return "imu";
    case MessageType::scalar_mag: return "scalar_mag";
    case MessageType::vector_mag: return "vector_mag";
    case MessageType::baro: return "baro";
    case MessageType::position_fix: return "position_fix";
    case MessageType::camera_frame: return "camera_frame";
    case MessageType::solution: return "solution";
  }
  return "?";
}

const char* channelName(MessageType type) {
  const auto i = static_cast<std::size_t>(type);
  return i < kMessageTypeCount ? kChannels[i] : "?";
}

bool messageTypeOfChannel(std::string_view channel, MessageType* type) {
  for (std::size_t i = 0; i < kMessageTypeCount; ++i) {
    if (channel == kChannels[i]) {
      *type = static_cast<MessageType>(i);
      return true;
    }
  }
  return false;
}

MessageType messageTypeOf(const WireSample& sample) { return static_cast<MessageType>(sample.index()); }

std::size_t payloadSize(MessageType type) {
  switch (type) {
    case MessageType::imu: return encodedSize<ImuSample>();
    case MessageType::scalar_mag: return encodedSize<ScalarMagSample>();
    case MessageType::vector_mag: return encodedSize<VectorMagSample>();
    case MessageType::baro: return encodedSize<BaroSample>();
    case MessageType::position_fix: return encodedSize<PositionFix>();
    case MessageType::camera_frame: return encodedSize<CameraFrameInfo>();
    case MessageType::solution: return encodedSize<Solution>();
  }
  return 0;
}

const char* toString(DecodeErrorKind kind) {
  switch (kind) {
    case DecodeErrorKind::unknown_channel: return "unknown_channel";
    case DecodeErrorKind::truncated: return "truncated";
    case DecodeErrorKind::bad_fingerprint: return "bad_fingerprint";
    case DecodeErrorKind::bad_size: return "bad_size";
    case DecodeErrorKind::bad_magic: return "bad_magic";
    case DecodeErrorKind::bad_channel: return "bad_channel";
  }
  return "?";
}

std::vector<std::uint8_t> encodePayload(const WireSample& sample, std::int64_t seq, std::int32_t source) {
  return std::visit([&](const auto& s) { return encodeAs(s, seq, source); }, sample);
}

DecodeResult decodePayload(std::string_view channel, const std::uint8_t* bytes, std::size_t size) {
  MessageType type{};
  if (!messageTypeOfChannel(channel, &type)) {
    // The channel may hold anything: show at most its first 63 bytes, escaped.
    std::string shown;
    for (std::size_t i = 0; i < channel.size() && i < kMaxChannelLength; ++i) {
      const auto c = static_cast<unsigned char>(channel[i]);
      if (c >= 0x20 && c < 0x7f) {
        shown += static_cast<char>(c);
      } else {
        char esc[8];
        std::snprintf(esc, sizeof esc, "\\x%02x", c);
        shown += esc;
      }
    }
    return fail(DecodeErrorKind::unknown_channel, "channel '" + shown + "' is not a magvis channel");
  }
  if (bytes == nullptr) size = 0;
  switch (type) {
    case MessageType::imu: return decodeAs<ImuSample>(type, channel, bytes, size);
    case MessageType::scalar_mag: return decodeAs<ScalarMagSample>(type, channel, bytes, size);
    case MessageType::vector_mag: return decodeAs<VectorMagSample>(type, channel, bytes, size);
    case MessageType::baro: return decodeAs<BaroSample>(type, channel, bytes, size);
    case MessageType::position_fix: return decodeAs<PositionFix>(type, channel, bytes, size);
    case MessageType::camera_frame: return decodeAs<CameraFrameInfo>(type, channel, bytes, size);
    case MessageType::solution: return decodeAs<Solution>(type, channel, bytes, size);
  }
  return fail(DecodeErrorKind::unknown_channel, "channel '" + std::string(channel) + "' has no decoder");
}

std::vector<std::uint8_t> frameDatagram(std::string_view channel, const std::uint8_t* payload, std::size_t size,
                                        std::uint32_t datagram_seq) {
  if (channel.size() > kMaxChannelLength) channel = channel.substr(0, kMaxChannelLength);
  std::vector<std::uint8_t> out(8 + channel.size() + 1 + size);
  writeBigEndian32(kDatagramMagic, out.data());
  writeBigEndian32(datagram_seq, out.data() + 4);
  std::memcpy(out.data() + 8, channel.data(), channel.size());
  out[8 + channel.size()] = 0;
  if (size > 0) std::memcpy(out.data() + 9 + channel.size(), payload, size);
  return out;
}

std::vector<std::uint8_t> encodeDatagram(const WireSample& sample, std::int64_t seq, std::int32_t source,
                                         std::uint32_t datagram_seq) {
  const std::vector<std::uint8_t> payload = encodePayload(sample, seq, source);
  return frameDatagram(channelName(messageTypeOf(sample)), payload.data(), payload.size(), datagram_seq);
}

DecodeResult decodeDatagram(const std::uint8_t* bytes, std::size_t size) {
  if (bytes == nullptr) size = 0;
  if (size < 8)
    return fail(DecodeErrorKind::truncated,
                "datagram of " + std::to_string(size) + " bytes, too short for the 8-byte magic and sequence number");
  const std::uint32_t magic = readBigEndian32(bytes);
  if (magic != kDatagramMagic) {
    char buf[80];
    std::snprintf(buf, sizeof buf, "datagram magic 0x%08x, expected 0x%08x (\"LC02\")", magic, kDatagramMagic);
    return fail(DecodeErrorKind::bad_magic, buf);
  }
  const std::size_t rest = size - 8;
  const std::size_t search = rest < kMaxChannelLength + 1 ? rest : kMaxChannelLength + 1;
  const void* nul = std::memchr(bytes + 8, 0, search);
  if (nul == nullptr) {
    if (rest <= kMaxChannelLength)
      return fail(DecodeErrorKind::truncated,
                  "datagram of " + std::to_string(size) + " bytes ends inside the channel name (no NUL)");
    return fail(DecodeErrorKind::bad_channel,
                "datagram channel name has no NUL within " + std::to_string(kMaxChannelLength + 1) + " bytes");
  }
  const auto n = static_cast<std::size_t>(static_cast<const std::uint8_t*>(nul) - (bytes + 8));
  const std::string_view channel(reinterpret_cast<const char*>(bytes + 8), n);
  return decodePayload(channel, bytes + 9 + n, size - 9 - n);
}

}  // namespace magvis::net
