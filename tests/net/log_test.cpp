// LCM log files: written, read back with our reader and with LCM's eventlog C
// API directly (what lcm-logplayer uses), and a truncated tail.
#include "magvis/net/log.hpp"

#include <gtest/gtest.h>
#include <lcm/eventlog.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <random>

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
  // Cut inside the last event (a solution: 28 + 15 + 616 bytes), 100 bytes short.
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
  const std::uintmax_t last = 28 + 15 + 616;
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

}  // namespace
}  // namespace magvis::net
