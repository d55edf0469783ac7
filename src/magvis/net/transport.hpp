#pragma once
// Transports for live samples and solutions, opened from a URL:
//
//   udp://127.0.0.1:PORT, udp://[::1]:PORT
//       our own POSIX UDP socket, one datagram per message in LCM's
//       small-message framing (codec.hpp). Loopback only: udp:// is for
//       several processes on one machine; anything else is refused before a
//       socket is opened. Deployments use LCM URLs. The receiver binds the
//       address (port 0: an ephemeral port, see UdpReceiver::port()); the
//       sender sends to it.
//   file://LOG (mode=r, the default) as a receiver
//       an LCM log read by magvis itself (LogReceiver), not by LCM's file
//       provider, which sleeps until each event's timestamp: here the events
//       are paced with a bounded wait (net/pacer.hpp), so one corrupt
//       timestamp cannot stall the reader, and a truncated tail is reported,
//       not taken for the end.
//   any other scheme (memq://, file://log.lcm?mode=w, udpm://...)
//       an LCM provider through lcm::LCM: the receiver subscribes to
//       "MAGVIS_.*", the sender publishes each payload on its type's channel.
//       memq:// is in-process: sender and receiver must be one LcmBus.
//
// Receivers hand raw messages with their receipt time (steady clock; for
// udp:// the kernel's arrival time of the datagram) to a
// callback; decoding and counting malformed input is the caller's, with
// DecodeCounter for the usual case.
#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "magvis/core/result.hpp"
#include "magvis/core/time.hpp"
#include "magvis/net/codec.hpp"
#include "magvis/net/log.hpp"
#include "magvis/net/pacer.hpp"
#include "magvis/net/sequence.hpp"

namespace lcm {
class LCM;
}  // namespace lcm
extern "C" {
struct _lcm_recv_buf_t;
}

namespace magvis::net {

/// One message as received, before decoding. The bytes are valid only during
/// the callback.
struct RawMessage {
  enum class Framing {
    datagram,  ///< a whole datagram (magic, channel, payload): decodeDatagram
    payload,   ///< an LCM payload received on `channel`: decodePayload
  };
  Framing framing = Framing::datagram;
  std::string_view channel;  ///< payload framing only
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
  std::chrono::steady_clock::time_point received;
};
using RawHandler = std::function<void(const RawMessage&)>;

/// Decodes a raw message by its framing.
DecodeResult decode(const RawMessage& raw);

/// Decodes raw messages and keeps the input accounting: decoded, refused by
/// kind (with the last refusal's message), and the sequence tracker.
class DecodeCounter {
 public:
  DecodeResult decode(const RawMessage& raw);
  std::uint64_t decoded() const { return decoded_; }
  std::uint64_t refused(DecodeErrorKind kind) const { return refused_[static_cast<std::size_t>(kind)]; }
  std::uint64_t refusedTotal() const;
  const std::string& lastError() const { return last_error_; }
  const SequenceTracker& sequence() const { return sequence_; }

 private:
  std::uint64_t decoded_ = 0;
  std::array<std::uint64_t, kDecodeErrorKindCount> refused_{};
  std::string last_error_;
  SequenceTracker sequence_;
};

class Receiver {
 public:
  virtual ~Receiver() = default;
  /// Waits up to `timeout` for the first message, then hands it and every
  /// message already queued to `handler`. Returns how many (0 on timeout).
  virtual Result<std::size_t> receive(Time timeout, const RawHandler& handler) = 0;
  /// A finite input (an LCM log) that has handed over everything it holds:
  /// receive() returns 0 at once from then on. Live inputs never end.
  virtual bool ended() const { return false; }
};

/// The sending side: numbers each type's messages 0, 1, 2, ... (header seq)
/// and stamps them with its source id.
class Sender {
 public:
  explicit Sender(std::int32_t source) : source_(source) {}
  virtual ~Sender() = default;

  /// Sends with the type's next sequence number.
  Result<void> send(const WireSample& sample);
  /// Sends with an explicit sequence number (a replay keeping the recorded
  /// numbers); the type's next number becomes seq + 1.
  Result<void> send(const WireSample& sample, std::int64_t seq);

  std::int32_t source() const { return source_; }
  std::int64_t nextSeq(MessageType type) const { return next_seq_[static_cast<std::size_t>(type)]; }

 protected:
  /// Hands one encoded payload to the transport.
  virtual Result<void> publish(const char* channel, const std::vector<std::uint8_t>& payload) = 0;

 private:
  std::int32_t source_;
  std::array<std::int64_t, kMessageTypeCount> next_seq_{};
};

/// Parsed udp:// URL (numeric loopback address and port), or an Error naming it.
struct UdpEndpoint {
  bool ipv6 = false;
  std::array<std::uint8_t, 16> address{};  ///< 4 bytes (IPv4) or 16 (IPv6), network order
  std::uint16_t port = 0;
};
Result<UdpEndpoint> parseUdpUrl(const std::string& url);

class UdpReceiver final : public Receiver {
 public:
  /// Wanted kernel receive buffer: a few seconds of 400 Hz IMU plus the
  /// other streams, so a burst is not dropped while the reader is busy.
  static constexpr int kReceiveBufferBytes = 4 << 20;

  /// `receive_buffer_bytes`: the kernel receive buffer to ask for.
  static Result<std::unique_ptr<UdpReceiver>> open(const std::string& url,
                                                   int receive_buffer_bytes = kReceiveBufferBytes);
  ~UdpReceiver() override;
  UdpReceiver(const UdpReceiver&) = delete;
  UdpReceiver& operator=(const UdpReceiver&) = delete;

  Result<std::size_t> receive(Time timeout, const RawHandler& handler) override;
  /// The bound port (the ephemeral one when the URL asked for port 0).
  std::uint16_t port() const { return port_; }
  /// The URL with the bound port, for a sender to use.
  std::string url() const;
  /// Receive buffer the kernel granted (it caps the request at net.core.rmem_max,
  /// unless running as root) [bytes].
  int receiveBufferBytes() const { return rcvbuf_; }
  /// Datagrams the kernel dropped because the receive buffer was full, since
  /// the socket was opened (SO_RXQ_OVFL; as of the last datagram received).
  std::uint64_t bufferDrops() const { return drops_; }

 private:
  UdpReceiver(int fd, UdpEndpoint endpoint, std::uint16_t port, int rcvbuf)
      : fd_(fd), endpoint_(endpoint), port_(port), rcvbuf_(rcvbuf) {}
  int fd_;
  UdpEndpoint endpoint_;
  std::uint16_t port_;
  int rcvbuf_;
  std::uint64_t drops_ = 0;
  std::vector<std::uint8_t> buffer_ = std::vector<std::uint8_t>(65536);
};

class UdpSender final : public Sender {
 public:
  static Result<std::unique_ptr<UdpSender>> open(const std::string& url, std::int32_t source);
  ~UdpSender() override;
  UdpSender(const UdpSender&) = delete;
  UdpSender& operator=(const UdpSender&) = delete;

 protected:
  Result<void> publish(const char* channel, const std::vector<std::uint8_t>& payload) override;

 private:
  UdpSender(int fd, UdpEndpoint endpoint, std::string url, std::int32_t source)
      : Sender(source), fd_(fd), endpoint_(endpoint), url_(std::move(url)) {}
  int fd_;
  UdpEndpoint endpoint_;
  std::string url_;
  std::uint32_t datagram_seq_ = 0;
};

/// An lcm::LCM instance that is both a receiver and a sender, so that
/// memq:// (whose queue lives in the instance) works within one process.
class LcmBus final : public Receiver, public Sender {
 public:
  static Result<std::unique_ptr<LcmBus>> open(const std::string& url, std::int32_t source = 0);
  ~LcmBus() override;
  LcmBus(const LcmBus&) = delete;
  LcmBus& operator=(const LcmBus&) = delete;

  Result<std::size_t> receive(Time timeout, const RawHandler& handler) override;
  const std::string& url() const { return url_; }

 protected:
  Result<void> publish(const char* channel, const std::vector<std::uint8_t>& payload) override;

 private:
  LcmBus(std::unique_ptr<lcm::LCM> lcm, std::string url, std::int32_t source);
  static void dispatch(const _lcm_recv_buf_t* rbuf, const char* channel, void* self);
  void onMessage(const _lcm_recv_buf_t* rbuf, const char* channel);
  std::unique_ptr<lcm::LCM> lcm_;
  std::string url_;
  const RawHandler* handler_ = nullptr;  ///< set during receive()
  std::size_t handled_ = 0;
};

/// An LCM log (lcm-logger's format) as a receiver: file://PATH[?OPTIONS],
/// options separated by '&':
///   mode=r        the only mode for reading (the default)
///   speed=S       1 real time (the default), 2 twice as fast, 0 as fast as possible
///   max_step=S    the longest step between two events' timestamps that is
///                 waited for [s] (default Pacer::kDefaultMaxStepS); a longer one,
///                 either way, is served at once and counted (pacer().jumps())
/// Messages come with the payload framing on their event's channel. At the
/// end of the file ended() is true; if the file ends inside an event, or an
/// event cannot be read, tailError() says where (the events before it were
/// served). Errors of open() name the URL and the option.
class LogReceiver final : public Receiver {
 public:
  /// The most events one receive() hands over, so that a caller polling a
  /// stop flag between calls is heard at speed 0 too.
  static constexpr std::size_t kMaxBatch = 4096;

  static Result<std::unique_ptr<LogReceiver>> open(const std::string& url);

  Result<std::size_t> receive(Time timeout, const RawHandler& handler) override;
  bool ended() const override { return ended_; }

  const std::string& url() const { return url_; }
  const Pacer& pacer() const { return pacer_; }
  /// Events handed over so far.
  std::int64_t eventsServed() const { return served_; }
  /// Bytes skipped between events looking for the sync word (corruption).
  std::uint64_t bytesSkipped() const { return reader_.bytesSkipped(); }
  /// Why the log ended before the end of the file (empty: it did not).
  const std::string& tailError() const { return tail_error_; }

 private:
  LogReceiver(std::string url, LogReader reader, Pacer pacer)
      : url_(std::move(url)), reader_(std::move(reader)), pacer_(pacer) {}
  void loadNext();  ///< the next event and when it is due, or ended_
  std::string url_;
  LogReader reader_;
  Pacer pacer_;
  std::optional<LogEvent> next_;
  std::chrono::steady_clock::time_point next_due_{};
  bool ended_ = false;
  std::string tail_error_;
  std::int64_t served_ = 0;
};

/// udp:// → UdpReceiver, file:// (mode r) → LogReceiver, anything else → LcmBus.
Result<std::unique_ptr<Receiver>> openReceiver(const std::string& url);
/// udp:// → UdpSender, anything else → LcmBus (for memq:// use one LcmBus instead).
Result<std::unique_ptr<Sender>> openSender(const std::string& url, std::int32_t source);

}  // namespace magvis::net
