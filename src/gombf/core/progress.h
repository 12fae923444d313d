// Progress for long work: a bar with rate and ETA on a terminal, plain log lines otherwise.
// Thread-safe: Advance() may be called from OpenMP workers.
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

namespace gombf {

class Progress {
 public:
  Progress(std::string label, size_t total);
  ~Progress();
  void Advance(size_t count = 1);
  // Ends the bar (prints the final state and a newline on a terminal).
  void Finish();

 private:
  void Print(bool final);
  std::string label_;
  size_t total_;
  std::atomic<size_t> done_{0};
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_print_;
  std::mutex mutex_;
  bool tty_;
  bool finished_ = false;
  int last_logged_decile_ = -1;
};

// Set by SIGINT or SIGTERM: long loops check it between finished units of work and stop cleanly (a second
// signal ends the process at once, exit 130).
bool InterruptRequested();
void InstallInterruptHandler();

}  // namespace gombf
