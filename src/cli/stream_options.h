// `gombf track --vmc HOST[:PORT] --ifacialmocap HOST[:PORT]`: the live streams (tracking/vmc_stream.h,
// tracking/ifacialmocap_stream.h). A malformed HOST[:PORT] is refused while the command line is parsed
// (exit 105, like the numeric ranges); a host that does not resolve, before anything is loaded.
#pragma once

#include <CLI/CLI.hpp>

#include <memory>
#include <string>
#include <vector>

#include "gombf/tracking/frame_sink.h"
#include "gombf/tracking/vmc_stream.h"

namespace gombf::cli {

struct StreamArgs {
  std::string vmc;           // empty: no VMC stream
  std::string ifacialmocap;  // empty: no iFacialMocap stream
  int vmc_max_bundle_bytes = VmcStreamOptions{}.max_bundle_bytes;
};

void AddStreamOptions(CLI::App* command, StreamArgs& args);

// Fails naming the option unless every requested destination resolves (call before slow loading).
void CheckStreamDestinations(const StreamArgs& args);

// The requested streams for a model with these expression names (empty when none is asked for).
std::vector<std::unique_ptr<FrameSink>> MakeStreams(const StreamArgs& args,
                                                    const std::vector<std::string>& model_expression_names);

}  // namespace gombf::cli
