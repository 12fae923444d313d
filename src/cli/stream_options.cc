#include "cli/stream_options.h"

#include "cli/option_ranges.h"
#include "gombf/core/error.h"
#include "gombf/tracking/ifacialmocap_stream.h"
#include "gombf/tracking/stream_destination.h"
#include "gombf/tracking/vmc_stream.h"

namespace gombf::cli {
namespace {

// A CLI11 check: the text parses as HOST[:PORT] (CLI11 puts the option's name in front of the message).
CLI::Validator HostPort(int default_port) {
  return CLI::Validator(
      [default_port](std::string& text) -> std::string {
        try {
          ParseUdpDestination(text, default_port, "");
        } catch (const Error& e) {
          std::string message = e.what();
          return message.rfind(": ", 0) == 0 ? message.substr(2) : message;  // drop the empty option name
        }
        return {};
      },
      "HOST[:PORT]");
}

}  // namespace

void AddStreamOptions(CLI::App* command, StreamArgs& args) {
  command
      ->add_option("--vmc", args.vmc,
                   fmt::format("Stream every frame to a VMC protocol receiver (VSeeFace, Warudo, VNyan, EVMC4U, ...) "
                               "over OSC/UDP; PORT defaults to {}",
                               kVmcDefaultPort))
      ->check(HostPort(kVmcDefaultPort));
  command
      ->add_option("--vmc-max-bundle", args.vmc_max_bundle_bytes,
                   "Largest VMC bundle (UDP payload) in bytes; 1472 fills one Ethernet frame unfragmented")
      ->capture_default_str()
      ->check(IntegerIn(256, 65507));
  command
      ->add_option("--ifacialmocap", args.ifacialmocap,
                   fmt::format("Stream every tracked frame in the iFacialMocap text format over UDP (VSeeFace, "
                               "VMagicMirror); PORT defaults to {}",
                               kIFacialMocapDefaultPort))
      ->check(HostPort(kIFacialMocapDefaultPort));
}

void CheckStreamDestinations(const StreamArgs& args) {
  if (!args.vmc.empty()) {
    const VmcStreamOptions options{.destination = args.vmc, .max_bundle_bytes = args.vmc_max_bundle_bytes};
    options.Validate();
    CheckUdpDestinationResolves(options.Destination(), "--vmc");
  }
  if (!args.ifacialmocap.empty()) {
    const IFacialMocapStreamOptions options{.destination = args.ifacialmocap};
    options.Validate();
    CheckUdpDestinationResolves(options.Destination(), "--ifacialmocap");
  }
}

std::vector<std::unique_ptr<FrameSink>> MakeStreams(const StreamArgs& args,
                                                    const std::vector<std::string>& model_expression_names) {
  std::vector<std::unique_ptr<FrameSink>> streams;
  if (!args.vmc.empty())
    streams.push_back(std::make_unique<VmcStream>(
        VmcStreamOptions{.destination = args.vmc, .max_bundle_bytes = args.vmc_max_bundle_bytes},
        model_expression_names));
  if (!args.ifacialmocap.empty())
    streams.push_back(std::make_unique<IFacialMocapStream>(IFacialMocapStreamOptions{.destination = args.ifacialmocap},
                                                           model_expression_names));
  return streams;
}

}  // namespace gombf::cli
