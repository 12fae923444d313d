// A consumer of every frame's result besides the files: the live streams (vmc_stream.h,
// ifacialmocap_stream.h) or anything a program embedding the library wants to feed. RunTrackSession
// hands each sink the same FrameResult the outputs write (after any smoothing or calibration step), in
// input order, on the tracking thread, right after the frame's files are written.
#pragma once

#include <nlohmann/json.hpp>

#include <string>

#include "gombf/tracking/frame_result.h"

namespace gombf {

class FrameSink {
 public:
  virtual ~FrameSink() = default;
  // Called once per frame read, tracked or not (`result.success` says which). Must not block for long:
  // the next frame waits for it. A sink that cannot deliver (a network error) counts it and goes on.
  virtual void Consume(const FrameResult& result) = 0;
  // What the sink did, for summary.json's "streams" list (empty: nothing to report).
  virtual nlohmann::json Summary() const { return {}; }
};

}  // namespace gombf
