#include "magvis/net/transport.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <cstring>
#include <map>
#include <thread>

#include <lcm/lcm-cpp.hpp>

namespace magvis::net {

// ---------------------------------------------------------------- decoding

DecodeResult decode(const RawMessage& raw) {
  return raw.framing == RawMessage::Framing::datagram ? decodeDatagram(raw.data, raw.size)
                                                      : decodePayload(raw.channel, raw.data, raw.size);
}

DecodeResult DecodeCounter::decode(const RawMessage& raw) {
  DecodeResult r = net::decode(raw);
  if (r.ok()) {
    ++decoded_;
    sequence_.observe(r.value());
  } else {
    ++refused_[static_cast<std::size_t>(r.error().kind)];
    last_error_ = r.error().message;
  }
  return r;
}

std::uint64_t DecodeCounter::refusedTotal() const {
  std::uint64_t n = 0;
  for (const std::uint64_t c : refused_) n += c;
  return n;
}

// ---------------------------------------------------------------- sender

Result<void> Sender::send(const WireSample& sample) { return send(sample, next_seq_[sample.index()]); }

Result<void> Sender::send(const WireSample& sample, std::int64_t seq) {
  const MessageType type = messageTypeOf(sample);
  next_seq_[static_cast<std::size_t>(type)] = seq + 1;
  return publish(channelName(type), encodePayload(sample, seq, source_));
}

// ---------------------------------------------------------------- udp://

namespace {

std::string errnoText(int e) { return std::strerror(e); }

// The sockaddr of an endpoint (IPv4 or IPv6) and its length.
struct SockAddr {
  sockaddr_storage storage{};
  socklen_t length = 0;
};

SockAddr toSockAddr(const UdpEndpoint& ep) {
  SockAddr a;
  if (ep.ipv6) {
    sockaddr_in6 s{};
    s.sin6_family = AF_INET6;
    s.sin6_port = htons(ep.port);
    std::memcpy(&s.sin6_addr, ep.address.data(), 16);
    std::memcpy(&a.storage, &s, sizeof s);
    a.length = sizeof s;
  } else {
    sockaddr_in s{};
    s.sin_family = AF_INET;
    s.sin_port = htons(ep.port);
    std::memcpy(&s.sin_addr, ep.address.data(), 4);
    std::memcpy(&a.storage, &s, sizeof s);
    a.length = sizeof s;
  }
  return a;
}

std::string endpointUrl(const UdpEndpoint& ep, std::uint16_t port) {
  char text[INET6_ADDRSTRLEN] = {};
  inet_ntop(ep.ipv6 ? AF_INET6 : AF_INET, ep.address.data(), text, sizeof text);
  return ep.ipv6 ? "udp://[" + std::string(text) + "]:" + std::to_string(port)
                 : "udp://" + std::string(text) + ":" + std::to_string(port);
}

}  // namespace

Result<UdpEndpoint> parseUdpUrl(const std::string& url) {
  const std::string scheme = "udp://";
  if (url.compare(0, scheme.size(), scheme) != 0) return Error{"'" + url + "': not a udp:// URL"};
  const std::string rest = url.substr(scheme.size());
  std::string host;
  std::string port_text;
  if (!rest.empty() && rest[0] == '[') {
    const std::size_t close = rest.find(']');
    if (close == std::string::npos || close + 1 >= rest.size() || rest[close + 1] != ':')
      return Error{"'" + url + "': expected udp://[IPv6]:PORT"};
    host = rest.substr(1, close - 1);
    port_text = rest.substr(close + 2);
  } else {
    const std::size_t colon = rest.rfind(':');
    if (colon == std::string::npos) return Error{"'" + url + "': no port (udp://127.0.0.1:PORT)"};
    host = rest.substr(0, colon);
    port_text = rest.substr(colon + 1);
  }
  if (port_text.empty() || port_text.size() > 5 || port_text.find_first_not_of("0123456789") != std::string::npos ||
      std::stoul(port_text) > 65535)
    return Error{"'" + url + "': port '" + port_text + "' is not a number 0..65535"};

  UdpEndpoint ep;
  ep.port = static_cast<std::uint16_t>(std::stoul(port_text));
  in_addr a4{};
  in6_addr a6{};
  if (inet_pton(AF_INET, host.c_str(), &a4) == 1) {
    std::memcpy(ep.address.data(), &a4, 4);
    // 127.0.0.0/8 is the IPv4 loopback network.
    if (ep.address[0] != 127)
      return Error{"'" + url + "': address " + host +
                   " is not loopback; udp:// is for processes on this machine (127.0.0.1 or [::1]), "
                   "use an LCM URL (udpm://...) for a network"};
  } else if (inet_pton(AF_INET6, host.c_str(), &a6) == 1) {
    ep.ipv6 = true;
    std::memcpy(ep.address.data(), &a6, 16);
    if (!IN6_IS_ADDR_LOOPBACK(&a6))
      return Error{"'" + url + "': address " + host +
                   " is not loopback; udp:// is for processes on this machine (127.0.0.1 or [::1]), "
                   "use an LCM URL (udpm://...) for a network"};
  } else {
    return Error{"'" + url + "': host '" + host +
                 "' is not a numeric address (udp:// takes 127.0.0.1 or [::1], no names)"};
  }
  return ep;
}

Result<std::unique_ptr<UdpReceiver>> UdpReceiver::open(const std::string& url, int receive_buffer_bytes) {
  Result<UdpEndpoint> ep = parseUdpUrl(url);
  if (!ep) return ep.error();
  const int fd = ::socket(ep->ipv6 ? AF_INET6 : AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return Error{"'" + url + "': socket: " + errnoText(errno)};
  // Ask for the large buffer; as root SO_RCVBUFFORCE may exceed rmem_max.
  // Either may be refused: the granted size is reported, not required.
  int want = receive_buffer_bytes;
  if (::setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &want, sizeof want) != 0)
    ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &want, sizeof want);
  // The kernel's arrival time of each datagram (RawMessage::received), so
  // that time spent queued in the socket counts in a receiver's latency.
  const int on = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);
  // And the count of datagrams dropped on a full buffer, with each datagram.
  ::setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on);
  int granted = 0;
  socklen_t glen = sizeof granted;
  ::getsockopt(fd, SOL_SOCKET, SO_RCVBUF, &granted, &glen);

  const SockAddr sa = toSockAddr(*ep);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&sa.storage), sa.length) != 0) {
    const int e = errno;
    ::close(fd);
    return Error{"'" + url + "': bind: " + errnoText(e)};
  }
  sockaddr_storage bound{};
  socklen_t blen = sizeof bound;
  if (::getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &blen) != 0) {
    const int e = errno;
    ::close(fd);
    return Error{"'" + url + "': getsockname: " + errnoText(e)};
  }
  const std::uint16_t port = ep->ipv6 ? ntohs(reinterpret_cast<const sockaddr_in6*>(&bound)->sin6_port)
                                      : ntohs(reinterpret_cast<const sockaddr_in*>(&bound)->sin_port);
  return std::unique_ptr<UdpReceiver>(new UdpReceiver(fd, *ep, port, granted));
}

UdpReceiver::~UdpReceiver() { ::close(fd_); }

std::string UdpReceiver::url() const { return endpointUrl(endpoint_, port_); }

Result<std::size_t> UdpReceiver::receive(Time timeout, const RawHandler& handler) {
  pollfd p{fd_, POLLIN, 0};
  const std::int64_t ms = timeout.nanoseconds() <= 0 ? 0 : (timeout.nanoseconds() + 999'999) / 1'000'000;
  const int pr = ::poll(&p, 1, ms > 1'000'000'000 ? 1'000'000'000 : static_cast<int>(ms));
  if (pr < 0) {
    if (errno == EINTR) return std::size_t{0};
    return Error{url() + ": poll: " + errnoText(errno)};
  }
  if (pr == 0) return std::size_t{0};
  std::size_t n = 0;
  for (;;) {
    iovec iov{buffer_.data(), buffer_.size()};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(std::uint32_t))];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t got = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (got < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) break;
      // e.g. ECONNREFUSED left by an ICMP error: not fatal for a receiver.
      if (errno == ECONNREFUSED) continue;
      return Error{url() + ": recv: " + errnoText(errno)};
    }
    RawMessage raw;
    raw.framing = RawMessage::Framing::datagram;
    raw.data = buffer_.data();
    raw.size = static_cast<std::size_t>(got);
    raw.received = std::chrono::steady_clock::now();
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c))
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
        // Arrival on the realtime clock, carried over to the steady clock.
        timespec arrival{}, now{};
        std::memcpy(&arrival, CMSG_DATA(c), sizeof arrival);
        ::clock_gettime(CLOCK_REALTIME, &now);
        const std::int64_t waited_ns = (now.tv_sec - arrival.tv_sec) * 1'000'000'000LL +
                                       (now.tv_nsec - arrival.tv_nsec);
        if (waited_ns > 0) raw.received -= std::chrono::nanoseconds(waited_ns);
      } else if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SO_RXQ_OVFL) {
        std::uint32_t dropped = 0;
        std::memcpy(&dropped, CMSG_DATA(c), sizeof dropped);
        drops_ = dropped;
      }
    handler(raw);
    ++n;
  }
  return n;
}

Result<std::unique_ptr<UdpSender>> UdpSender::open(const std::string& url, std::int32_t source) {
  Result<UdpEndpoint> ep = parseUdpUrl(url);
  if (!ep) return ep.error();
  if (ep->port == 0) return Error{"'" + url + "': a sender needs the receiver's port, not 0"};
  const int fd = ::socket(ep->ipv6 ? AF_INET6 : AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return Error{"'" + url + "': socket: " + errnoText(errno)};
  return std::unique_ptr<UdpSender>(new UdpSender(fd, *ep, url, source));
}

UdpSender::~UdpSender() { ::close(fd_); }

Result<void> UdpSender::publish(const char* channel, const std::vector<std::uint8_t>& payload) {
  const std::vector<std::uint8_t> d = frameDatagram(channel, payload.data(), payload.size(), datagram_seq_++);
  // Unconnected sendto: a receiver that is not up yet costs the datagram, not
  // an ECONNREFUSED on a later send.
  const SockAddr sa = toSockAddr(endpoint_);
  for (;;) {
    const ssize_t sent = ::sendto(fd_, d.data(), d.size(), 0, reinterpret_cast<const sockaddr*>(&sa.storage),
                                  sa.length);
    if (sent == static_cast<ssize_t>(d.size())) return {};
    if (sent < 0 && errno == EINTR) continue;
    return Error{url_ + ": sendto of " + std::to_string(d.size()) + " bytes on " + channel + ": " +
                 (sent < 0 ? errnoText(errno) : "short write")};
  }
}

// ---------------------------------------------------------------- LCM

LcmBus::LcmBus(std::unique_ptr<lcm::LCM> lcm, std::string url, std::int32_t source)
    : Sender(source), lcm_(std::move(lcm)), url_(std::move(url)) {
  // One regex subscription: MAGVIS_* channels that are not ours still reach
  // the decoder and are counted as unknown_channel.
  lcm_subscribe(lcm_->getUnderlyingLCM(), "MAGVIS_.*", &LcmBus::dispatch, this);
}

// Through LCM's C API: with LCM 1.3.1, lcm-cpp's subscription wrapper trips
// UBSan's vptr check when the file:// provider dispatches; the C callback has
// no C++ wrapper object in between.
void LcmBus::dispatch(const lcm_recv_buf_t* rbuf, const char* channel, void* self) {
  static_cast<LcmBus*>(self)->onMessage(rbuf, channel);
}

LcmBus::~LcmBus() = default;

Result<std::unique_ptr<LcmBus>> LcmBus::open(const std::string& url, std::int32_t source) {
  if (url.compare(0, 6, "udp://") == 0)
    return Error{"'" + url + "': udp:// is magvis's own unicast transport, not an LCM provider"};
  auto lcm = std::make_unique<lcm::LCM>(url);
  if (!lcm->good()) return Error{"'" + url + "': LCM could not open this provider URL"};
  return std::unique_ptr<LcmBus>(new LcmBus(std::move(lcm), url, source));
}

void LcmBus::onMessage(const lcm_recv_buf_t* rbuf, const char* channel) {
  ++handled_;
  if (handler_ == nullptr) return;
  RawMessage raw;
  raw.framing = RawMessage::Framing::payload;
  raw.channel = channel;
  raw.data = static_cast<const std::uint8_t*>(rbuf->data);
  raw.size = rbuf->data_size;
  raw.received = std::chrono::steady_clock::now();
  (*handler_)(raw);
}

Result<std::size_t> LcmBus::receive(Time timeout, const RawHandler& handler) {
  handler_ = &handler;
  handled_ = 0;
  const std::int64_t ms = timeout.nanoseconds() <= 0 ? 0 : (timeout.nanoseconds() + 999'999) / 1'000'000;
  int r = lcm_->handleTimeout(ms > 1'000'000'000 ? 1'000'000'000 : static_cast<int>(ms));
  // Then whatever is already queued, without waiting.
  while (r > 0) r = lcm_->handleTimeout(0);
  handler_ = nullptr;
  if (r < 0) return Error{url_ + ": LCM handle failed"};
  return handled_;
}

Result<void> LcmBus::publish(const char* channel, const std::vector<std::uint8_t>& payload) {
  if (lcm_->publish(channel, payload.data(), static_cast<unsigned int>(payload.size())) != 0)
    return Error{url_ + ": LCM publish of " + std::to_string(payload.size()) + " bytes on " + channel + " failed"};
  return {};
}

// ---------------------------------------------------------------- file:// (reading)

namespace {

// file://PATH?k=v&k=v, as LCM splits it: the path up to the first '?'.
struct LogUrl {
  std::string path;
  std::map<std::string, std::string> options;
};

Result<LogUrl> parseLogUrl(const std::string& url) {
  const std::string scheme = "file://";
  if (url.compare(0, scheme.size(), scheme) != 0) return Error{"'" + url + "': not a file:// URL"};
  LogUrl u;
  const std::size_t q = url.find('?', scheme.size());
  u.path = url.substr(scheme.size(), q == std::string::npos ? std::string::npos : q - scheme.size());
  if (u.path.empty()) return Error{"'" + url + "': no file name (file://PATH?speed=S)"};
  if (q == std::string::npos) return u;
  const std::string query = url.substr(q + 1);
  std::size_t at = 0;
  while (at <= query.size()) {
    const std::size_t amp = std::min(query.find('&', at), query.size());
    const std::string item = query.substr(at, amp - at);
    at = amp + 1;
    if (item.empty()) continue;
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos || eq == 0) return Error{"'" + url + "': option '" + item + "' is not KEY=VALUE"};
    u.options[item.substr(0, eq)] = item.substr(eq + 1);
  }
  return u;
}

// A finite number from an option's text, or an Error naming it.
Result<double> optionNumber(const std::string& url, const std::string& key, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v))
    return Error{"'" + url + "': " + key + "=" + text + " is not a finite number"};
  return v;
}

bool readsLog(const std::string& url) {
  if (url.compare(0, 7, "file://") != 0) return false;
  auto u = parseLogUrl(url);
  if (!u) return true;  // LogReceiver::open reports it
  const auto m = u->options.find("mode");
  return m == u->options.end() || m->second == "r";
}

}  // namespace

Result<std::unique_ptr<LogReceiver>> LogReceiver::open(const std::string& url) {
  auto u = parseLogUrl(url);
  if (!u) return u.error();
  double speed = 1.0, max_step_s = Pacer::kDefaultMaxStepS;
  for (const auto& [key, value] : u->options) {
    if (key == "mode") {
      if (value != "r") return Error{"'" + url + "': mode=" + value + ": a log is received in mode r"};
    } else if (key == "speed") {
      auto v = optionNumber(url, key, value);
      if (!v) return v.error();
      speed = *v;
    } else if (key == "max_step") {
      auto v = optionNumber(url, key, value);
      if (!v) return v.error();
      if (!(*v > 0.0 && *v <= 86400.0))
        return Error{"'" + url + "': max_step=" + value + ": expected a step in (0, 86400] s"};
      max_step_s = *v;
    } else {
      return Error{"'" + url + "': unknown option '" + key + "' (a log takes mode=r, speed=S, max_step=S)"};
    }
  }
  auto reader = LogReader::open(u->path);
  if (!reader) return Error{"'" + url + "': " + reader.error().message};
  std::unique_ptr<LogReceiver> r(new LogReceiver(
      url, std::move(*reader), Pacer(speed, Time::fromSeconds(max_step_s), Time::fromNanoseconds(1000))));
  r->loadNext();
  return r;
}

void LogReceiver::loadNext() {
  next_.reset();
  if (ended_) return;
  auto e = reader_.next();
  if (!e) {
    tail_error_ = e.error().message;
    ended_ = true;
    return;
  }
  if (!*e) {
    ended_ = true;
    return;
  }
  next_ = std::move(**e);
  next_due_ = pacer_.due(next_->timestamp_us);
}

Result<std::size_t> LogReceiver::receive(Time timeout, const RawHandler& handler) {
  if (!next_) return std::size_t{0};
  using Clock = std::chrono::steady_clock;
  const Clock::time_point limit = Clock::now() +
                                  std::chrono::nanoseconds(std::max<std::int64_t>(0, timeout.nanoseconds()));
  if (next_due_ > limit) {
    std::this_thread::sleep_until(limit);
    return std::size_t{0};
  }
  std::this_thread::sleep_until(next_due_);
  // The event due now and every one due by then (without waiting), up to a batch.
  std::size_t n = 0;
  while (next_ && n < kMaxBatch && next_due_ <= Clock::now()) {
    RawMessage raw;
    raw.framing = RawMessage::Framing::payload;
    raw.channel = next_->channel;
    raw.data = next_->data.data();
    raw.size = next_->data.size();
    raw.received = Clock::now();
    handler(raw);
    ++n;
    ++served_;
    loadNext();
  }
  return n;
}

Result<std::unique_ptr<Receiver>> openReceiver(const std::string& url) {
  if (url.compare(0, 6, "udp://") == 0) {
    auto r = UdpReceiver::open(url);
    if (!r) return r.error();
    return std::unique_ptr<Receiver>(std::move(*r));
  }
  if (readsLog(url)) {
    auto r = LogReceiver::open(url);
    if (!r) return r.error();
    return std::unique_ptr<Receiver>(std::move(*r));
  }
  auto b = LcmBus::open(url);
  if (!b) return b.error();
  return std::unique_ptr<Receiver>(std::move(*b));
}

Result<std::unique_ptr<Sender>> openSender(const std::string& url, std::int32_t source) {
  if (url.compare(0, 6, "udp://") == 0) {
    auto s = UdpSender::open(url, source);
    if (!s) return s.error();
    return std::unique_ptr<Sender>(std::move(*s));
  }
  auto b = LcmBus::open(url, source);
  if (!b) return b.error();
  return std::unique_ptr<Sender>(std::move(*b));
}

}  // namespace magvis::net
