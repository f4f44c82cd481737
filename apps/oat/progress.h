#pragma once
// Progress on stderr for the commands that run longer than a couple of seconds: redrawn in
// place on a terminal, and in a log (stderr not a terminal) a line at least every 10 s, so
// that a job's log says it is alive (docs/architecture.md §3, "Progress").

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

namespace oat::cli {

/// m:ss of a duration in seconds.
inline std::string Clock(double seconds) {
  const long s = std::lround(std::max(0.0, seconds));
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%ld:%02ld", s / 60, s % 60);
  return buffer;
}

/// When to print: on a terminal at most every 0.1 s (redrawn in place), in a log every 10 s;
/// `Due(true)` forces a line (a milestone).
class ProgressClock {
 public:
  ProgressClock() : start_(Now()), last_(start_), tty_(isatty(STDERR_FILENO) != 0) {}
  bool tty() const { return tty_; }
  double elapsed() const { return Seconds(Now() - start_); }
  bool Due(bool milestone = false) {
    const auto now = Now();
    const double since = Seconds(now - last_);
    if (!(milestone || since >= (tty_ ? 0.1 : 10.0))) return false;
    last_ = now;
    return true;
  }
  /// Prints `line`: in place on a terminal, else as its own line.
  void Print(const std::string& line) {
    printed_ = true;
    if (tty_) {
      std::fprintf(stderr, "\r%s \033[K", line.c_str());
    } else {
      std::fprintf(stderr, "%s\n", line.c_str());
    }
    std::fflush(stderr);
  }
  /// Ends a terminal's in-place line, if one was printed.
  void Finish() {
    if (tty_ && printed_) std::fprintf(stderr, "\n");
    printed_ = false;
  }

 private:
  static std::chrono::steady_clock::time_point Now() { return std::chrono::steady_clock::now(); }
  static double Seconds(std::chrono::steady_clock::duration d) {
    return std::chrono::duration<double>(d).count();
  }
  std::chrono::steady_clock::time_point start_, last_;
  bool tty_;
  bool printed_ = false;
};

}  // namespace oat::cli
