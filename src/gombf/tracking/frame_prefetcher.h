// Decodes frames on a thread of its own while the caller tracks the previous ones: on 2 cores the
// decoder (~1–2 ms per 640×480 frame) overlaps with the regression instead of adding to it.
//
// Frames come out in source order. An error the source throws (a truncated video, a camera that
// stops) is re-thrown by Next() at the position where it happened, after the frames before it, so a
// caller handles it exactly as if it had read the source itself.
#pragma once

#include <condition_variable>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <thread>

#include "gombf/io/frame_source.h"

namespace gombf {

class FramePrefetcher {
 public:
  // `capacity` frames are decoded ahead at most (1 for a live camera keeps the latency at one frame).
  explicit FramePrefetcher(FrameSource& source, int capacity = 4);
  ~FramePrefetcher();  // stops the decoder thread (frames not taken are dropped)
  FramePrefetcher(const FramePrefetcher&) = delete;
  FramePrefetcher& operator=(const FramePrefetcher&) = delete;

  // Next frame in order; false at the regular end; throws what the source threw.
  bool Next(Frame& frame);
  // Seconds the decoder thread spent inside FrameSource::Next, and frames it produced.
  double decode_seconds() const;
  double decode_cpu_seconds() const;  // CPU time of the decoder thread
  int64_t decoded_frames() const;

 private:
  void Run();
  FrameSource& source_;
  const size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Frame> queue_;
  bool finished_ = false;  // the source ended or threw
  bool stopping_ = false;  // the consumer is gone
  std::exception_ptr error_;
  double decode_seconds_ = 0;
  double decode_cpu_seconds_ = 0;
  int64_t decoded_ = 0;
  std::thread thread_;
};

}  // namespace gombf
