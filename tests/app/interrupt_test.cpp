// `magvis run`, `demo`, `simulate` and `convert` stopped by SIGINT or SIGTERM
// part way: the exit status 3, the message on stderr, and files that are
// whole (every CSV row complete, solution.h5 readable with as many rows as
// the CSV says), marked incomplete (summary.json "complete": false, a flight
// or a conversion left as FILE.partial with complete = 0), and no file of an
// earlier run beside them.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "magvis/io/h5.hpp"
#include "support/run_magvis.hpp"

namespace magvis {
namespace {

namespace fs = std::filesystem;
using test::runMagvis;
using test::slurp;
using Clock = std::chrono::steady_clock;

// A magvis process started with its stdout and stderr in files, to be
// signalled while it runs.
class Child {
 public:
  Child(const std::string& args, const std::string& out, const std::string& err) : out_(out), err_(err) {
    const std::string cmd = "exec '" MAGVIS_EXE "' " + args;
    pid_ = ::fork();
    if (pid_ == 0) {
      const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(o, 1);
      ::dup2(e, 2);
      ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
  }
  ~Child() {
    if (pid_ > 0 && !done_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  void signal(int sig) const { ::kill(pid_, sig); }
  bool running() {
    if (done_) return false;
    int st = 0;
    if (::waitpid(pid_, &st, WNOHANG) == pid_) {
      done_ = true;
      status_ = st;
    }
    return !done_;
  }
  /// The exit status (-1: not ended within the timeout, or ended by a signal).
  int wait(double timeout_s) {
    const auto t0 = Clock::now();
    while (running() && std::chrono::duration<double>(Clock::now() - t0).count() < timeout_s)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (!done_) return -1;
    return WIFEXITED(status_) ? WEXITSTATUS(status_) : -1;
  }
  std::string stderrText() const { return slurp(err_); }
  std::string stdoutText() const { return slurp(out_); }

 private:
  pid_t pid_ = -1;
  bool done_ = false;
  int status_ = 0;
  std::string out_, err_;
};

std::uintmax_t sizeOf(const std::string& path) {
  std::error_code ec;
  const auto n = fs::file_size(path, ec);
  return ec ? 0 : n;
}

// Waits (at most timeout_s) until `path` holds at least `bytes`, while the
// process runs; whether it did.
bool waitForBytes(Child& c, const std::string& path, std::uintmax_t bytes, double timeout_s) {
  const auto t0 = Clock::now();
  while (std::chrono::duration<double>(Clock::now() - t0).count() < timeout_s) {
    if (sizeOf(path) >= bytes) return true;
    if (!c.running()) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

// The data rows of a CSV file after checking that it ends with a newline and
// that every row has the header's column count and only numbers (or nan);
// empty lines (map.csv's grid rows) are skipped.
std::size_t checkedCsvRows(const std::string& path) {
  const std::string text = slurp(path);
  EXPECT_FALSE(text.empty()) << path;
  if (text.empty()) return 0;
  EXPECT_EQ(text.back(), '\n') << path << " does not end with a complete row";
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  const auto columns = static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1;
  std::size_t rows = 0;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    ++rows;
    std::istringstream cells(line);
    std::string cell;
    std::size_t n = 0;
    while (std::getline(cells, cell, ',')) {
      ++n;
      if (cell == "nan" || cell == "-nan") continue;
      char* end = nullptr;
      std::strtod(cell.c_str(), &end);
      if (end == cell.c_str() || *end != '\0') {
        // vision.csv's outcome column is a word
        if (path.find("vision.csv") == std::string::npos || n != 2)
          ADD_FAILURE() << path << " row " << rows << ": '" << cell << "' is not a number";
      }
    }
    if (n != columns) {
      ADD_FAILURE() << path << " row " << rows << " has " << n << " cells, the header " << columns;
      break;
    }
  }
  return rows;
}

std::size_t h5Rows(const std::string& path, const std::string& dataset) {
  auto f = io::H5File::open(path);
  EXPECT_TRUE(f.ok()) << (f.ok() ? "" : f.error().message);
  if (!f) return 0;
  auto s = f->shape(dataset);
  EXPECT_TRUE(s.ok()) << (s.ok() ? "" : s.error().message);
  if (!s || s->empty()) return 0;
  return s->front();
}

std::vector<std::string> partialFiles(const std::string& dir) {
  std::vector<std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.path().extension() == ".partial") out.push_back(e.path().string());
  return out;
}

class Interrupt : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = "/tmp/magvis_interrupt_" + std::to_string(::getpid());
    fs::create_directories(dir_);
  }
  static void TearDownTestSuite() { fs::remove_all(dir_); }
  static std::string path(const std::string& name) { return dir_ + "/" + name; }
  // A stale run folder: an old summary.json and an old errors.csv.
  static void staleRun(const std::string& out) {
    fs::create_directories(out);
    std::ofstream(out + "/summary.json") << "{\"stale\": true, \"complete\": true}\n";
    std::ofstream(out + "/errors.csv") << "stale\n";
  }
  static std::string dir_;
};
std::string Interrupt::dir_;

// GIVEN a 600 s simulated flight and a folder holding an earlier run's
// summary.json WHEN `magvis run` is sent SIGINT once it has written part of
// solution.csv THEN it exits with status 3 and says on stderr that it was
// interrupted; every CSV ends with a whole row; solution.h5 opens and holds a
// row per IMU sample replayed, the CSV every 40th of them; summary.json is the
// new one, "complete": false, "interrupted": "SIGINT", over the flight time
// replayed; no partial file is left.
TEST_F(Interrupt, RunStoppedBySigintWritesWholeFilesMarkedIncomplete) {
  const std::string flight = path("flight.h5"), out = path("run_out");
  auto sim = runMagvis("simulate " MAGVIS_SOURCE_DIR "/scenarios/default.yaml -o '" + flight + "' --duration 600 -q");
  ASSERT_EQ(sim.status, 0) << sim.output;
  staleRun(out);

  Child run("run '" + flight + "' --no-mag -o '" + out + "'", path("run.out"), path("run.err"));
  // summary.json of the earlier run is gone before any new data appears.
  ASSERT_TRUE(waitForBytes(run, out + "/solution.csv.partial", 20000, 60.0))
      << "the run ended (or did not write) before it could be interrupted:\n"
      << run.stderrText();
  EXPECT_FALSE(fs::exists(out + "/summary.json")) << "an old summary.json beside new data";
  run.signal(SIGINT);
  const int status = run.wait(30.0);
  const std::string err = run.stderrText();
  ASSERT_EQ(status, 3) << err;
  EXPECT_NE(err.find("magvis run: interrupted by SIGINT"), std::string::npos) << err;

  for (const char* f : {"solution.csv", "errors.csv", "truth.csv", "innovations.csv", "map.csv"})
    EXPECT_TRUE(fs::exists(out + "/" + f)) << f;
  const std::size_t csv = checkedCsvRows(out + "/solution.csv");
  const std::size_t errors = checkedCsvRows(out + "/errors.csv");
  EXPECT_EQ(checkedCsvRows(out + "/truth.csv"), errors);
  checkedCsvRows(out + "/innovations.csv");
  EXPECT_GT(checkedCsvRows(out + "/map.csv"), 0u);
  const std::size_t h5 = h5Rows(out + "/solution.h5", "/solution");
  ASSERT_GT(h5, 400u);
  EXPECT_LT(h5, 600u * 400u) << "the run was not stopped early";
  EXPECT_EQ(csv, (h5 + 39) / 40) << "solution.csv holds every 40th of the " << h5 << " solutions";

  const auto j = nlohmann::json::parse(slurp(out + "/summary.json"), nullptr, false);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_FALSE(j.contains("stale"));
  EXPECT_EQ(j.value("complete", true), false);
  EXPECT_EQ(j.value("interrupted", ""), "SIGINT");
  ASSERT_TRUE(j["duration_s"].is_number());
  EXPECT_NEAR(j["duration_s"].get<double>(), static_cast<double>(h5) / 400.0, 1.0);
  EXPECT_TRUE(partialFiles(out).empty());
}

// GIVEN a folder with an earlier run's summary.json WHEN `magvis demo` (the
// stand-in fixes) is sent SIGTERM once its solution.csv has rows THEN status
// 3, stderr says so, both lanes' folders hold whole CSV files with
// solution.h5 row for row like solution.csv (both 10 Hz), and summary.json
// says "complete": false, "interrupted": "SIGTERM".
TEST_F(Interrupt, DemoStoppedBySigtermWritesWholeFilesMarkedIncomplete) {
  const std::string out = path("demo_out");
  staleRun(out);
  staleRun(out + "/mag_only");
  Child demo("demo --fixes stand-in --no-report -o '" + out + "'", path("demo.out"), path("demo.err"));
  ASSERT_TRUE(waitForBytes(demo, out + "/solution.csv.partial", 20000, 60.0))
      << "the demo ended (or did not write) before it could be interrupted:\n"
      << demo.stderrText();
  EXPECT_FALSE(fs::exists(out + "/summary.json"));
  EXPECT_FALSE(fs::exists(out + "/mag_only/summary.json"));
  demo.signal(SIGTERM);
  const int status = demo.wait(30.0);
  const std::string err = demo.stderrText();
  ASSERT_EQ(status, 3) << err;
  EXPECT_NE(err.find("magvis demo: interrupted by SIGTERM"), std::string::npos) << err;
  for (const std::string& d : {out, out + "/mag_only"}) {
    const std::size_t csv = checkedCsvRows(d + "/solution.csv");
    EXPECT_GT(csv, 10u) << d;
    EXPECT_EQ(h5Rows(d + "/solution.h5", "/solution"), csv) << d;
    EXPECT_EQ(checkedCsvRows(d + "/truth.csv"), checkedCsvRows(d + "/errors.csv")) << d;
    EXPECT_EQ(slurp(d + "/errors.csv").find("stale"), std::string::npos) << d;
  }
  const auto j = nlohmann::json::parse(slurp(out + "/summary.json"), nullptr, false);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_FALSE(j.contains("stale"));
  EXPECT_EQ(j.value("complete", true), false);
  EXPECT_EQ(j.value("interrupted", ""), "SIGTERM");
  // The mag-only folder has no summary of its own: the earlier one is gone.
  EXPECT_FALSE(fs::exists(out + "/mag_only/summary.json"));
  EXPECT_TRUE(partialFiles(out).empty());
}

// GIVEN an earlier flight file WHEN `magvis simulate` of the hour is sent
// SIGTERM (twice at once) part way THEN status 3 and stderr says so; the earlier file is
// untouched; FILE.partial is a valid flight file of the flight so far (the
// IMU rows up to the stop, their times in order, the root attributes
// complete = 0 and interrupted naming SIGTERM).
TEST_F(Interrupt, SimulateStoppedBySigtermLeavesAValidPartialFlight) {
  const std::string flight = path("hour.h5");
  std::ofstream(flight) << "an earlier flight\n";
  Child sim("simulate " MAGVIS_SOURCE_DIR "/scenarios/default.yaml -o '" + flight + "' -q", path("sim.out"),
            path("sim.err"));
  ASSERT_TRUE(waitForBytes(sim, flight + ".partial", 8u << 20, 60.0))
      << "the simulation ended (or did not write) before it could be interrupted:\n"
      << sim.stderrText();
  // Twice at once, as coreutils `timeout` delivers it (to the child, then to
  // its process group): one request, not a second signal that kills (it
  // did, and serve under `timeout` sometimes ended with status 143).
  sim.signal(SIGTERM);
  sim.signal(SIGTERM);
  const int status = sim.wait(30.0);
  const std::string err = sim.stderrText();
  ASSERT_EQ(status, 3) << err;
  EXPECT_NE(err.find("magvis simulate: interrupted by SIGTERM"), std::string::npos) << err;
  EXPECT_EQ(slurp(flight), "an earlier flight\n");

  auto f = io::H5File::open(flight + ".partial");
  ASSERT_TRUE(f.ok()) << f.error().message;
  auto complete = f->readScalarAttribute("/", "complete");
  ASSERT_TRUE(complete.ok()) << complete.error().message;
  EXPECT_EQ(*complete, 0.0);
  auto why = f->readStringAttribute("/", "interrupted");
  ASSERT_TRUE(why.ok()) << why.error().message;
  EXPECT_NE(why->find("SIGTERM"), std::string::npos) << *why;
  auto imu = f->read("/imu");
  ASSERT_TRUE(imu.ok()) << imu.error().message;
  const std::size_t rows = imu->dims.at(0);
  ASSERT_GT(rows, 1000u);
  EXPECT_LT(rows, 3600u * 400u) << "the simulation was not stopped early";
  // Every row whole: the times run 2.5 ms apart to the last one.
  const std::size_t cols = imu->dims.at(1);
  EXPECT_NEAR(imu->data[(rows - 1) * cols], static_cast<double>(rows) * 0.0025, 1e-6);
  EXPECT_GT(h5Rows(flight + ".partial", "/truth"), 0u);
}

// GIVEN an earlier output WHEN `magvis convert` reads an XYZ file through a
// pipe and is sent SIGTERM while it waits for more input THEN status 3 and
// stderr says so; the earlier output is untouched; OUT.partial is valid HDF5
// with the rows converted before the stop (fewer than the input's), complete = 0.
TEST_F(Interrupt, ConvertStoppedBySigtermLeavesAValidPartialFile) {
  const std::string fifo = path("in.xyz"), out = path("conv.h5");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
  std::ofstream(out) << "an earlier conversion\n";
  Child conv("convert '" + fifo + "' -o '" + out + "'", path("conv.out"), path("conv.err"));
  const int fd = ::open(fifo.c_str(), O_WRONLY);  // waits for convert to open it
  ASSERT_GE(fd, 0);
  std::string text = "/ TIME LAT LONG COMPMAG1\nLine 1003.01\n";
  for (int i = 0; i < 10000; ++i) text += std::to_string(i) + " 45.0 -75.0 " + std::to_string(50000 + i) + "\n";
  ASSERT_EQ(::write(fd, text.data(), text.size()), static_cast<ssize_t>(text.size()));
  // convert reads the pipe a large block at a time: it waits for more input
  // (or its end) while the signal comes.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  conv.signal(SIGTERM);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  ::close(fd);  // the end of the input: convert sees that it was asked to stop
  const int status = conv.wait(20.0);
  const std::string err = conv.stderrText();
  ASSERT_EQ(status, 3) << err;
  EXPECT_NE(err.find("magvis convert: interrupted by SIGTERM"), std::string::npos) << err;
  EXPECT_EQ(slurp(out), "an earlier conversion\n");
  auto f = io::H5File::open(out + ".partial");
  ASSERT_TRUE(f.ok()) << f.error().message;
  auto complete = f->readScalarAttribute("/", "complete");
  ASSERT_TRUE(complete.ok()) << complete.error().message;
  EXPECT_EQ(*complete, 0.0);
  auto tt = f->read("/tt");
  ASSERT_TRUE(tt.ok()) << tt.error().message;
  const std::size_t rows = tt->dims.at(0);
  ASSERT_GT(rows, 0u);
  EXPECT_LT(rows, 10000u) << "the conversion was not stopped";
  EXPECT_EQ(tt->data.back(), static_cast<double>(rows - 1));  // whole rows, in order
}

}  // namespace
}  // namespace magvis
