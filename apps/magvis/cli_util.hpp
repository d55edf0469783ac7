#pragma once
// Small helpers shared by the subcommands.
#include <CLI/CLI.hpp>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "magvis/core/partial_file.hpp"
#include "magvis/core/result.hpp"

namespace magvis::app {

/// Prints "magvis <command>: <message>" to stderr and exits the command with
/// status 2 (CLI11 exits quietly on RuntimeError, so the message is printed here).
[[noreturn]] inline void fail(const std::string& command, const std::string& msg) {
  std::fprintf(stderr, "magvis %s: %s\n", command.c_str(), msg.c_str());
  throw CLI::RuntimeError(2);
}

/// A progress callback printing "magvis <command>: 40 %" on stderr every 10 %.
inline std::function<void(double)> progressLine(const std::string& command) {
  auto last = std::make_shared<int>(-10);
  return [command, last](double f) {
    const int pct = static_cast<int>(f * 100.0);
    if (pct < *last + 10) return;
    *last = pct - pct % 10;
    std::fprintf(stderr, "magvis %s: %d %%\n", command.c_str(), *last);
  };
}

/// While alive, prints "magvis <command>: <what>: N s" on stderr once a second
/// (with "of about M s" when an estimate is given), so that a step taking more
/// than a second shows it is running; "<what>: done in N s" at the end if it
/// printed anything. Nothing for a step shorter than a second.
class ProgressTicker {
 public:
  ProgressTicker(std::string command, std::string what, double estimate_s = 0.0)
      : command_(std::move(command)), what_(std::move(what)), estimate_s_(estimate_s), start_(Clock::now()) {
    thread_ = std::thread([this] { run(); });
  }
  ProgressTicker(const ProgressTicker&) = delete;
  ProgressTicker& operator=(const ProgressTicker&) = delete;
  ~ProgressTicker() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_ = true;
    }
    cv_.notify_all();
    thread_.join();
    if (ticks_ > 0)
      std::fprintf(stderr, "magvis %s: %s: done in %.1f s\n", command_.c_str(), what_.c_str(),
                   std::chrono::duration<double>(Clock::now() - start_).count());
  }

 private:
  using Clock = std::chrono::steady_clock;
  void run() {
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      if (cv_.wait_until(lock, start_ + std::chrono::seconds(ticks_ + 1), [this] { return done_; })) return;
      ++ticks_;
      if (estimate_s_ > 0.0)
        std::fprintf(stderr, "magvis %s: %s: %d s of about %.0f s\n", command_.c_str(), what_.c_str(), ticks_,
                     estimate_s_);
      else
        std::fprintf(stderr, "magvis %s: %s: %d s\n", command_.c_str(), what_.c_str(), ticks_);
    }
  }
  std::string command_, what_;
  double estimate_s_;
  Clock::time_point start_;
  std::mutex mutex_;
  std::condition_variable cv_;
  bool done_ = false;
  int ticks_ = 0;
  std::thread thread_;
};

/// Writes `j` (indented by 2) to `path`, through `<path>.partial` and a rename.
inline Result<void> writeJson(const std::string& path, const nlohmann::ordered_json& j) {
  return writeFileAtomically(path, j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n");
}

}  // namespace magvis::app
