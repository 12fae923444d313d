#include "gombf/tracking/frame_prefetcher.h"

#include "gombf/core/error.h"
#include "gombf/core/stopwatch.h"
#include "gombf/tracking/frame_result.h"

namespace gombf {

FramePrefetcher::FramePrefetcher(FrameSource& source, int capacity)
    : source_(source), capacity_(static_cast<size_t>(std::max(1, capacity))) {
  thread_ = std::thread([this] { Run(); });
}

FramePrefetcher::~FramePrefetcher() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  // The decoder finishes at most the frame it is decoding.
  if (thread_.joinable()) thread_.join();
}

void FramePrefetcher::Run() {
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      changed_.wait(lock, [this] { return stopping_ || queue_.size() < capacity_; });
      if (stopping_) return;
    }
    Frame frame;
    bool got = false;
    std::exception_ptr error;
    const Stopwatch clock;
    const double cpu_start = ThreadCpuSeconds();
    try {
      got = source_.Next(frame);
    } catch (...) {
      error = std::current_exception();
    }
    const double seconds = clock.WallSeconds();
    const double cpu_seconds = ThreadCpuSeconds() - cpu_start;
    {
      std::lock_guard lock(mutex_);
      decode_seconds_ += seconds;
      decode_cpu_seconds_ += cpu_seconds;
      if (got) {
        ++decoded_;
        queue_.push_back(std::move(frame));
      } else {
        finished_ = true;
        error_ = error;
      }
    }
    changed_.notify_all();
    if (!got) return;
  }
}

bool FramePrefetcher::Next(Frame& frame) {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [this] { return !queue_.empty() || finished_; });
  if (!queue_.empty()) {
    frame = std::move(queue_.front());
    queue_.pop_front();
    lock.unlock();
    changed_.notify_all();
    return true;
  }
  if (error_) std::rethrow_exception(error_);
  return false;
}

double FramePrefetcher::decode_seconds() const {
  std::lock_guard lock(mutex_);
  return decode_seconds_;
}

double FramePrefetcher::decode_cpu_seconds() const {
  std::lock_guard lock(mutex_);
  return decode_cpu_seconds_;
}

int64_t FramePrefetcher::decoded_frames() const {
  std::lock_guard lock(mutex_);
  return decoded_;
}

}  // namespace gombf
