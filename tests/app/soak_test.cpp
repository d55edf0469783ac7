// Soak: `magvis serve` on a long flight that `magvis replay --faults`
// streams over loopback UDP at a multiple of real time, with faults injected
// in cycles of 300 s of flight (net/fault_injector.hpp): message drops,
// reordering within and beyond the delayed-fusion horizon, duplicates, a NaN
// burst, IMU outages of 0.1 to 5 s, a magnetometer and an IMU sample stamped a
// day ahead, a clock stepped back 1 s. A flight that holds the calibration
// box (the hour) is served with the Tolles-Lawson coefficients fitted on it
// (`magvis calibrate`, with their level over the map): at least 90 % of the
// scalar samples that reach the filter over the map are then fused.
//
// THEN every sample is accounted for (what replay sent is what serve took in;
// the sequence gaps are the drops, the late ones out of order; each sensor's engine outcomes
// add up to what came in), the output never stops (a solution for nearly
// every IMU sample, none missing for longer than the longest outage, up to
// the end of the flight), resident memory stays within 1 MiB of its value
// after the first minute, the final solutions are within 20 m of the truth
// at the flight's last position fix (the filter came back to its fixes
// after every fault), and the latency percentiles and the largest errors
// are printed per fault.
//
// The default build flies 360 s at 20x real time (one cycle); the `slow` one
// (MAGVIS_SOAK_HOUR) an hour at 10x. MAGVIS_SOAK_DURATION and MAGVIS_SOAK_SPEED
// override either (scripts/soak.sh).
#include <gtest/gtest.h>

#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <mutex>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "magvis/core/constants.hpp"
#include "magvis/geo/wgs84.hpp"
#include "magvis/io/h5.hpp"
#include "magvis/net/transport.hpp"
#include "support/run_magvis.hpp"

namespace magvis {
namespace {

using json = nlohmann::json;
using test::runMagvis;
using test::slurp;
using Clock = std::chrono::steady_clock;

#ifdef MAGVIS_SOAK_HOUR
constexpr double kDefaultDuration = 3600.0, kDefaultSpeed = 10.0, kSettleWallS = 60.0;
#else
constexpr double kDefaultDuration = 360.0, kDefaultSpeed = 20.0, kSettleWallS = 3.0;
#endif
// The error at the last position fix: the fixes are metres accurate.
constexpr double kLastFixErrorM = 20.0;
constexpr double kCycleS = 300.0, kFirstCycleS = 60.0, kWindowS = 10.0;

double envOr(const char* name, double fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::strtod(v, nullptr) : fallback;
}

// One fault of the plan, and the name its latency row is reported under.
struct PlannedFault {
  std::string name, yaml;
  double from_s, to_s;
};

// The faults of one cycle starting at c (seconds of flight).
std::vector<PlannedFault> cycle(double c) {
  const auto f = [c](const std::string& name, double from, double to, const std::string& rest) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "  - {from_s: %.4f, to_s: %.4f, %s}\n", c + from, c + to, rest.c_str());
    return PlannedFault{name, buf, c + from, c + to};
  };
  const std::string aids = "sensors: [scalar_mag, vector_mag, baro, position_fix]";
  return {f("drop 2 %", 0, 20, "kind: drop, fraction: 0.02"),
          f("delay 0.5 s (in horizon)", 30, 50, "kind: delay, fraction: 0.05, shift_s: 0.5, " + aids),
          f("delay 5 s (beyond horizon)", 60, 80, "kind: delay, fraction: 0.02, shift_s: 5, " + aids),
          f("duplicate 5 %", 90, 110, "kind: duplicate, fraction: 0.05"),
          f("NaN burst 1 s", 120, 121, "kind: nan"),
          f("IMU outage 0.1 s", 150, 150.1, "kind: outage, sensors: [imu]"),
          f("IMU outage 0.5 s", 170, 170.5, "kind: outage, sensors: [imu]"),
          f("IMU outage 2 s", 190, 192, "kind: outage, sensors: [imu]"),
          f("IMU outage 5 s", 210, 215, "kind: outage, sensors: [imu]"),
          f("mag a day ahead", 230, 230.05, "kind: future, sensors: [scalar_mag], shift_s: 86400"),
          f("IMU a day ahead", 240, 240.002, "kind: future, sensors: [imu], shift_s: 86400"),
          f("clock back 1 s", 260, 265, "kind: clock_jump, shift_s: 1")};
}

// The horizontal error [m] of the final solutions (serve's solution.csv) at
// every whole second of flight, against the flight file's truth.
std::map<long, double> horizontalErrors(const std::string& solution_csv, const std::string& flight) {
  // The solutions by time in µs (the file holds every 40th; a truth row at
  // the same time is the simulator's at that IMU sample), one per second.
  std::map<long long, std::pair<double, double>> est;  // lat, lon [deg]
  std::ifstream in(solution_csv);
  std::string line;
  std::getline(in, line);  // header: t_s,lat_deg,lon_deg,...
  long last_second = -1;
  while (std::getline(in, line)) {
    char* end = nullptr;
    const double t = std::strtod(line.c_str(), &end);
    const double lat = std::strtod(end + 1, &end), lon = std::strtod(end + 1, &end);
    if (static_cast<long>(std::floor(t)) == last_second) continue;
    last_second = static_cast<long>(std::floor(t));
    est[std::llround(t * 1e6)] = {lat, lon};
  }
  std::map<long, double> err;
  auto f = io::H5File::open(flight);
  EXPECT_TRUE(f) << f.error().message;
  if (!f) return err;
  auto rows = io::H5RowReader::open(*f, "/truth");  // t_s, lat_rad, lon_rad, h_m, ...
  EXPECT_TRUE(rows) << rows.error().message;
  if (!rows) return err;
  std::vector<double> block;
  const std::size_t n = rows->rows(), cols = rows->columns(), step = 65536;
  for (std::size_t first = 0; first < n; first += step) {
    const std::size_t count = std::min(step, n - first);
    EXPECT_TRUE(rows->read(first, count, block));
    for (std::size_t i = 0; i < count; ++i) {
      const double* r = &block[i * cols];
      const auto it = est.find(std::llround(r[0] * 1e6));
      if (it == est.end()) continue;
      const double dn = (it->second.first * constants::kDegToRad - r[1]) * geo::metresPerRadianLat(r[1], r[3]);
      const double de = (it->second.second * constants::kDegToRad - r[2]) * geo::metresPerRadianLon(r[1], r[3]);
      err[static_cast<long>(std::floor(r[0]))] = std::hypot(dn, de);
    }
  }
  return err;
}

// The pid of the process whose command line contains `marker` (0: none).
pid_t findProcess(const std::string& marker) {
  DIR* d = ::opendir("/proc");
  if (!d) return 0;
  pid_t found = 0;
  while (dirent* e = ::readdir(d)) {
    const pid_t pid = static_cast<pid_t>(std::atoi(e->d_name));
    if (pid <= 0 || pid == ::getpid()) continue;
    std::string cmd = slurp(std::string("/proc/") + e->d_name + "/cmdline");
    std::replace(cmd.begin(), cmd.end(), '\0', ' ');
    if (cmd.find(marker) != std::string::npos && cmd.find(" serve ") != std::string::npos && cmd.rfind("sh ", 0) != 0) {
      found = pid;
      break;
    }
  }
  ::closedir(d);
  return found;
}

// VmRSS of a process [KiB] (-1: gone).
long residentKiB(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::atol(line.c_str() + 6);
  return -1;
}

std::uint64_t count(const json& j, const char* object, const char* type) {
  return j.contains(object) && j[object].contains(type) ? j[object][type].get<std::uint64_t>() : 0;
}

TEST(Soak, ServeSurvivesFaultsOverLoopback) {
  const double duration = envOr("MAGVIS_SOAK_DURATION", kDefaultDuration);
  const double speed = envOr("MAGVIS_SOAK_SPEED", kDefaultSpeed);
  ASSERT_GE(duration, kFirstCycleS + kCycleS) << "a soak needs at least one fault cycle";
  const std::string dir = "/tmp/magvis_soak_" + std::to_string(::getpid());
  ::mkdir(dir.c_str(), 0755);
  const std::string flight = dir + "/flight.h5", plan = dir + "/faults.yaml", ready = dir + "/ready.txt",
                    stats = dir + "/serve.json", replay_stats = dir + "/replay.json";

  auto sim = runMagvis("simulate " MAGVIS_SOURCE_DIR "/scenarios/default.yaml -o '" + flight + "' --duration " +
                       std::to_string(duration));
  ASSERT_EQ(sim.status, 0) << sim.output;
  // A flight long enough to hold the calibration box gets its Tolles-Lawson
  // coefficients; a shorter one is served without them.
  std::string tl;
  std::smatch box;
  if (std::regex_search(sim.output, box, std::regex("calibration_box: ([0-9.]+) \\.\\. ([0-9.]+) s")) &&
      std::stod(box[2]) < duration) {
    auto cal = runMagvis("calibrate '" + flight + "' --segment " + box[1].str() + ":" + box[2].str() + " -o '" + dir +
                         "/tl.yaml'");
    ASSERT_EQ(cal.status, 0) << cal.output;
    tl = " --tl '" + dir + "/tl.yaml'";
  }

  std::vector<PlannedFault> faults;
  for (double c = kFirstCycleS; c + kCycleS <= duration; c += kCycleS)
    for (PlannedFault& f : cycle(c)) faults.push_back(std::move(f));
  {
    std::ofstream p(plan);
    p << "format: magvis-faults\nseed: 17\nfaults:\n";
    for (const PlannedFault& f : faults) p << f.yaml;
  }

  // The solutions' receiver: it counts what serve publishes.
  auto sink = net::UdpReceiver::open("udp://127.0.0.1:0");
  ASSERT_TRUE(sink.ok()) << sink.error().message;
  std::atomic<bool> done{false};
  std::atomic<std::uint64_t> received{0};
  std::thread listener([&] {
    while (!done) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      auto n = (*sink)->receive(Time{}, [&](const net::RawMessage&) { ++received; });
      if (!n) break;
    }
  });

  test::Command serve;
  std::thread server([&] {
    serve = runMagvis("serve --in udp://127.0.0.1:0 --out " + (*sink)->url() + " --flight '" + flight + "' --stats '" +
                      stats + "' -o '" + dir + "/out'" + tl + " --latency-window " + std::to_string(kWindowS) +
                      " --idle-exit 3 --ready '" + ready + "'");
  });
  std::string url;
  for (int i = 0; i < 400 && url.empty(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    url = slurp(ready);
  }
  const pid_t pid = findProcess(ready);
  // Resident memory every 0.25 s, by wall time since the stream started.
  std::vector<std::pair<double, long>> rss;
  std::mutex rss_mutex;
  const Clock::time_point t0 = Clock::now();
  std::atomic<bool> sampling{pid > 0};
  std::thread sampler([&] {
    while (sampling) {
      const long kib = residentKiB(pid);
      if (kib < 0) break;
      {
        std::lock_guard<std::mutex> lock(rss_mutex);
        rss.emplace_back(std::chrono::duration<double>(Clock::now() - t0).count(), kib);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(250));
    }
  });
  test::Command replay;
  if (!url.empty()) {
    url.erase(url.find_last_not_of('\n') + 1);
    replay = runMagvis("replay '" + flight + "' --to " + url + " --speed " + std::to_string(speed) + " --faults '" +
                       plan + "' --stats '" + replay_stats + "'");
  }
  server.join();
  sampling = false;
  sampler.join();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  done = true;
  listener.join();
  ASSERT_FALSE(url.empty()) << "serve did not start: " << serve.output;
  ASSERT_GT(pid, 0) << "serve's process was not found";
  ASSERT_EQ(replay.status, 0) << replay.output;
  ASSERT_EQ(serve.status, 0) << serve.output;
  std::printf("%s\n%s\n", replay.output.c_str(), serve.output.c_str());

  const json s = json::parse(slurp(stats)), r = json::parse(slurp(replay_stats));
  // Every sample accounted for.
  const std::uint64_t buffer_drops = s["receive_buffer_drops"].get<std::uint64_t>();
  EXPECT_EQ(buffer_drops, 0u) << "the receive buffer overflowed: the machine could not keep up";
  const std::pair<const char*, const char*> sensors[] = {{"imu", "imu"},
                                                         {"scalar_mag", "scalar_mag"},
                                                         {"vector_mag", "vector_mag"},
                                                         {"baro", "baro"},
                                                         {"position_fix", "position_fix"}};
  for (const auto& [type, sensor] : sensors) {
    const std::uint64_t sent = count(r, "sent", type), in = count(s, "in", type);
    EXPECT_EQ(in, sent) << type;
    const std::uint64_t dropped = r["faults"]["drop"][type].get<std::uint64_t>();
    const std::uint64_t delayed = r["faults"]["delay"][type].get<std::uint64_t>();
    const std::uint64_t duplicated = r["faults"]["duplicate"][type].get<std::uint64_t>();
    EXPECT_EQ(count(s, "lost", type), dropped) << type;
    EXPECT_EQ(count(s, "duplicates", type), duplicated) << type;
    // A delay longer than the sensor's period puts it behind the next one;
    // a 0.5 s delay of a 1 Hz fix does not.
    if (std::string(type) == "position_fix")
      EXPECT_LE(count(s, "out_of_order", type), delayed) << type;
    else
      EXPECT_EQ(count(s, "out_of_order", type), delayed) << type;
    EXPECT_EQ(count(s, "strays", type), 0u) << type;
    EXPECT_EQ(count(s, "restarts", type), 0u) << type;
    const json& acc = s["accounting"][sensor];
    std::uint64_t outcomes = acc["fused"].get<std::uint64_t>();
    for (const auto& [why, n] : acc["rejected"].items()) outcomes += n.get<std::uint64_t>();
    EXPECT_EQ(outcomes, in - count(s, "before_start", type) + count(s, "lost", type)) << type;
  }
  EXPECT_GE(r["faults"]["future"]["imu"].get<std::uint64_t>(), 1u);
  EXPECT_GE(
      s["accounting"]["imu"]["rejected"]["future"].get<std::uint64_t>() +
          s["accounting"]["scalar_mag"]["rejected"]["future"].get<std::uint64_t>(),
      r["faults"]["future"]["scalar_mag"].get<std::uint64_t>() + r["faults"]["future"]["imu"].get<std::uint64_t>());

  {
    // How much of the magnetometer the soak exercised. With the calibration
    // box's coefficients (and their level over the map) nearly every sample
    // over the map that reaches the filter is fused; before the level was
    // measured, 1405 of 36 053 were (the rest gated).
    const double mag_in = static_cast<double>(count(s, "in", "scalar_mag"));
    const json& m = s["accounting"]["scalar_mag"];
    const double fused = m["fused"].get<double>(), gated = m["rejected"]["chi2_gate"].get<double>();
    std::printf("scalar magnetometer%s: %.0f of %.0f fused, %.0f gated, %.0f off the map\n",
                tl.empty() ? " (no Tolles-Lawson coefficients)" : "", fused, mag_in, gated,
                m["rejected"]["off_map"].get<double>());
    if (!tl.empty()) {
      EXPECT_GE(fused, 0.9 * (fused + gated));
    }
  }

  // The output never stops: a solution for nearly every IMU sample fused,
  // every one of them received, none missing longer than the longest outage
  // (5 s) plus the step back of the clock, to the end of the flight.
  const std::uint64_t out = s["out"]["solution"].get<std::uint64_t>();
  const std::uint64_t imu_fused = s["accounting"]["imu"]["fused"].get<std::uint64_t>();
  EXPECT_EQ(received.load(), out);
  EXPECT_GE(static_cast<double>(out), 0.99 * static_cast<double>(imu_fused));
  EXPECT_LE(s["out"]["largest_gap_flight_s"].get<double>(), 5.5);
  const double first_t = s["out"]["first_t_s"].get<double>(), last_t = s["out"]["last_t_s"].get<double>();
  // (the flight may end before `duration`: the scenario's plan ends at 3598.6 s)
  EXPECT_NEAR(last_t - first_t, r["span_s"].get<double>(), 0.5);

  // Memory: flat after the first minute (of wall time).
  long base = -1, peak = 0;
  double base_at = 0.0;
  for (const auto& [t, kib] : rss) {
    if (t < kSettleWallS) continue;
    if (base < 0) {
      base = kib;
      base_at = t;
    }
    peak = std::max(peak, kib);
  }
  ASSERT_GE(base, 0) << "no memory sample after the first " << kSettleWallS << " s";
  std::printf("resident memory: %ld KiB at %.0f s, at most %ld KiB after (+%ld KiB), %zu samples over %.0f s\n", base,
              base_at, peak, peak - base, rss.size(), rss.empty() ? 0.0 : rss.back().first);
  EXPECT_LE(peak - base, 1024) << "resident memory grew by more than 1 MiB after the first minute";

  // Latency per fault: the largest p99 of the windows a fault touches, and
  // the windows that no fault touches.
  std::map<std::string, double> p99;
  std::vector<double> clean;
  for (const json& w : s["latency_windows_us"]) {
    const double from = w["from_s"].get<double>(), to = w["to_s"].get<double>(), v = w["p99"].get<double>();
    bool touched = false;
    for (const PlannedFault& f : faults)
      if (f.from_s < to && from < f.to_s + 1.0) {
        p99[f.name] = std::max(p99[f.name], v);
        touched = true;
      }
    if (!touched) clean.push_back(v);
  }
  std::sort(clean.begin(), clean.end());
  std::printf("latency p99 per fault window (arrival to solution sent, us):\n");
  std::printf("  %-28s %8.0f (median of %zu windows), worst %.0f\n", "no fault",
              clean.empty() ? 0.0 : clean[clean.size() / 2], clean.size(), clean.empty() ? 0.0 : clean.back());
  for (const auto& [name, v] : p99) std::printf("  %-28s %8.0f\n", name.c_str(), v);
  std::printf("overall p50 %.0f us, p99 %.0f us, max %.0f us\n", s["latency_us"]["p50"].get<double>(),
              s["latency_us"]["p99"].get<double>(), s["latency_us"]["max"].get<double>());
  EXPECT_FALSE(clean.empty());

  // Accuracy against the truth (the final solutions at 1 Hz): per fault the
  // largest error from its start to 60 s after it (or the next fault), and
  // the final error. A filter that lost its fixes after the 5 s IMU outage
  // (the aids inside it fused at a state predicted on held rates, and the
  // gate refusing every fix after a stretch without them) ended kilometres
  // off with no fault after it; the aids inside an outage are now declined
  // and consistent gated fixes re-acquired.
  const std::map<long, double> err = horizontalErrors(dir + "/out/solution.csv", flight);
  ASSERT_GT(err.size(), static_cast<std::size_t>(0.9 * (last_t - first_t)))
      << "solutions from " << first_t << " s to " << last_t << " s";
  std::vector<double> all;
  for (const auto& [t, e] : err) all.push_back(e);
  std::sort(all.begin(), all.end());
  std::printf("horizontal error vs truth at 1 Hz over %zu s: p50 %.1f m, p95 %.1f m, max %.1f m, final %.1f m\n",
              all.size(), all[all.size() / 2], all[all.size() * 95 / 100], all.back(), err.rbegin()->second);
  std::printf("largest error from each fault's start to 60 s after it:\n");
  for (const PlannedFault& f : faults) {
    double worst = 0.0;
    for (auto it = err.lower_bound(static_cast<long>(f.from_s)); it != err.end() && it->first <= f.to_s + 60.0; ++it)
      worst = std::max(worst, it->second);
    std::printf("  %-28s at %6.0f s: %8.1f m\n", f.name.c_str(), f.from_s, worst);
  }
  // At the flight's last position fix (the hour ends under vision fixes; the
  // first 360 s has GNSS fixes up to 303 s, then flies on the INS).
  double last_fix_s = 0.0;
  {
    auto f = io::H5File::open(flight);
    ASSERT_TRUE(f) << f.error().message;
    auto fixes = f->read("/position_fix");  // t_s first
    ASSERT_TRUE(fixes) << fixes.error().message;
    ASSERT_EQ(fixes->dims.size(), 2u);
    last_fix_s = fixes->data[(fixes->dims[0] - 1) * fixes->dims[1]];
  }
  const auto at_last_fix = err.find(static_cast<long>(std::floor(last_fix_s)));
  ASSERT_NE(at_last_fix, err.end());
  std::printf("error at the last position fix (%.0f s): %.1f m\n", last_fix_s, at_last_fix->second);
  EXPECT_LT(at_last_fix->second, kLastFixErrorM) << "the filter did not come back to its fixes";

  if (!::testing::Test::HasFailure()) std::system(("rm -rf '" + dir + "'").c_str());
}

}  // namespace
}  // namespace magvis
