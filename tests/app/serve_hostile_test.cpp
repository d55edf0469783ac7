// `magvis replay` and `magvis serve` on hostile input: a sample or an LCM log
// event stamped a year ahead, a sequence number jumping to 2^62, options that
// would allocate or compute without bound, URLs with quotes and backslashes.
// Each runs the command line under `timeout`, so a stall fails the test
// instead of hanging it.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <nlohmann/json.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "magvis/net/codec.hpp"
#include "magvis/net/log.hpp"
#include "support/run_magvis.hpp"

namespace magvis {
namespace {

using test::runMagvis;
using test::slurp;

constexpr std::int64_t kYearUs = 365LL * 86400 * 1'000'000;
// Event timestamps 2.5 ms apart from here (the recording's own are wall-clock
// times of a run as fast as possible, with whatever pauses the machine made).
constexpr std::int64_t kLogStartUs = 1'800'000'000'000'000;

// Adds `add_s` to the time (column 0) of one row of a flight file's stream.
void shiftRowTime(const std::string& path, const char* dataset, hsize_t row, double add_s) {
  const hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0) << path;
  const hid_t d = H5Dopen2(f, dataset, H5P_DEFAULT);
  ASSERT_GE(d, 0) << dataset;
  const hid_t space = H5Dget_space(d);
  const hsize_t start[2] = {row, 0}, count[2] = {1, 1};
  H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, count, nullptr);
  const hsize_t one = 1;
  const hid_t mem = H5Screate_simple(1, &one, nullptr);
  double t = 0.0;
  ASSERT_GE(H5Dread(d, H5T_NATIVE_DOUBLE, mem, space, H5P_DEFAULT, &t), 0);
  t += add_s;
  ASSERT_GE(H5Dwrite(d, H5T_NATIVE_DOUBLE, mem, space, H5P_DEFAULT, &t), 0);
  H5Sclose(mem);
  H5Sclose(space);
  H5Dclose(d);
  H5Fclose(f);
}

// Copies an LCM log, `edit` changing each event (by its index) as it likes.
template <class Edit>
void copyLog(const std::string& from, const std::string& to, Edit edit) {
  auto r = net::LogReader::open(from);
  ASSERT_TRUE(r.ok()) << r.error().message;
  auto w = net::LogWriter::create(to);
  ASSERT_TRUE(w.ok()) << w.error().message;
  for (std::int64_t k = 0;; ++k) {
    auto e = r->next();
    ASSERT_TRUE(e.ok()) << e.error().message;
    if (!*e) break;
    net::LogEvent ev = std::move(**e);
    edit(k, ev);
    ASSERT_TRUE(w->write(ev.channel, ev.data.data(), ev.data.size(), ev.timestamp_us).ok());
  }
  ASSERT_TRUE(w->close().ok());
}

nlohmann::json readJson(const std::string& path) {
  const std::string text = slurp(path);
  EXPECT_FALSE(text.empty()) << path;
  return nlohmann::json::parse(text, nullptr, false);
}

double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// A 2 s flight of the ideal scenario (800 IMU, 21 of each 10 Hz stream, 3
// fixes) and its stream recorded as fast as possible in an LCM log, shared
// by the tests.
class ServeHostile : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = "/tmp/magvis_serve_hostile_" + std::to_string(::getpid());
    ::mkdir(dir_.c_str(), 0755);
    auto sim = runMagvis("simulate " MAGVIS_SOURCE_DIR "/scenarios/ideal.yaml -o '" + flight() + "' --duration 2 -q");
    ASSERT_EQ(sim.status, 0) << sim.output;
    auto rec = runMagvis("replay '" + flight() + "' --record '" + log() + "' --speed 0");
    ASSERT_EQ(rec.status, 0) << rec.output;
  }
  static void TearDownTestSuite() { std::system(("rm -rf '" + dir_ + "'").c_str()); }
  static std::string flight() { return dir_ + "/flight.h5"; }
  static std::string log() { return dir_ + "/sent.lcm"; }
  static std::string dir_;
};
std::string ServeHostile::dir_;

// GIVEN the flight with its 11th scalar magnetometer sample stamped a year
// ahead WHEN `magvis replay --speed 1` streams it to `magvis serve`
// THEN replay does not wait for that sample (it finishes in seconds, not a
// year) and reports the time jumps, and serve rejects the sample as
// `future`, says so in a warning and fuses the rest.
TEST_F(ServeHostile, ReplayDoesNotWaitForASampleAYearAheadAndServeReportsIt) {
  const std::string bad = dir_ + "/year_ahead.h5", ready = dir_ + "/ready1.txt", stats = dir_ + "/stats1.json";
  ASSERT_EQ(std::system(("cp '" + flight() + "' '" + bad + "'").c_str()), 0);
  shiftRowTime(bad, "/scalar_mag", 10, kYearUs * 1e-6);

  test::Command serve;
  std::thread server([&] {
    serve = runMagvis("serve --in udp://127.0.0.1:0 --flight '" + bad + "' --stats '" + stats +
                          "' --idle-exit 1 --ready '" + ready + "'",
                      "timeout 60");
  });
  for (int i = 0; i < 200 && slurp(ready).empty(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::string url = slurp(ready);
  url.erase(url.find_last_not_of('\n') + 1);
  const auto t0 = std::chrono::steady_clock::now();
  const auto replay = runMagvis("replay '" + bad + "' --to " + (url.empty() ? "udp://127.0.0.1:9" : url) + " --speed 1",
                                "timeout 20");
  const double took = seconds(t0);
  server.join();
  ASSERT_FALSE(url.empty()) << serve.output;
  EXPECT_EQ(replay.status, 0) << replay.output;  // 124: killed by timeout, waiting for the year
  EXPECT_LT(took, 15.0);
  EXPECT_NE(replay.output.find("sent          imu 800 scalar_mag 21 vector_mag 21 baro 21 position_fix 3"),
            std::string::npos)
      << replay.output;
  EXPECT_NE(replay.output.find("time jumps    2 steps of more than 1 s between samples, sent without waiting"),
            std::string::npos)
      << replay.output;

  ASSERT_EQ(serve.status, 0) << serve.output;
  const auto j = readJson(stats);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_EQ(j["in"]["scalar_mag"], 21) << j.dump(1);
  EXPECT_EQ(j["accounting"]["scalar_mag"]["rejected"]["future"], 1);
  EXPECT_EQ(j["accounting"]["imu"]["fused"], 800);
  EXPECT_NE(serve.output.find("warning: 1 sample stamped more than 10 s ahead of the IMU clock rejected (future)"),
            std::string::npos)
      << serve.output;
}

// GIVEN the recorded log with one event (of 866) stamped a year ahead
// WHEN serve serves it at speed 1, with and without --idle-exit
// THEN it serves every event without waiting for that one, stops at the end
// of the log with status 0, and warns of the two jumps (to it and back).
TEST_F(ServeHostile, ALogEventStampedAYearAheadDoesNotStallServe) {
  const std::string bad = dir_ + "/year_ahead.lcm";
  copyLog(log(), bad,
          [](std::int64_t k, net::LogEvent& e) { e.timestamp_us = kLogStartUs + 2500 * k + (k == 400 ? kYearUs : 0); });
  for (const char* idle : {"", " --idle-exit 1"}) {
    const std::string stats = dir_ + "/stats2.json";
    const auto t0 = std::chrono::steady_clock::now();
    const auto serve = runMagvis(
        "serve --in 'file://" + bad + "' --flight '" + flight() + "' --stats '" + stats + "'" + idle, "timeout 20");
    EXPECT_LT(seconds(t0), 15.0) << idle;
    ASSERT_EQ(serve.status, 0) << idle << "\n" << serve.output;  // 124: stalled until killed
    EXPECT_NE(serve.output.find("stopped (end of log)"), std::string::npos) << serve.output;
    EXPECT_NE(serve.output.find("warning: the log's timestamps jumped 2 times by more than 1 s between events"),
              std::string::npos)
        << serve.output;
    const auto j = readJson(stats);
    ASSERT_FALSE(j.is_discarded());
    EXPECT_EQ(j["in"]["imu"], 800) << idle;
    EXPECT_EQ(j["log"]["events"], 866);
    EXPECT_EQ(j["log"]["jumps"], 2);
    EXPECT_EQ(j["complete"], true);
  }
}

// GIVEN a log with a pause of 0.8 s between two events (within the 1 s
// bound, so it is waited for) WHEN serve has --idle-exit 0.3
// THEN it stops on the idle timer before the end of the log, and says so: a
// warning and exit status 3, never a silent 0.
TEST_F(ServeHostile, StoppingBeforeTheEndOfALogIsNotASilentSuccess) {
  const std::string paused = dir_ + "/paused.lcm", stats = dir_ + "/stats3.json";
  copyLog(log(), paused,
          [](std::int64_t k, net::LogEvent& e) { e.timestamp_us = kLogStartUs + 2500 * k + (k >= 400 ? 800'000 : 0); });
  const auto serve = runMagvis(
      "serve --in 'file://" + paused + "' --flight '" + flight() + "' --stats '" + stats + "' --idle-exit 0.3",
      "timeout 20");
  EXPECT_EQ(serve.status, 3) << serve.output;
  EXPECT_NE(serve.output.find("warning: stopped (idle for 0.3 s) before the end of the log: 400 events served"),
            std::string::npos)
      << serve.output;
  const auto j = readJson(stats);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_EQ(j["complete"], false);
  EXPECT_EQ(j["log"]["ended"], false);
}

// GIVEN the log with the sequence number of one IMU message (the 370th)
// replaced by 2^62 WHEN serve serves it
// THEN no message is counted lost and no sample dropped (not 4.6e18): the
// number is one stray, reported as a warning.
TEST_F(ServeHostile, ASequenceNumberJumpingTo2Pow62IsNotCountedAsLoss) {
  const std::string bad = dir_ + "/seq_jump.lcm", stats = dir_ + "/stats4.json";
  bool replaced = false;
  copyLog(log(), bad, [&](std::int64_t, net::LogEvent& e) {
    const net::DecodeResult d = net::decodePayload(e.channel, e.data.data(), e.data.size());
    ASSERT_TRUE(d.ok());
    if (d.value().type == net::MessageType::imu && d.value().seq == 369) {
      e.data = net::encodePayload(d.value().sample, std::int64_t{1} << 62, d.value().source);
      replaced = true;
    }
  });
  ASSERT_TRUE(replaced);
  const auto serve = runMagvis(
      "serve --in 'file://" + bad + "?speed=0' --flight '" + flight() + "' --stats '" + stats + "'", "timeout 20");
  ASSERT_EQ(serve.status, 0) << serve.output;
  const auto j = readJson(stats);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_EQ(j["in"]["imu"], 800);
  EXPECT_EQ(j["lost"]["imu"], 0) << j["lost"].dump();
  EXPECT_EQ(j["accounting"]["imu"]["rejected"]["dropped"], 0);
  EXPECT_EQ(j["accounting"]["imu"]["fused"], 800);
  EXPECT_EQ(j["strays"]["imu"], 1);
  EXPECT_EQ(j["restarts"]["imu"], 0);
  EXPECT_NE(serve.output.find("lost 0, malformed 0"), std::string::npos) << serve.output;
  EXPECT_NE(serve.output.find("warning: sequence numbers: 1 stray"), std::string::npos) << serve.output;
}

// GIVEN URLs whose file names hold a double quote and a backslash
// THEN the --stats file is valid JSON and holds them as given.
TEST_F(ServeHostile, StatsJsonKeepsQuotesAndBackslashesInUrls) {
  const std::string odd = dir_ + "/q\"d\\x";
  ::mkdir(odd.c_str(), 0755);
  const std::string in = odd + "/in\"put\\.lcm", stats = dir_ + "/stats5.json";
  copyLog(log(), in, [](std::int64_t, net::LogEvent&) {});
  const std::string in_url = "file://" + in + "?speed=0", out_url = "file://" + odd + "/out\"\\.lcm?mode=w";
  const auto serve = runMagvis(
      "serve --in '" + in_url + "' --out '" + out_url + "' --flight '" + flight() + "' --stats '" + stats + "'",
      "timeout 20");
  ASSERT_EQ(serve.status, 0) << serve.output;
  const auto j = readJson(stats);
  ASSERT_FALSE(j.is_discarded()) << slurp(stats);
  EXPECT_EQ(j["in_url"], in_url);
  EXPECT_EQ(j["out_url"], out_url);
  EXPECT_EQ(j["in"]["imu"], 800);
  EXPECT_EQ(j["out"]["solution"], 800);
}

// GIVEN --history 1e9 (it would allocate the history for 1e9 s up front)
// THEN serve refuses it with the range, instead of aborting on bad_alloc.
TEST_F(ServeHostile, AHistoryBeyondItsRangeIsRefused) {
  for (const char* h : {"1e9", "61", "-1", "nan"}) {
    const auto serve = runMagvis("serve --in 'file://" + log() + "?speed=0' --flight '" + flight() + "' --history " + h,
                                 "timeout 20");
    EXPECT_EQ(serve.status, 2) << h << "\n" << serve.output;
    EXPECT_NE(serve.output.find("expected 0 … 60 s (the range of engine.history_s"), std::string::npos) << serve.output;
  }
}

// GIVEN serve without a flight file and a start at the pole (the navigation
// frame is singular there), or an IMU rate of 1e-9 Hz (a period of 30 years)
// THEN each is refused naming the option and the value.
TEST_F(ServeHostile, AStartAtThePoleAndAnUnboundedImuRateAreRefused) {
  const std::string live = "serve --in udp://127.0.0.1:0 --map '" + flight() + "' --allow-dipole --idle-exit 0.1 ";
  const auto a = runMagvis(live + "--start 90,-95.45,300", "timeout 20");
  EXPECT_EQ(a.status, 2) << a.output;
  EXPECT_NE(a.output.find("--start 90,-95.45,300: latitude within ±90° with the poles excluded (the navigation frame "
                          "is singular there)"),
            std::string::npos)
      << a.output;
  const auto b = runMagvis(live + "--start 39.05,-95.45,300 --imu-rate 1e-9", "timeout 20");
  EXPECT_EQ(b.status, 2) << b.output;
  EXPECT_NE(b.output.find("--imu-rate 1e-09: expected in [0.001, 10000] Hz"), std::string::npos) << b.output;
}

// GIVEN serve without a flight file and --max-alt 1e7 (the map stack would
// be 99 999 levels continued on grids of 2e6 x 2e6 cells)
// THEN it refuses at once with the estimate and the highest height within
// the budget, instead of computing for years; a negative one is refused too.
TEST_F(ServeHostile, AMaxAltThatWouldTakeYearsIsRefusedWithTheEstimate) {
  const std::string live = "serve --in udp://127.0.0.1:0 --map '" + flight() +
                           "' --start 39.02,-95.47,300 --allow-dipole --idle-exit 0.1 --max-alt ";
  const auto t0 = std::chrono::steady_clock::now();
  const auto a = runMagvis(live + "1e7", "timeout 20");
  EXPECT_LT(seconds(t0), 10.0);
  EXPECT_EQ(a.status, 2) << a.output;  // 124: still continuing the map when killed
  EXPECT_NE(a.output.find("--max-alt 1e+07 m: the map stack (301 x 301 cells of 100 x 100 m at 300 m"),
            std::string::npos)
      << a.output;
  EXPECT_NE(a.output.find("would be 99999 levels"), std::string::npos) << a.output;
  EXPECT_NE(a.output.find("the highest height within it is 10800 m"), std::string::npos) << a.output;
  const auto b = runMagvis(live + "-4", "timeout 20");
  EXPECT_EQ(b.status, 2) << b.output;
  EXPECT_NE(b.output.find("--max-alt -4: expected a height ≥ 0 m"), std::string::npos) << b.output;
  const auto c = runMagvis(live + "100", "timeout 20");
  EXPECT_EQ(c.status, 2) << c.output;
  EXPECT_NE(c.output.find("--max-alt 100 m is below the start height 300 m"), std::string::npos) << c.output;
}

// GIVEN the recorded log with its first IMU sample stamped a year ahead
// WHEN serve runs without a flight file (the engine starts at the first IMU
// sample) THEN that sample, not confirmed by the next ones, is dropped and
// warned of, and the engine starts at the second: the other 799 IMU samples
// are fused (a start a year ahead would have refused every one as too old).
TEST_F(ServeHostile, AFirstImuSampleAYearAheadDoesNotStartTheLiveEngineAYearAhead) {
  const std::string bad = dir_ + "/first_imu_year_ahead.lcm", stats = dir_ + "/stats_first.json";
  bool shifted = false;
  copyLog(log(), bad, [&](std::int64_t, net::LogEvent& e) {
    if (shifted || e.channel != net::channelName(net::MessageType::imu)) return;
    auto d = net::decodePayload(e.channel, e.data.data(), e.data.size());
    ASSERT_TRUE(d);
    auto imu = std::get<ImuSample>(d.value().sample);
    imu.t = imu.t + Time::fromSeconds(kYearUs * 1e-6);
    e.data = net::encodePayload(imu, d.value().seq, d.value().source);
    shifted = true;
  });
  ASSERT_TRUE(shifted);
  const auto serve = runMagvis("serve --in 'file://" + bad + "' --map '" + flight() +
                                   "' --start 39.05,-95.45,300 --allow-dipole --stats '" + stats + "'",
                               "timeout 60");
  ASSERT_EQ(serve.status, 0) << serve.output;
  const auto j = readJson(stats);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_EQ(j["in"]["imu"], 800);
  EXPECT_EQ(j["imu_unconfirmed_before_start"], 1) << j.dump(1);
  EXPECT_EQ(j["accounting"]["imu"]["fused"], 799) << j.dump(1);
  EXPECT_NE(serve.output.find("warning: 1 IMU sample before the start not confirmed by the next 2 (each later than "
                              "the one before by at most 10 s) and not used, the first at 31536000"),
            std::string::npos)
      << serve.output;
}

}  // namespace
}  // namespace magvis
