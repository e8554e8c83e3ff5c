#pragma once

#include <iosfwd>
#include <optional>
#include <string>

namespace drc::cli {

/// When a long experiment (`drc experiment table1`, `small-samples`,
/// `figures`) reports how far it is, and what the line says. Pure: the
/// caller passes the time, in seconds on any clock that does not go back,
/// so tests drive it with a clock of their own.
///
/// On a terminal a person is waiting: a line at least every
/// `terminal_interval_seconds` (and at the last run). Into a file or a pipe
/// (a CI log): a line at each tenth of the work and at the last run, so a
/// 600-run table writes about ten lines whatever its speed.
class ProgressMeter {
 public:
  struct Options {
    bool terminal = false;                 ///< stderr is a terminal
    double terminal_interval_seconds = 2;  ///< > 0
    int log_steps = 10;                    ///< lines per job when not a terminal, >= 1
  };

  /// A job of `total_runs` (>= 1) closed-loop runs that started at `start_seconds`.
  ProgressMeter(int total_runs, double start_seconds, Options options);

  /// Call after each run: `done_runs` of the total are finished at
  /// `now_seconds`. Returns the line to print (no newline), or nothing when
  /// the policy says to stay quiet. `context` names what is running now
  /// (for example "kernel lambda 0.1 eps 0.1 N 34: 37/100 runs").
  std::optional<std::string> Update(const std::string& context, int done_runs, double now_seconds);

 private:
  int total_runs_;
  double start_seconds_;
  Options options_;
  double last_line_seconds_;
  int next_log_step_ = 1;  // the next tenth (of log_steps) that earns a line
};

/// "<context>; 237/600 runs, 2:05 elapsed, about 3:20 left": elapsed time
/// and the rest estimated at the mean pace so far (runs of different
/// methods differ in cost, so it is an estimate). `done_runs` in
/// [0, total_runs]; with none done the rest is unknown and not shown.
std::string FormatProgress(const std::string& context, int done_runs, int total_runs, double elapsed_seconds);

/// True when `stream` is std::cerr and the process's stderr is a terminal
/// (any other stream, a string stream in a test for one, is not).
bool IsTerminal(const std::ostream& stream);

/// Seconds on the monotonic clock, for ProgressMeter.
double MonotonicSeconds();

/// Seconds as "M:SS", or "H:MM:SS" from an hour on; negative counts as 0.
std::string FormatDuration(double seconds);

}  // namespace drc::cli
