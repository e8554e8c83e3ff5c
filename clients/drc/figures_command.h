#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "common/status.h"
#include "solvers/learning/svm_training.h"

namespace drc::cli {

/// What `drc experiment figures` computes: the paper's Figure 2 (a)-(d) and
/// the appendix grid. Exposed (rather than hidden behind the command line)
/// so that tests can shrink it: every Kernel DRC step is a fresh solve and
/// the full default set takes about a minute.
///
/// Every closed loop starts from BuildPaperClosedLoop (double integrator,
/// x0 = (10, 0), horizon 10, |u| <= 10) and shares `runs`, `steps` and
/// `seed`, so all methods of a panel see the same noise (common random
/// numbers). Series are drawn orange for the scenario method and black for
/// Kernel DRC (or, in (b), the rkhs_norm tightening), realized states solid
/// and nominal states dashed, as in the paper.
struct FiguresOptions {
  std::string out_dir;  ///< created if missing; all files go here
  int runs = 5;         ///< closed-loop runs per method and setting
  int steps = 20;       ///< T, closed-loop steps per run
  std::uint64_t seed = 1;
  /// How many runs per method the trajectory plots draw (the CSVs have all).
  int plotted_runs = 3;

  /// Figure 2(a): C_lin = |x2 + xi2| - 3 as two linear constraints, the
  /// scenario method against Kernel DRC of this MMD radius, at
  /// `trajectory_lambda`. Linear constraints tighten in closed form, so this
  /// panel is cheap at any radius.
  double linear_epsilon = 0.1;

  /// Figure 2(b): the SVM learned by TrainSvmConstraint on
  /// ArtificialSvmDataset(svm_dataset), at `trajectory_lambda`: the scenario
  /// method against rkhs_norm of radius `svm_epsilon` (the tightening
  /// svm_epsilon * ||C||_H, in the units of the decision function), and
  /// against Kernel DRC of radius `svm_kernel_epsilon` unless that is 0.
  double svm_epsilon = 0.05;
  double svm_kernel_epsilon = 0.1;
  SvmTrainingOptions svm_training;
  ArtificialSvmDatasetOptions svm_dataset;
  /// Points per axis of the grid of C values the SVM's zero contour is drawn
  /// from (figure2b_svm_grid.csv), in [2, 1000].
  int svm_grid_points = 121;

  /// Figure 2(c): no distribution shift (lambda = 0), few scenarios, larger
  /// noise (the paper's caption: 0.2 I), C_exp; the scenario method against
  /// Kernel DRC at the Lemma 1 radius MmdBallRadius(small_sample_count,
  /// small_sample_alpha, 1). alpha = 0.15 matches the paper's beta = 0.15
  /// confidence of the scenario count; with N = 5 the radius is 1.32.
  int small_sample_count = 5;
  double small_sample_alpha = 0.15;
  double small_sample_noise_variance = 0.2;

  /// Figure 2(d): Kernel DRC at each of these radii, plus the scenario method,
  /// all at `trajectory_lambda`, so the effect of eps alone is visible.
  std::vector<double> trajectory_epsilons = {0.05, 0.1, 0.2};
  /// The model mismatch of figures (a), (b) and (d).
  double trajectory_lambda = 0.1;
  /// The appendix grid, for Kernel DRC and gradient regularization.
  std::vector<double> grid_lambdas = {0, 0.05, 0.1};
  std::vector<double> grid_epsilons = {0.05, 0.1, 0.2};
  /// The renderer; a name is looked up on PATH. Overridable so the
  /// missing-gnuplot path can be tested on machines that have it.
  std::string gnuplot = "gnuplot";

  /// Ok when every number above is in its range (checked before anything
  /// runs); otherwise kInvalidArgument at "/<field>" with a message fit
  /// for the command line.
  Status Validate() const;
};

/// Runs the experiments of `options` and writes into out_dir:
///   figure2a_linear.csv, figure2a_tightening.csv  -> figure2a_linear.png
///   figure2b_svm.csv, figure2b_svm_grid.csv, figure2b_svm_dataset.csv
///                                                 -> figure2b_svm.png
///   figure2c_small_samples.csv, figure2c_tightening.csv
///                                                 -> figure2c_small_samples.png
///   trajectories.csv                              -> figure2d_kernel.png
///   satisfaction_grid.csv                         -> satisfaction_grid.png
///   figure2_summary.csv (satisfaction and cost of every series of (a)-(d)),
///   figures.gp (the gnuplot script) and gnuplot.log.
/// The PNGs are rendered with gnuplot. The files written are listed on
/// `output`, one per line, even on failure, so a caller can still use the
/// CSVs when gnuplot is missing (exit kExitFailure). Bad options exit
/// kExitBadInput; a failed experiment kExitFailure. Progress goes to
/// `error`: a line every 2 s when it is a terminal, else at each tenth of
/// the runs (ProgressMeter). The work is split by idea: figure_series.h
/// runs the closed loops, figure_tightening.h computes the bands,
/// figure_csv.h writes the CSVs, figure_plots.h the gnuplot script, and
/// gnuplot_process.h renders it.
int WriteFigures(const FiguresOptions& options, std::ostream& output, std::ostream& error);

/// `drc experiment figures --out DIR [--runs R] [--seed S] [--steps T]`:
/// `arguments` starts after "figures". Returns the process exit code.
int RunFiguresCommand(const std::vector<std::string>& arguments, std::ostream& output, std::ostream& error);

}  // namespace drc::cli
