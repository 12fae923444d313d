#include "gombf/core/progress.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>

namespace gombf {

namespace {
std::atomic<bool> g_interrupted{false};
void OnInterrupt(int) {
  if (g_interrupted.exchange(true)) std::_Exit(130);  // a second Ctrl-C stops at once
}
std::string FormatSeconds(double seconds) {
  if (!(seconds >= 0) || seconds > 1e7) return "--:--";
  const int s = static_cast<int>(seconds + 0.5);
  char buffer[32];
  if (s >= 3600)
    std::snprintf(buffer, sizeof buffer, "%d:%02d:%02d", s / 3600, (s / 60) % 60, s % 60);
  else
    std::snprintf(buffer, sizeof buffer, "%02d:%02d", s / 60, s % 60);
  return buffer;
}
}  // namespace

bool InterruptRequested() { return g_interrupted.load(std::memory_order_relaxed); }
// SIGTERM (kill, timeout, service managers) is a request to stop like Ctrl-C: finish the unit of work,
// close and rename the outputs, write the summary.
void InstallInterruptHandler() {
  std::signal(SIGINT, OnInterrupt);
  std::signal(SIGTERM, OnInterrupt);
}

Progress::Progress(std::string label, size_t total)
    : label_(std::move(label)),
      total_(total),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_),
      tty_(isatty(STDERR_FILENO)) {}

Progress::~Progress() { Finish(); }

void Progress::Advance(size_t count) {
  done_.fetch_add(count, std::memory_order_relaxed);
  const auto now = std::chrono::steady_clock::now();
  if (now - last_print_ < std::chrono::milliseconds(tty_ ? 100 : 2000)) return;
  std::unique_lock lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return;
  last_print_ = now;
  Print(false);
}

void Progress::Finish() {
  std::lock_guard lock(mutex_);
  if (finished_) return;
  finished_ = true;
  Print(true);
}

void Progress::Print(bool final) {
  const size_t done = done_.load();
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = elapsed > 0 ? done / elapsed : 0.0;
  const double eta = rate > 0 && total_ >= done ? (total_ - done) / rate : -1.0;
  const double fraction = total_ > 0 ? std::min(1.0, static_cast<double>(done) / total_) : 1.0;
  if (tty_) {
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(fraction * kWidth);
    std::string bar(filled, '#');
    bar.resize(kWidth, '.');
    std::fprintf(stderr, "\r%s [%s] %zu/%zu %.1f/s elapsed %s eta %s%s", label_.c_str(), bar.c_str(), done, total_,
                 rate, FormatSeconds(elapsed).c_str(), FormatSeconds(eta).c_str(), final ? "\n" : "   ");
    std::fflush(stderr);
  } else {
    const int decile = static_cast<int>(fraction * 10);
    if (!final && decile == last_logged_decile_) return;
    last_logged_decile_ = decile;
    spdlog::info("{}: {}/{} ({:.0f}%), {:.1f}/s, elapsed {}, eta {}", label_, done, total_, 100 * fraction, rate,
                 FormatSeconds(elapsed), FormatSeconds(eta));
  }
}

}  // namespace gombf
