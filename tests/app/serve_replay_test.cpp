// `magvis replay` → `magvis serve` over loopback UDP, against `magvis run` of
// the same file: the real-time acceptance.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <regex>
#include <string>
#include <thread>

#include "magvis/io/h5.hpp"
#include "magvis/net/transport.hpp"
#include "support/run_magvis.hpp"

namespace magvis {
namespace {

using test::runMagvis;
using test::slurp;

// A number from the stats JSON: the value after `"key": ` inside the object
// `"object": {...}` (empty object: anywhere).
double statValue(const std::string& json, const std::string& object, const std::string& key) {
  std::string scope = json;
  if (!object.empty()) {
    const auto at = json.find("\"" + object + "\": {");
    if (at == std::string::npos) return std::nan("");
    scope = json.substr(at, json.find('}', at) - at);
  }
  std::smatch m;
  if (!std::regex_search(scope, m, std::regex("\"" + key + "\": ([-0-9.e+]+)"))) return std::nan("");
  return std::stod(m[1]);
}

std::vector<double> solutionTable(const std::string& path) {
  auto f = io::H5File::open(path);
  EXPECT_TRUE(f.ok()) << path;
  if (!f) return {};
  auto a = f->read("solution");
  EXPECT_TRUE(a.ok()) << path;
  return a ? a->data : std::vector<double>{};
}

// `magvis serve ARGS --ready FILE` on a thread; returns its input URL once it
// listens (empty if it did not start within 10 s).
std::string startServe(const std::string& args, const std::string& ready, test::Command& result, std::thread& thread,
                       const std::string& prefix = "") {
  thread = std::thread(
      [&result, args, ready, prefix] { result = runMagvis("serve " + args + " --ready '" + ready + "'", prefix); });
  for (int i = 0; i < 200 && slurp(ready).empty(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::string url = slurp(ready);
  if (!url.empty()) url.erase(url.find_last_not_of('\n') + 1);
  return url;
}

// Values of two solution tables that differ in any bit (a size mismatch counts all).
std::size_t bitsDiffer(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) return std::max(a.size(), b.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ += std::memcmp(&a[i], &b[i], sizeof(double)) != 0;
  return differ;
}

class ServeReplay : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = "/tmp/magvis_serve_replay_" + std::to_string(::getpid());
    ::mkdir(dir_.c_str(), 0755);
  }
  void TearDown() override { std::system(("rm -rf '" + dir_ + "'").c_str()); }
  std::string dir_;
};

// GIVEN a 60 s simulated flight of the ideal scenario (400 Hz IMU, 10 Hz
// scalar and vector magnetometer and barometer, 1 Hz position fixes that
// become available 0.3 s after their exposure)
// WHEN `magvis replay --speed 1` streams it to `magvis serve` over
// udp://127.0.0.1, serve publishing its solutions to a receiver in this test
// THEN no message is lost on either leg, the p99 latency from a datagram's
// arrival to its solution being sent is at most 1 ms, one solution per IMU
// sample comes out, and serve's final solutions (the fixes fused late, at
// their exposure time) equal `magvis run` of the file, bit for bit.
TEST_F(ServeReplay, SixtySecondsOverLoopbackLoseNothingAndEqualTheOfflineRun) {
  const std::string flight = dir_ + "/flight.h5";
  auto sim = runMagvis("simulate " MAGVIS_SOURCE_DIR "/scenarios/ideal.yaml -o '" + flight + "' --duration 60 -q");
  ASSERT_EQ(sim.status, 0) << sim.output;
  auto run = runMagvis("run '" + flight + "' -o '" + dir_ + "/run'");
  ASSERT_EQ(run.status, 0) << run.output;

  // The solutions' receiver.
  auto sink = net::UdpReceiver::open("udp://127.0.0.1:0");
  ASSERT_TRUE(sink.ok()) << sink.error().message;
  std::atomic<bool> done{false};
  net::DecodeCounter solutions;
  std::uint64_t received = 0;
  // It drains its socket every 10 ms rather than blocking on it: on this
  // 2-core machine a send that wakes a blocked reader can cost serve up to
  // ~3 ms of its CPU (measured: send p99 2.9 ms with a blocking reader, 45 µs
  // without), which is the consumer's cost, not serve's.
  std::thread listener([&] {
    while (!done) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      auto n = (*sink)->receive(Time{}, [&](const net::RawMessage& raw) {
        if (solutions.decode(raw)) ++received;
      });
      if (!n) break;
    }
  });

  const std::string ready = dir_ + "/ready.txt", stats = dir_ + "/stats.json";
  test::Command serve;
  std::thread server;
  const std::string in_url = startServe("--in udp://127.0.0.1:0 --out " + (*sink)->url() + " --flight '" + flight +
                                            "' -o '" + dir_ + "/serve' --stats '" + stats + "' --idle-exit 2",
                                        ready, serve, server);
  if (in_url.empty()) {
    done = true;
    listener.join();
    if (server.joinable()) server.join();
    FAIL() << "serve did not start: " << serve.output;
  }
  const auto replay = runMagvis("replay '" + flight + "' --to " + in_url + " --speed 1");
  server.join();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  done = true;
  listener.join();
  ASSERT_EQ(replay.status, 0) << replay.output;
  ASSERT_EQ(serve.status, 0) << serve.output;
  EXPECT_NE(replay.output.find("sent          imu 24000 scalar_mag 601 vector_mag 601 baro 601 position_fix 31"),
            std::string::npos)
      << replay.output;

  const std::string j = slurp(stats);
  EXPECT_EQ(statValue(j, "in", "imu"), 24000.0) << j;
  EXPECT_EQ(statValue(j, "in", "scalar_mag"), 601.0);
  EXPECT_EQ(statValue(j, "in", "position_fix"), 31.0);
  for (const char* type : {"imu", "scalar_mag", "vector_mag", "baro", "position_fix"})
    EXPECT_EQ(statValue(j, "lost", type), 0.0) << type;
  EXPECT_EQ(statValue(j, "malformed", "total"), 0.0);
  EXPECT_EQ(statValue(j, "out", "solution"), 24000.0);
  EXPECT_EQ(statValue(j, "latency_us", "count"), 24000.0);
  const double p99 = statValue(j, "latency_us", "p99");
  EXPECT_LE(p99, 1000.0) << serve.output;
  // The fixes came 0.3 s late and were fused at their exposure time.
  EXPECT_GE(statValue(j, "delayed", "replays"), 30.0);
  std::printf("latency p50 %.0f us, p99 %.0f us, max %.0f us\n", statValue(j, "latency_us", "p50"), p99,
              statValue(j, "latency_us", "max"));

  // The other leg: every solution reached this test, none lost.
  EXPECT_EQ(received, 24000u);
  EXPECT_EQ(solutions.sequence().summary(net::MessageType::solution).lost, 0u);
  EXPECT_EQ(solutions.refusedTotal(), 0u);

  // Final solutions: those of the offline run, bit for bit.
  const auto a = solutionTable(dir_ + "/run/solution.h5"), b = solutionTable(dir_ + "/serve/solution.h5");
  ASSERT_EQ(a.size(), 24000u * 23u);
  EXPECT_EQ(bitsDiffer(a, b), 0u);
  EXPECT_EQ(slurp(dir_ + "/run/innovations.csv"), slurp(dir_ + "/serve/innovations.csv"));
}

// GIVEN the first 10 s of a flight recorded by `magvis replay --record` into
// an LCM log (lcm-logger's format)
// WHEN `magvis serve --in file://LOG` serves the log to its end
// THEN it took every message, stopped at the end of the log, and its final
// solutions equal `magvis run` of the same 10 s, bit for bit.
TEST_F(ServeReplay, ARecordedLogServedFromFileEqualsTheOfflineRun) {
  const std::string flight = dir_ + "/flight.h5", log = dir_ + "/sent.lcm";
  auto sim = runMagvis("simulate " MAGVIS_SOURCE_DIR "/scenarios/ideal.yaml -o '" + flight + "' --duration 10 -q");
  ASSERT_EQ(sim.status, 0) << sim.output;
  auto rec = runMagvis("replay '" + flight + "' --record '" + log + "' --speed 0 --duration 8");
  ASSERT_EQ(rec.status, 0) << rec.output;
  EXPECT_NE(rec.output.find("sent          imu 3200 scalar_mag 81 vector_mag 81 baro 81 position_fix "),
            std::string::npos)
      << rec.output;
  auto serve = runMagvis("serve --in 'file://" + log + "?speed=0' --flight '" + flight + "' -o '" + dir_ +
                         "/serve' --stats '" + dir_ + "/stats.json'");
  ASSERT_EQ(serve.status, 0) << serve.output;
  EXPECT_NE(serve.output.find("stopped (end of log)"), std::string::npos) << serve.output;
  const std::string j = slurp(dir_ + "/stats.json");
  EXPECT_EQ(statValue(j, "in", "imu"), 3200.0) << j;
  EXPECT_EQ(statValue(j, "lost", "imu"), 0.0);
  // The offline run of the same 8 s: the flight cut to them.
  auto cut = runMagvis("simulate " MAGVIS_SOURCE_DIR "/scenarios/ideal.yaml -o '" + dir_ + "/cut.h5' --duration 8 -q");
  ASSERT_EQ(cut.status, 0) << cut.output;
  auto run = runMagvis("run '" + dir_ + "/cut.h5' -o '" + dir_ + "/run'");
  ASSERT_EQ(run.status, 0) << run.output;
  const auto a = solutionTable(dir_ + "/run/solution.h5"), b = solutionTable(dir_ + "/serve/solution.h5");
  ASSERT_EQ(a.size(), 3200u * 23u);
  EXPECT_EQ(bitsDiffer(a, b), 0u);
}

// GIVEN serve listening, WHEN malformed datagrams come in (too short, a bad
// magic, an unknown channel, a bad fingerprint, trailing bytes) between good
// ones, THEN each is counted by kind in the stats, the good ones are fused,
// and serve keeps running until SIGTERM, when it writes its statistics.
TEST_F(ServeReplay, MalformedDatagramsAreCountedAndServeKeepsRunning) {
  const std::string flight = dir_ + "/flight.h5";
  auto sim = runMagvis("simulate " MAGVIS_SOURCE_DIR "/scenarios/ideal.yaml -o '" + flight + "' --duration 2 -q");
  ASSERT_EQ(sim.status, 0) << sim.output;
  const std::string ready = dir_ + "/ready.txt", stats = dir_ + "/stats.json";
  test::Command serve;
  std::thread server;
  const std::string in_url = startServe("--in udp://127.0.0.1:0 --flight '" + flight + "' --stats '" + stats + "'",
                                        ready, serve, server, "timeout -s TERM --preserve-status 3");
  if (in_url.empty()) {
    if (server.joinable()) server.join();
    FAIL() << "serve did not start: " << serve.output;
  }

  // Raw datagrams through a plain socket.
  auto ep = net::parseUdpUrl(in_url);
  ASSERT_TRUE(ep.ok());
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(ep->port);
  std::memcpy(&to.sin_addr, ep->address.data(), 4);
  const auto sendRaw = [&](const std::vector<std::uint8_t>& d) {
    ::sendto(fd, d.data(), d.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to);
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  };
  ImuSample imu;
  imu.dt = Time::fromSeconds(0.0025);
  std::vector<std::uint8_t> good = net::encodeDatagram(imu, 0, 1, 0);
  int good_sent = 0;
  for (int k = 0; k < 20; ++k) {
    imu.t = Time::fromSeconds(0.0025 * (k + 1));
    sendRaw(net::encodeDatagram(imu, k, 1, static_cast<std::uint32_t>(k)));
    ++good_sent;
    std::vector<std::uint8_t> bad = net::encodeDatagram(imu, k, 1, 0);
    switch (k % 5) {
      case 0: bad.resize(bad.size() / 2); break;  // truncated
      case 1: bad[0] ^= 0xff; break;              // bad magic
      case 2: bad[8] = 'X'; break;                // unknown channel ("XAGVIS_IMU")
      case 3: bad[8 + 11] ^= 0x01; break;         // the fingerprint's first byte, after "MAGVIS_IMU\0"
      case 4: bad.push_back(0); break;            // trailing byte
    }
    sendRaw(bad);
  }
  ::close(fd);
  server.join();
  ASSERT_EQ(serve.status, 0) << serve.output;
  const std::string j = slurp(stats);
  EXPECT_EQ(statValue(j, "in", "imu"), good_sent) << j;
  EXPECT_EQ(statValue(j, "malformed", "total"), 20.0) << j;
  EXPECT_EQ(statValue(j, "malformed", "truncated"), 4.0);
  EXPECT_EQ(statValue(j, "malformed", "bad_magic"), 4.0);
  EXPECT_EQ(statValue(j, "malformed", "unknown_channel"), 4.0);
  EXPECT_EQ(statValue(j, "malformed", "bad_fingerprint"), 4.0);
  EXPECT_EQ(statValue(j, "malformed", "bad_size"), 4.0);
  EXPECT_NE(serve.output.find("stopped (signal)"), std::string::npos) << serve.output;
}

// GIVEN serve with a 4 KiB receive buffer WHEN a 20 s flight is replayed as
// fast as it can be sent (about 0.1 s for 9000 messages)
// THEN messages are lost, and each is accounted for: the sequence numbers'
// gaps per type are the engine's dropped samples, the kernel's count of
// datagrams dropped on the full buffer covers them, and the messages taken
// plus those lost are at most those sent (losses after a type's last message
// taken cannot be seen).
TEST_F(ServeReplay, AnOverloadedServerCountsWhatItLost) {
  const std::string flight = dir_ + "/flight.h5";
  auto sim = runMagvis("simulate " MAGVIS_SOURCE_DIR "/scenarios/ideal.yaml -o '" + flight + "' --duration 20 -q");
  ASSERT_EQ(sim.status, 0) << sim.output;
  const std::string ready = dir_ + "/ready.txt", stats = dir_ + "/stats.json";
  test::Command serve;
  std::thread server;
  const std::string in_url = startServe(
      "--in udp://127.0.0.1:0 --receive-buffer 4096 --flight '" + flight + "' --stats '" + stats + "' --idle-exit 1",
      ready, serve, server);
  if (in_url.empty()) {
    if (server.joinable()) server.join();
    FAIL() << "serve did not start: " << serve.output;
  }
  const auto replay = runMagvis("replay '" + flight + "' --to " + in_url + " --speed 0");
  server.join();
  ASSERT_EQ(replay.status, 0) << replay.output;
  ASSERT_EQ(serve.status, 0) << serve.output;
  const std::string j = slurp(stats);
  double lost = 0.0;
  for (const char* type : {"imu", "scalar_mag", "vector_mag", "baro", "position_fix"}) {
    const double l = statValue(j, "lost", type);
    lost += l;
    const auto stats_json = nlohmann::json::parse(j);
    EXPECT_EQ(stats_json["accounting"][type]["rejected"]["dropped"].get<double>(), l) << type;
  }
  EXPECT_GT(lost, 0.0) << j;
  EXPECT_GE(statValue(j, "", "receive_buffer_drops"), lost);
  const double in = statValue(j, "in", "imu") + statValue(j, "in", "scalar_mag") + statValue(j, "in", "vector_mag") +
                    statValue(j, "in", "baro") + statValue(j, "in", "position_fix");
  EXPECT_LE(in + lost, 8000.0 + 4 * 201.0);
  EXPECT_GT(in, 500.0);
  std::printf("taken %.0f, lost %.0f (sequence numbers), dropped on the full buffer %.0f (kernel)\n", in, lost,
              statValue(j, "", "receive_buffer_drops"));
}

// GIVEN no flight file for serve: the map (here the flight's own), the WMM
// (the dipole, as the simulation) and the initial state of the scenario by
// hand (39.02°, -95.47°, 300 m; 60 m/s heading 45°)
// WHEN a 20 s flight is replayed to it
// THEN the engine starts at the first IMU sample, the three aiding samples
// stamped before it are counted and not used, every IMU sample is fused, and
// the final position is that of `magvis run` of the file within 0.5 m.
TEST_F(ServeReplay, WithoutAFlightFileTheEngineStartsFromTheGivenState) {
  const std::string flight = dir_ + "/flight.h5";
  auto sim = runMagvis("simulate " MAGVIS_SOURCE_DIR "/scenarios/ideal.yaml -o '" + flight + "' --duration 20 -q");
  ASSERT_EQ(sim.status, 0) << sim.output;
  auto run = runMagvis("run '" + flight + "' -o '" + dir_ + "/run'");
  ASSERT_EQ(run.status, 0) << run.output;
  const std::string ready = dir_ + "/ready.txt", stats = dir_ + "/stats.json";
  test::Command serve;
  std::thread server;
  const std::string in_url = startServe(
      "--in udp://127.0.0.1:0 --map '" + flight +
          "' --start 39.02,-95.47,300 --velocity 42.42640687,42.42640687,0 --attitude 0,0,45 --allow-dipole -o '" +
          dir_ + "/serve' --stats '" + stats + "' --idle-exit 1",
      ready, serve, server);
  if (in_url.empty()) {
    if (server.joinable()) server.join();
    FAIL() << "serve did not start: " << serve.output;
  }
  const auto replay = runMagvis("replay '" + flight + "' --to " + in_url + " --speed 4");
  server.join();
  ASSERT_EQ(replay.status, 0) << replay.output;
  ASSERT_EQ(serve.status, 0) << serve.output;
  const std::string j = slurp(stats);
  EXPECT_EQ(statValue(j, "before_start", "scalar_mag"), 1.0) << j;
  EXPECT_EQ(statValue(j, "before_start", "vector_mag"), 1.0);
  EXPECT_EQ(statValue(j, "before_start", "baro"), 1.0);
  EXPECT_EQ(statValue(j, "before_start", "imu"), 0.0);
  EXPECT_EQ(statValue(j.substr(j.find("\"accounting\"")), "imu", "fused"), 8000.0);
  const auto a = solutionTable(dir_ + "/run/solution.h5"), b = solutionTable(dir_ + "/serve/solution.h5");
  ASSERT_EQ(a.size(), 8000u * 23u);
  ASSERT_EQ(b.size(), a.size());
  const std::size_t last = a.size() - 23;
  const double R = 6.371e6;
  const double dn = (b[last + 1] - a[last + 1]) * R, de = (b[last + 2] - a[last + 2]) * R * std::cos(a[last + 1]);
  EXPECT_LT(std::hypot(dn, de), 0.5) << "north " << dn << " m, east " << de << " m";
  EXPECT_LT(std::abs(b[last + 3] - a[last + 3]), 0.5);
  std::printf("final position against the offline run: %.3f m horizontal, %.3f m in height\n", std::hypot(dn, de),
              std::abs(b[last + 3] - a[last + 3]));
}

// GIVEN serve without a flight file and without --start, or with both
// THEN it refuses, saying what it needs.
TEST_F(ServeReplay, WithoutAFlightFileTheStartIsNeeded) {
  const auto a = runMagvis("serve --in udp://127.0.0.1:0 --map " MAGVIS_SOURCE_DIR "/nonexistent.h5");
  EXPECT_NE(a.status, 0);
  EXPECT_NE(a.output.find("without --flight, --start LAT,LON,H is needed"), std::string::npos) << a.output;
  const auto b = runMagvis("serve --in udp://127.0.0.1:0 --flight x.h5 --start 1,2,3");
  EXPECT_NE(b.status, 0);
  EXPECT_NE(b.output.find("--start, --velocity and --attitude are for serving without --flight"), std::string::npos)
      << b.output;
}

}  // namespace
}  // namespace magvis
