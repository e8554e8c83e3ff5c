#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

namespace drc::cli {

/// What `drc experiment figures` computes. Exposed (rather than hidden behind
/// the command line) so that tests can shrink the grid: every Kernel DRC
/// step is a fresh solve and the full default grid takes minutes.
struct FiguresOptions {
  std::string out_dir;  ///< created if missing; all files go here
  int runs = 5;
  int steps = 20;       ///< T
  std::uint64_t seed = 1;
  /// Figure 2(d): Kernel DRC at each of these radii, plus the scenario method,
  /// all at `trajectory_lambda`, so the effect of eps alone is visible.
  std::vector<double> trajectory_epsilons = {0.05, 0.1, 0.2};
  double trajectory_lambda = 0.1;
  /// How many runs per method the trajectory plot draws (the CSV has all).
  int plotted_runs = 3;
  /// The appendix grid, for Kernel DRC and gradient regularization.
  std::vector<double> grid_lambdas = {0, 0.05, 0.1};
  std::vector<double> grid_epsilons = {0.05, 0.1, 0.2};
  /// The renderer; a name is looked up on PATH. Overridable so the
  /// missing-gnuplot path can be tested on machines that have it.
  std::string gnuplot = "gnuplot";
};

/// Runs the experiments of `options`, writes trajectories.csv and
/// satisfaction_grid.csv into out_dir and renders trajectories.png and
/// satisfaction_grid.png with gnuplot. The files written are listed on
/// `output`, one per line, even on failure, so a caller can still use the
/// CSVs when gnuplot is missing (exit kExitFailure). Progress goes to `error`.
int WriteFigures(const FiguresOptions& options, std::ostream& output, std::ostream& error);

/// `drc experiment figures --out DIR [--runs R] [--seed S] [--steps T]`:
/// `arguments` starts after "figures". Returns the process exit code.
int RunFiguresCommand(const std::vector<std::string>& arguments, std::ostream& output, std::ostream& error);

}  // namespace drc::cli
