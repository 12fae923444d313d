// Range checks for numeric command-line options. Every numeric option of every command carries one of
// these validators (`->check(IntegerIn(1, 1000))`), so an out-of-range, non-finite or malformed value fails
// while the command line is parsed — before any work starts — with one message naming the option, the value
// and the range, e.g. "--threads: 100000 is not in [0, 256]" (CLI11 puts the option's name in front), and
// CLI11's validation exit code (105). Values are never silently replaced by defaults: an option whose 0 or
// -1 means something says so in its help, and its range admits it.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace gombf::cli {

// The largest --threads any command accepts. A fixed bound (not a multiple of this machine's cores), so a
// command line valid on one machine is valid on all; far above any useful count, far below the counts that
// exhaust thread stacks (100,000 OpenMP threads crashed `train` and hung `synth video`).
inline constexpr int kMaxThreads = 256;

// An integer in [lo, hi] (no fraction, no exponent, nothing after the digits).
CLI::Validator IntegerIn(long long lo, long long hi);

// `special` (a value that means something, e.g. -1: all) or an integer in [lo, hi].
CLI::Validator IntegerInOr(long long special, long long lo, long long hi);

// One of the integers `allowed` (e.g. --points 66 or 68).
CLI::Validator IntegerOneOf(std::vector<long long> allowed);

// A finite number in [lo, hi]; NaN and ±inf are refused.
CLI::Validator NumberIn(double lo, double hi);

// A finite number in (0, hi].
CLI::Validator PositiveUpTo(double hi);

// A seed: any integer in [0, 2^64 - 1].
CLI::Validator Seed();

// A comma-separated list whose every item is a finite number in [lo, hi] (or (lo, hi] if `open_low`), and
// of `min_items`..`max_items` items (e.g. "55,85" for a range: 2..2).
CLI::Validator NumberListIn(double lo, double hi, bool open_low = false, int min_items = 1, int max_items = 1000);

// A comma-separated list of integers in [lo, hi].
CLI::Validator IntegerListIn(long long lo, long long hi, int min_items = 1, int max_items = 1000);

// "WIDTHxHEIGHT" with both sides integers in [lo, hi].
CLI::Validator SizeIn(int lo, int hi);

// --threads bound onto `threads`: an integer in [0, kMaxThreads], 0 meaning all cores.
CLI::Option* AddThreadsOption(CLI::App* command, int& threads,
                              const std::string& description = "Worker threads (0: all cores)");

// The thread count a requested --threads value stands for: 0 → the machine's hardware threads; always
// in [1, kMaxThreads].
int ResolveThreads(int requested);

}  // namespace gombf::cli
