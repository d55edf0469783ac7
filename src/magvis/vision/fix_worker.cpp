#include "magvis/vision/fix_worker.hpp"

namespace magvis::vision {

FixWorker::FixWorker(FixEstimator estimator) : est_(std::move(estimator)), thread_([this] { loop(); }) {}

FixWorker::~FixWorker() {
  {
    std::lock_guard<std::mutex> lock(m_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

std::future<FixResult> FixWorker::submit(std::function<GrayImage()> frame, Time exposure, const PosePrior& prior) {
  std::packaged_task<FixResult()> task([this, frame = std::move(frame), exposure, prior] {
    // Declined on the prior alone: the frame is not even taken from its source.
    if (const FixOutcome o = est_.screen(prior); o != FixOutcome::kAccepted) {
      FixResult r;
      r.outcome = o;
      return r;
    }
    const GrayImage img = frame();
    return est_.estimate(img, exposure, prior);
  });
  std::future<FixResult> f = task.get_future();
  {
    std::lock_guard<std::mutex> lock(m_);
    q_.push_back(std::move(task));
  }
  cv_.notify_one();
  return f;
}

void FixWorker::loop() {
  for (;;) {
    std::packaged_task<FixResult()> task;
    {
      std::unique_lock<std::mutex> lock(m_);
      cv_.wait(lock, [this] { return stop_ || !q_.empty(); });
      if (q_.empty()) return;  // stop_ and nothing left
      task = std::move(q_.front());
      q_.pop_front();
    }
    task();
  }
}

}  // namespace magvis::vision
