#pragma once
// Frames are processed off the navigation thread (ARCHITECTURE.md §1, §5):
// FixWorker owns one FixEstimator and one thread; submit() queues a frame (or
// a function that produces it, e.g. a renderer) with the prior at its exposure
// time and returns a future for the result. Frames are processed in submission
// order. A live driver keeps feeding the engine and pushes the fix when the
// future is ready (stamped at its exposure time); a replay driver that has no
// delayed-measurement path waits for it at the exposure time, which keeps the
// run deterministic.
#include <condition_variable>
#include <deque>
#include <functional>
#include <future>
#include <mutex>
#include <thread>

#include "magvis/vision/fix_estimator.hpp"

namespace magvis::vision {

class FixWorker {
 public:
  explicit FixWorker(FixEstimator estimator);
  ~FixWorker();  ///< finishes the queued frames, then joins
  FixWorker(const FixWorker&) = delete;
  FixWorker& operator=(const FixWorker&) = delete;

  /// Queues `frame()` (called on the worker thread) exposed at `exposure`.
  std::future<FixResult> submit(std::function<GrayImage()> frame, Time exposure, const PosePrior& prior);
  const FixEstimator& estimator() const { return est_; }

 private:
  void loop();
  FixEstimator est_;
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<std::packaged_task<FixResult()>> q_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace magvis::vision
