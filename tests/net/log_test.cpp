// LCM log files: written, read back with our reader and with LCM's eventlog C
// API directly (what lcm-logplayer uses), and a truncated tail; served as a
// receiver (LogReceiver), paced with a bounded wait.
#include "magvis/net/log.hpp"

#include <gtest/gtest.h>
#include <lcm/eventlog.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>

#include "magvis/net/transport.hpp"
#include "net_fixture.hpp"

namespace magvis::net {
namespace {

using test::kAllTypes;
using test::randomSample;
using test::sameSample;

std::string tempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("magvis_net_" + std::to_string(::getpid()) + "_" + name)).string();
}

struct Written {
  std::vector<WireSample> samples;
  std::vector<std::int64_t> stamps_us;
};

Written writeLog(const std::string& path, int n) {
  Written w;
  auto log = LogWriter::create(path);
  EXPECT_TRUE(log.ok()) << log.error().message;
  std::mt19937_64 rng(4);
  for (int i = 0; i < n; ++i) {
    w.samples.push_back(randomSample(kAllTypes[static_cast<std::size_t>(i) % kMessageTypeCount], rng));
    w.stamps_us.push_back(1'700'000'000'000'000 + 2500 * i);
    EXPECT_TRUE(log->write(w.samples.back(), i / 7, 5, w.stamps_us.back()).ok());
  }
  EXPECT_EQ(log->eventsWritten(), n);
  EXPECT_TRUE(log->close().ok());
  EXPECT_FALSE(log->write(BaroSample{}, 0, 0, 0).ok());
  return w;
}

TEST(LcmLog, WrittenThenReadBackIdentically) {
  const std::string path = tempPath("roundtrip.lcm");
  const Written w = writeLog(path, 700);
  auto reader = LogReader::open(path);
  ASSERT_TRUE(reader.ok()) << reader.error().message;
  std::size_t i = 0;
  for (;;) {
    auto ev = reader->next();
    ASSERT_TRUE(ev.ok()) << ev.error().message;
    if (!ev->has_value()) break;
    const LogEvent& e = **ev;
    ASSERT_LT(i, w.samples.size());
    EXPECT_EQ(e.eventnum, static_cast<std::int64_t>(i));
    EXPECT_EQ(e.timestamp_us, w.stamps_us[i]);
    EXPECT_EQ(e.channel, channelName(messageTypeOf(w.samples[i])));
    const DecodeResult d = decodePayload(e.channel, e.data.data(), e.data.size());
    ASSERT_TRUE(d.ok()) << d.error().message;
    EXPECT_TRUE(sameSample(w.samples[i], d.value().sample)) << i;
    EXPECT_EQ(d.value().seq, static_cast<std::int64_t>(i / 7));
    EXPECT_EQ(d.value().source, 5);
    ++i;
  }
  EXPECT_EQ(i, 700u);
  EXPECT_EQ(reader->eventsRead(), 700);
  EXPECT_EQ(reader->bytesSkipped(), 0u);
  std::filesystem::remove(path);
}

TEST(LcmLog, TheFileIsLcmsEventLogFormat) {
  const std::string path = tempPath("format.lcm");
  const Written w = writeLog(path, 21);
  // Read with LCM's own C API, as lcm-logplayer does.
  lcm_eventlog_t* log = lcm_eventlog_create(path.c_str(), "r");
  ASSERT_NE(log, nullptr);
  int n = 0;
  std::uintmax_t bytes = 0;
  while (lcm_eventlog_event_t* e = lcm_eventlog_read_next_event(log)) {
    EXPECT_EQ(e->eventnum, n);
    EXPECT_EQ(e->timestamp, w.stamps_us[static_cast<std::size_t>(n)]);
    const MessageType t = messageTypeOf(w.samples[static_cast<std::size_t>(n)]);
    EXPECT_EQ(std::string(e->channel, static_cast<std::size_t>(e->channellen)), channelName(t));
    EXPECT_EQ(static_cast<std::size_t>(e->datalen), payloadSize(t));
    bytes += 28u + static_cast<std::uintmax_t>(e->channellen) + static_cast<std::uintmax_t>(e->datalen);
    lcm_eventlog_free_event(e);
    ++n;
  }
  lcm_eventlog_destroy(log);
  EXPECT_EQ(n, 21);
  EXPECT_EQ(std::filesystem::file_size(path), bytes);
  // The first bytes: sync word 0xEDA1DA01, event number 0.
  std::FILE* f = std::fopen(path.c_str(), "rb");
  ASSERT_NE(f, nullptr);
  unsigned char head[12] = {};
  ASSERT_EQ(std::fread(head, 1, sizeof head, f), sizeof head);
  std::fclose(f);
  const unsigned char want[12] = {0xED, 0xA1, 0xDA, 0x01, 0, 0, 0, 0, 0, 0, 0, 0};
  for (int k = 0; k < 12; ++k) EXPECT_EQ(head[k], want[k]) << k;
  std::filesystem::remove(path);
}

TEST(LcmLog, ATruncatedTailReportsWhatWasReadAndAnError) {
  const std::string path = tempPath("truncated.lcm");
  const Written w = writeLog(path, 14);
  const auto full = std::filesystem::file_size(path);
  // Cut inside the last event (a solution: 28 + 15 + 624 bytes), 100 bytes short.
  std::filesystem::resize_file(path, full - 100);
  auto reader = LogReader::open(path);
  ASSERT_TRUE(reader.ok());
  int good = 0;
  std::string error;
  for (int guard = 0; guard < 100; ++guard) {
    auto ev = reader->next();
    if (!ev.ok()) {
      error = ev.error().message;
      break;
    }
    if (!ev->has_value()) break;
    ++good;
  }
  EXPECT_EQ(good, 13);
  EXPECT_EQ(reader->eventsRead(), 13);
  const std::uintmax_t last = 28 + 15 + 624;
  const std::string want = path + ": truncated or corrupt after 13 events: the last " + std::to_string(last - 100) +
                           " bytes (from offset " + std::to_string(full - last) + ") are not a whole event";
  EXPECT_EQ(error, want);
  std::filesystem::remove(path);
}

TEST(LcmLog, MissingFilesAreNamed) {
  auto r = LogReader::open("/nonexistent/x.lcm");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.error().message, "/nonexistent/x.lcm: cannot open the LCM log: No such file or directory");
  auto w = LogWriter::create("/nonexistent/dir/x.lcm");
  ASSERT_FALSE(w.ok());
  EXPECT_NE(w.error().message.find("/nonexistent/dir/x.lcm: cannot create the LCM log"), std::string::npos);
}

// Serves a whole log through a receiver: the messages handed over, and the wall time it took [s].
std::pair<std::size_t, double> serveAll(Receiver& r) {
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t n = 0;
  for (int guard = 0; guard < 100000 && !r.ended(); ++guard) {
    auto got = r.receive(Time::fromSeconds(0.01), [&](const RawMessage& m) {
      EXPECT_EQ(m.framing, RawMessage::Framing::payload);
      EXPECT_TRUE(decode(m).ok());
    });
    EXPECT_TRUE(got.ok());
    if (got) n += *got;
  }
  return {n, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()};
}

// GIVEN a log of 100 events 2.5 ms apart with the 40th stamped a year ahead
// WHEN it is served at speed 1 THEN every event comes within about the 0.25 s
// the log spans (not a year), the two jumps are counted, and it ends.
TEST(LogReceiver, AnEventStampedAYearAheadIsServedWithoutWaiting) {
  const std::string path = tempPath("year.lcm");
  {
    auto log = LogWriter::create(path);
    ASSERT_TRUE(log.ok());
    for (int i = 0; i < 100; ++i) {
      ImuSample imu;
      imu.t = Time::fromSeconds(0.0025 * (i + 1));
      imu.dt = Time::fromSeconds(0.0025);
      const std::int64_t us = 1'700'000'000'000'000 + 2500 * i + (i == 40 ? 365LL * 86400 * 1'000'000 : 0);
      ASSERT_TRUE(log->write(imu, i, 1, us).ok());
    }
    ASSERT_TRUE(log->close().ok());
  }
  auto r = openReceiver("file://" + path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  auto* log = dynamic_cast<LogReceiver*>(r->get());
  ASSERT_NE(log, nullptr);
  const auto [n, wall] = serveAll(**r);
  EXPECT_EQ(n, 100u);
  EXPECT_LT(wall, 2.0);
  EXPECT_GT(wall, 0.2);  // the rest is paced: 99 steps of 2.5 ms, less the two not waited for
  EXPECT_TRUE(log->ended());
  EXPECT_EQ(log->eventsServed(), 100);
  EXPECT_EQ(log->pacer().jumps(), 2u);
  EXPECT_NEAR(log->pacer().largestJumpS(), 365.0 * 86400.0, 1.0);
  EXPECT_TRUE(log->tailError().empty());
  std::filesystem::remove(path);
}

// A truncated tail ends the log with the reader's error, after the whole events.
TEST(LogReceiver, ATruncatedTailIsReportedNotTakenForTheEnd) {
  const std::string path = tempPath("cut.lcm");
  writeLog(path, 14);
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 100);
  auto r = LogReceiver::open("file://" + path + "?speed=0");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(serveAll(**r).first, 13u);
  EXPECT_TRUE((*r)->ended());
  EXPECT_NE((*r)->tailError().find(path + ": truncated or corrupt after 13 events"), std::string::npos)
      << (*r)->tailError();
  std::filesystem::remove(path);
}

// As fast as possible, a receive() hands over at most a batch.
TEST(LogReceiver, AtSpeedZeroEachReceiveIsABatch) {
  const std::string path = tempPath("batch.lcm");
  const int n = static_cast<int>(LogReceiver::kMaxBatch) + 10;
  writeLog(path, n);
  auto r = LogReceiver::open("file://" + path + "?speed=0");
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto handler = [](const RawMessage&) {};
  auto first = (*r)->receive(Time::fromSeconds(0.01), handler);
  ASSERT_TRUE(first.ok());
  EXPECT_EQ(*first, LogReceiver::kMaxBatch);
  EXPECT_FALSE((*r)->ended());
  auto second = (*r)->receive(Time::fromSeconds(0.01), handler);
  ASSERT_TRUE(second.ok());
  EXPECT_EQ(*second, 10u);
  EXPECT_TRUE((*r)->ended());
  EXPECT_EQ((*r)->eventsServed(), n);
  std::filesystem::remove(path);
}

// Options are checked by name and value; the error names the URL and the option.
TEST(LogReceiver, OptionsAreChecked) {
  const std::string path = tempPath("opts.lcm");
  writeLog(path, 3);
  const std::string url = "file://" + path;
  EXPECT_TRUE(LogReceiver::open(url + "?mode=r&speed=0&max_step=0.5").ok());
  const auto error = [&](const std::string& query) {
    auto r = LogReceiver::open(url + query);
    return r ? std::string("accepted") : r.error().message;
  };
  EXPECT_EQ(error("?speed=fast"), "'" + url + "?speed=fast': speed=fast is not a finite number");
  EXPECT_EQ(error("?speed=nan"), "'" + url + "?speed=nan': speed=nan is not a finite number");
  EXPECT_EQ(error("?max_step=0"), "'" + url + "?max_step=0': max_step=0: expected a step in (0, 86400] s");
  EXPECT_EQ(error("?mode=w"), "'" + url + "?mode=w': mode=w: a log is received in mode r");
  EXPECT_EQ(error("?sped=2"), "'" + url + "?sped=2': unknown option 'sped' (a log takes mode=r, speed=S, max_step=S)");
  EXPECT_EQ(error("?speed"), "'" + url + "?speed': option 'speed' is not KEY=VALUE");
  EXPECT_NE(error("x").find("cannot open the LCM log"), std::string::npos);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace magvis::net
