// Progress of a batch of independent jobs on stderr (sweep cases, mobility
// courses): a bar with the rate and the time left on a terminal, one line per
// finished job otherwise.
#pragma once

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>

class Progress {
 public:
  /// `unit`: what a job is called in the bar's rate ("cases", "courses").
  Progress(std::size_t total, std::size_t already, std::string unit)
      : total_(total), done_(already), start_done_(already), unit_(std::move(unit)),
        tty_(isatty(fileno(stderr)) != 0), t0_(std::chrono::steady_clock::now()) {}
  /// One finished job, `ok` or failed; off a terminal the line is
  /// "<what> (<done>/<total>) <how>".
  void update(bool ok, const std::string& what, const std::string& how) {
    ++done_;
    failed_ += !ok;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    const double rate = static_cast<double>(done_ - start_done_) / std::max(elapsed, 1e-9);
    const double left = static_cast<double>(total_ - done_) / std::max(rate, 1e-9);
    if (tty_) {
      constexpr int kWidth = 30;
      const int filled = static_cast<int>(kWidth * static_cast<double>(done_) / static_cast<double>(total_));
      std::fprintf(stderr, "\r%zu/%zu [%s%s] %.2f %s/s, %.0f s left%s   ", done_, total_,
                   std::string(filled, '#').c_str(), std::string(kWidth - filled, '.').c_str(), rate, unit_.c_str(),
                   left, failed_ ? (", " + std::to_string(failed_) + " failed").c_str() : "");
      if (done_ == total_) std::fputc('\n', stderr);
    } else {
      std::fprintf(stderr, "%s (%zu/%zu) %s\n", what.c_str(), done_, total_, how.c_str());
    }
  }
  std::size_t failed() const { return failed_; }

 private:
  std::size_t total_, done_, start_done_, failed_ = 0;
  std::string unit_;
  bool tty_;
  std::chrono::steady_clock::time_point t0_;
};
