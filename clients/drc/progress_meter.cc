#include "clients/drc/progress_meter.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>

namespace drc::cli {

ProgressMeter::ProgressMeter(int total_runs, double start_seconds, Options options)
    : total_runs_(std::max(total_runs, 1)),
      start_seconds_(start_seconds),
      options_(options),
      last_line_seconds_(start_seconds) {
  options_.log_steps = std::max(options_.log_steps, 1);
}

std::optional<std::string> ProgressMeter::Update(const std::string& context, int done_runs, double now_seconds) {
  const bool finished = done_runs >= total_runs_;
  bool due = finished;
  if (options_.terminal) {
    due = due || now_seconds - last_line_seconds_ >= options_.terminal_interval_seconds;
  } else {
    // The first tenth whose run count `done_runs` has reached, skipping any
    // tenths a single update jumped over so each earns at most one line.
    const auto reached = [&](int step) {
      return static_cast<long long>(done_runs) * options_.log_steps >= static_cast<long long>(step) * total_runs_;
    };
    if (reached(next_log_step_)) {
      due = true;
      while (next_log_step_ <= options_.log_steps && reached(next_log_step_)) ++next_log_step_;
    }
  }
  if (!due) return std::nullopt;
  last_line_seconds_ = now_seconds;
  return FormatProgress(context, std::min(done_runs, total_runs_), total_runs_, now_seconds - start_seconds_);
}

bool IsTerminal(const std::ostream& stream) { return &stream == &std::cerr && isatty(STDERR_FILENO) == 1; }

double MonotonicSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string FormatDuration(double seconds) {
  const long long total = std::isfinite(seconds) && seconds > 0 ? std::llround(seconds) : 0;
  char text[48];
  if (total >= 3600) {
    std::snprintf(text, sizeof text, "%lld:%02lld:%02lld", total / 3600, total / 60 % 60, total % 60);
  } else {
    std::snprintf(text, sizeof text, "%lld:%02lld", total / 60, total % 60);
  }
  return text;
}

std::string FormatProgress(const std::string& context, int done_runs, int total_runs, double elapsed_seconds) {
  std::string line = context + "; " + std::to_string(done_runs) + "/" + std::to_string(total_runs) + " runs, " +
                     FormatDuration(elapsed_seconds) + " elapsed";
  if (done_runs >= total_runs) return line + ", done";
  if (done_runs > 0) {
    const double rest = elapsed_seconds / done_runs * (total_runs - done_runs);
    line += ", about " + FormatDuration(rest) + " left";
  }
  return line;
}

}  // namespace drc::cli
