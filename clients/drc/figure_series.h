#pragma once

#include <cstdint>
#include <iosfwd>
#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <vector>

#include "clients/drc/figures_command.h"
#include "clients/drc/progress_meter.h"
#include "common/status.h"
#include "solvers/mpc/closed_loop.h"
#include "solvers/mpc/paper_experiment.h"

namespace drc::cli {

/// One closed-loop setting of a figure: what the legend and the CSVs say
/// about it, and every run it produced.
struct FigureSeries {
  std::string method;  ///< RobustMethodName of its constraints' method
  double epsilon = 0;  ///< the method's radius (0 for the scenario method)
  double lambda = 0;   ///< the plant's model mismatch
  int scenario_count = 0;
  double noise_variance = 0;
  ClosedLoopResult result;
  std::vector<ClosedLoopRun> runs;  ///< all `options.runs`, in order
};

/// The paper's closed loop (BuildPaperClosedLoop of `experiment` with the
/// runs, steps and seed of `options`) with `method` of radius `epsilon` on
/// every constraint of `constraints`, or on C_exp when that is empty.
/// Fails only on invalid numbers.
StatusOr<ClosedLoopSpec> FigureClosedLoop(const FiguresOptions& options, PaperExperiment experiment,
                                          RobustMethodKind method, double epsilon,
                                          const std::vector<std::shared_ptr<const UncertainConstraint>>& constraints);

/// How many closed-loop runs WriteFigures does for `options` (the progress
/// meter's total): every series of (a)-(c), and each distinct
/// (method, epsilon, lambda) of (d) and the appendix grid once.
int FigureRunCount(const FiguresOptions& options);

/// Runs the figures' closed loops, reports progress on `error` (one
/// ProgressMeter over the whole job), and keeps the C_exp settings of (d)
/// and the appendix grid so that a setting both use is solved once (common
/// random numbers make the two equal). Not thread-safe.
class FigureRunner {
 public:
  /// `total_runs` as FigureRunCount; `error` must outlive the runner.
  FigureRunner(const FiguresOptions& options, int total_runs, std::ostream& error);

  /// Runs `spec` (built by FigureClosedLoop) as series `figure` ("2a"...).
  StatusOr<FigureSeries> Run(const ClosedLoopSpec& spec, const std::string& figure, RobustMethodKind method,
                             double epsilon, double noise_variance);

  /// The C_exp loop of the paper's default experiment at `lambda` with
  /// `method` of radius `epsilon`, run on first use; the pointer stays
  /// valid for the runner's lifetime.
  StatusOr<const FigureSeries*> Shared(RobustMethodKind method, double epsilon, double lambda);

 private:
  StatusOr<FigureSeries> Evaluate(const ClosedLoopSpec& spec, const std::string& context, RobustMethodKind method,
                                  double epsilon, double noise_variance);

  const FiguresOptions& options_;
  std::ostream& error_;
  ProgressMeter meter_;
  int runs_done_ = 0;
  std::map<std::tuple<RobustMethodKind, double, double>, FigureSeries> shared_;
};

}  // namespace drc::cli
