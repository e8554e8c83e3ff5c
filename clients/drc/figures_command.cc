#include "clients/drc/figures_command.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <utility>

#include "clients/drc/drc_command.h"
#include "clients/drc/figure_csv.h"
#include "clients/drc/figure_plots.h"
#include "clients/drc/figure_series.h"
#include "clients/drc/figure_tightening.h"
#include "clients/drc/gnuplot_process.h"
#include "common/command_line.h"
#include "solvers/constraints/linear_constraint.h"
#include "solvers/constraints/svm_constraint.h"
#include "solvers/kernel/gaussian_kernel.h"
#include "solvers/mpc/paper_experiment.h"

namespace drc::cli {
namespace {

namespace fs = std::filesystem;


// A failure of WriteFigures: the line it prints after "drc: ".
Status Failure(const std::string& line) { return Status(StatusCode::kInternal, line); }
Status Failure(const Status& status) { return Failure(status.ToString()); }

// What the figures share while they are computed and written: the runner
// (progress, the shared C_exp settings), the files, what the script draws,
// and the rows of figure2_summary.csv. Series live here so the pointers in
// `plot` and `summary` stay valid until the script is written.
struct FiguresJob {
  FiguresJob(const FiguresOptions& options, std::ostream& output, std::ostream& error)
      : options(options), dir(options.out_dir), output(output), error(error),
        runner(options, FigureRunCount(options), error) {}

  // Lists a written file on `output`; a failure names it.
  Status Written(const fs::path& path, bool ok) {
    if (!ok) return Failure("cannot write " + path.string());
    output << path.string() << "\n";
    return Status();
  }

  const FiguresOptions& options;
  const fs::path dir;
  std::ostream& output;
  std::ostream& error;
  FigureRunner runner;
  FigureFiles files;
  FigurePlotData plot;
  std::vector<FigureSeries> linear, svm, small;
  std::vector<std::pair<std::string, const FigureSeries*>> summary;
  // The model mismatch of figures (a), (b) and (d).
  PaperExperiment mismatched;
};

std::vector<const FigureSeries*> Pointers(const std::vector<FigureSeries>& series) {
  std::vector<const FigureSeries*> pointers;
  for (const FigureSeries& one : series) pointers.push_back(&one);
  return pointers;
}

// Runs (method, epsilon) pairs of `experiment` on `constraints` (C_exp when
// empty) as the series of `figure`; the last spec goes to `last_spec`.
Status RunFigureSeries(FiguresJob& job, const std::string& figure, const PaperExperiment& experiment,
                       const std::vector<std::pair<RobustMethodKind, double>>& methods,
                       const std::vector<std::shared_ptr<const UncertainConstraint>>& constraints,
                       std::vector<FigureSeries>* series, ClosedLoopSpec* last_spec) {
  for (auto [method, epsilon] : methods) {
    StatusOr<ClosedLoopSpec> spec = FigureClosedLoop(job.options, experiment, method, epsilon, constraints);
    if (!spec.ok()) return Failure(spec.status());
    StatusOr<FigureSeries> one = job.runner.Run(*spec, figure, method, epsilon, experiment.noise_variance);
    if (!one.ok()) return Failure(one.status());
    series->push_back(std::move(*one));
    if (last_spec != nullptr) *last_spec = std::move(*spec);
  }
  return Status();
}

// Figure 2(a): C_lin = |x2 + xi2| - 3 as x2 + xi2 - 3 <= 0 and
// -x2 - xi2 - 3 <= 0, the scenario method against Kernel DRC, with bands.
Status LinearFigure(FiguresJob& job) {
  StatusOr<std::unique_ptr<LinearConstraint>> upper =
      LinearConstraint::Create(Eigen::Vector2d(0, 1), Eigen::Vector2d(0, 1), 3);
  StatusOr<std::unique_ptr<LinearConstraint>> lower =
      LinearConstraint::Create(Eigen::Vector2d(0, -1), Eigen::Vector2d(0, -1), 3);
  if (!upper.ok() || !lower.ok()) return Failure("cannot build C_lin");
  const std::vector<std::shared_ptr<const UncertainConstraint>> linear = {std::move(*upper), std::move(*lower)};
  ClosedLoopSpec spec;
  Status run = RunFigureSeries(job, "2a", job.mismatched,
                               {{RobustMethodKind::kScenario, 0.0}, {RobustMethodKind::kKernel, job.options.linear_epsilon}},
                               linear, &job.linear, &spec);
  if (!run.ok()) return run;
  job.files.linear_csv = job.dir / "figure2a_linear.csv";
  Status written = job.Written(job.files.linear_csv, WriteTrajectoryCsv(job.files.linear_csv, "series", Pointers(job.linear)));
  if (!written.ok()) return written;
  for (const FigureSeries& series : job.linear) job.summary.push_back({"2a", &series});
  StatusOr<ErrorScenarios> scenarios = RepresentativeScenarios(spec, job.options.seed);
  if (!scenarios.ok()) return Failure(scenarios.status());
  StatusOr<std::vector<LinearBand>> bands =
      LinearTighteningBands(linear, *scenarios, job.options.steps, job.options.linear_epsilon);
  if (!bands.ok()) return Failure(bands.status());
  job.files.linear_tightening = job.dir / "figure2a_tightening.csv";
  return job.Written(job.files.linear_tightening, WriteLinearBandsCsv(job.files.linear_tightening, *bands));
}

// Figure 2(b): the SVM learned from the artificial data set, the scenario
// method against rkhs_norm and (unless its radius is 0) Kernel DRC.
Status SvmFigure(FiguresJob& job) {
  const FiguresOptions& options = job.options;
  StatusOr<SvmDataset> dataset = ArtificialSvmDataset(options.svm_dataset);
  if (!dataset.ok()) return Failure(dataset.status().WithFieldPrefix("/svm_dataset"));
  StatusOr<std::unique_ptr<SvmConstraint>> trained =
      TrainSvmConstraint(dataset->samples, dataset->labels, options.svm_training);
  if (!trained.ok()) return Failure(trained.status());
  const std::shared_ptr<const SvmConstraint> svm = std::move(*trained);
  job.error << "figures: 2b SVM trained on " << dataset->samples.rows() << " samples: "
            << svm->support_vectors().rows() << " support vectors, ||C||_H = " << svm->RkhsNorm() << "\n";
  std::vector<std::pair<RobustMethodKind, double>> methods = {{RobustMethodKind::kScenario, 0.0},
                                                              {RobustMethodKind::kRkhsNorm, options.svm_epsilon}};
  if (options.svm_kernel_epsilon > 0) methods.push_back({RobustMethodKind::kKernel, options.svm_kernel_epsilon});
  Status run = RunFigureSeries(job, "2b", job.mismatched, methods, {svm}, &job.svm, nullptr);
  if (!run.ok()) return run;
  FigureFiles& files = job.files;
  files.svm_csv = job.dir / "figure2b_svm.csv";
  Status written = job.Written(files.svm_csv, WriteTrajectoryCsv(files.svm_csv, "series", Pointers(job.svm)));
  if (!written.ok()) return written;
  for (const FigureSeries& series : job.svm) job.summary.push_back({"2b", &series});
  files.svm_grid = job.dir / "figure2b_svm_grid.csv";
  written = job.Written(files.svm_grid, WriteSvmGridCsv(files.svm_grid, *svm, options.svm_grid_points));
  if (!written.ok()) return written;
  files.svm_dataset = job.dir / "figure2b_svm_dataset.csv";
  written = job.Written(files.svm_dataset, WriteSvmDatasetCsv(files.svm_dataset, *dataset));
  if (!written.ok()) return written;
  job.plot.svm_support_vectors = static_cast<long>(svm->support_vectors().rows());
  job.plot.svm_rkhs_norm = svm->RkhsNorm();
  job.plot.rkhs_margin = options.svm_epsilon * svm->RkhsNorm();
  return Status();
}

// Figure 2(c): no shift, few scenarios, C_exp, Kernel DRC at the Lemma 1
// radius, with the band at the last closed-loop time.
Status SmallSampleFigure(FiguresJob& job) {
  const FiguresOptions& options = job.options;
  StatusOr<double> radius = MmdBallRadius(options.small_sample_count, options.small_sample_alpha, 1.0);
  if (!radius.ok()) return Failure(radius.status());
  job.plot.small_radius = *radius;
  PaperExperiment small = job.mismatched;
  small.lambda = 0;
  small.scenario_count = options.small_sample_count;
  small.noise_variance = options.small_sample_noise_variance;
  ClosedLoopSpec spec;
  Status run = RunFigureSeries(job, "2c", small, {{RobustMethodKind::kScenario, 0.0}, {RobustMethodKind::kKernel, *radius}},
                               {}, &job.small, &spec);
  if (!run.ok()) return run;
  job.files.small_csv = job.dir / "figure2c_small_samples.csv";
  Status written = job.Written(job.files.small_csv, WriteTrajectoryCsv(job.files.small_csv, "series", Pointers(job.small)));
  if (!written.ok()) return written;
  for (const FigureSeries& series : job.small) job.summary.push_back({"2c", &series});
  StatusOr<ErrorScenarios> scenarios = RepresentativeScenarios(spec, options.seed);
  if (!scenarios.ok()) return Failure(scenarios.status());
  const StateConstraint& exponential = spec.controller.constraints.front();
  constexpr int kBandPoints = 33;
  StatusOr<std::vector<ExponentialBand>> band =
      ExponentialTighteningBand(exponential.constraint, *scenarios, options.steps, exponential.method, kBandPoints);
  if (!band.ok()) return Failure(band.status());
  job.files.small_tightening = job.dir / "figure2c_tightening.csv";
  return job.Written(job.files.small_tightening, WriteExponentialBandCsv(job.files.small_tightening, *band));
}

// Figure 2(d) (Kernel DRC per radius and the scenario method, at the
// trajectory lambda) and the appendix grid (Kernel DRC and gradient
// regularization over lambda x eps); the runner solves a setting both use once.
Status KernelFigureAndGrid(FiguresJob& job) {
  const FiguresOptions& options = job.options;
  std::vector<std::pair<RobustMethodKind, double>> panels;
  for (double epsilon : options.trajectory_epsilons) panels.push_back({RobustMethodKind::kKernel, epsilon});
  panels.push_back({RobustMethodKind::kScenario, 0});
  for (auto [method, epsilon] : panels) {
    StatusOr<const FigureSeries*> series = job.runner.Shared(method, epsilon, options.trajectory_lambda);
    if (!series.ok()) return Failure(series.status());
    job.plot.kernel_panels.push_back(*series);
  }
  job.files.trajectories = job.dir / "trajectories.csv";
  Status written = job.Written(job.files.trajectories,
                               WriteTrajectoryCsv(job.files.trajectories, "panel", job.plot.kernel_panels));
  if (!written.ok()) return written;
  for (const FigureSeries* series : job.plot.kernel_panels) job.summary.push_back({"2d", series});

  std::vector<GridCell> cells;
  for (RobustMethodKind method : {RobustMethodKind::kKernel, RobustMethodKind::kGradient}) {
    job.plot.grid_methods.push_back(RobustMethodName(method));
    for (size_t l = 0; l < options.grid_lambdas.size(); ++l) {
      for (size_t e = 0; e < options.grid_epsilons.size(); ++e) {
        StatusOr<const FigureSeries*> series = job.runner.Shared(method, options.grid_epsilons[e], options.grid_lambdas[l]);
        if (!series.ok()) return Failure(series.status());
        job.plot.lowest_satisfaction = std::min(job.plot.lowest_satisfaction, (*series)->result.satisfaction);
        cells.push_back({*series, l, e});
      }
    }
  }
  job.files.grid = job.dir / "satisfaction_grid.csv";
  return job.Written(job.files.grid, WriteSatisfactionGridCsv(job.files.grid, cells));
}

// figure2_summary.csv, figures.gp, and the PNGs gnuplot renders from them.
Status SummaryScriptAndPngs(FiguresJob& job) {
  const fs::path summary = job.dir / "figure2_summary.csv";
  Status written = job.Written(summary, WriteSummaryCsv(summary, job.summary));
  if (!written.ok()) return written;
  FigureFiles& files = job.files;
  files.linear_png = job.dir / "figure2a_linear.png";
  files.svm_png = job.dir / "figure2b_svm.png";
  files.small_png = job.dir / "figure2c_small_samples.png";
  files.kernel_png = job.dir / "figure2d_kernel.png";
  files.grid_png = job.dir / "satisfaction_grid.png";
  job.plot.plotted_runs = std::min(job.options.plotted_runs, job.options.runs);
  job.plot.linear = Pointers(job.linear);
  job.plot.svm = Pointers(job.svm);
  job.plot.small = Pointers(job.small);
  const fs::path script = job.dir / "figures.gp";
  {
    std::ofstream gp(script);
    gp << FiguresScript(job.options, files, job.plot);
    written = job.Written(script, static_cast<bool>(gp));
    if (!written.ok()) return written;
  }
  const std::string& gnuplot = job.options.gnuplot;
  if (!FindProgram(gnuplot)) {
    return Failure(gnuplot + " not found on PATH; the CSVs and figures.gp are written but no PNGs (install gnuplot-nox)");
  }
  job.error << "figures: rendering with " << gnuplot << "\n";
  Status rendered = RunGnuplot(gnuplot, fs::absolute(script).string(), fs::absolute(job.dir / "gnuplot.log").string());
  if (!rendered.ok()) return Failure(rendered.message());
  for (const fs::path& png : {files.linear_png, files.svm_png, files.small_png, files.kernel_png, files.grid_png}) {
    job.output << png.string() << "\n";
  }
  return Status();
}

}  // namespace

Status FiguresOptions::Validate() const {
  auto bad = [](const std::string& field, const std::string& message) { return Status::Invalid(field, message); };
  if (out_dir.empty() || out_dir.find_first_of("\n\r") != std::string::npos) {
    return bad("/out_dir", "--out needs a directory name without newlines");
  }
  if (runs < 1 || steps < 1) return bad("/runs", "runs and steps must be at least 1");
  auto radius = [](double value) { return std::isfinite(value) && value >= 0; };
  if (!radius(linear_epsilon) || !(linear_epsilon > 0)) return bad("/linear_epsilon", "linear_epsilon must be > 0");
  if (!radius(svm_epsilon)) return bad("/svm_epsilon", "svm_epsilon must be finite and >= 0");
  if (!radius(svm_kernel_epsilon)) return bad("/svm_kernel_epsilon", "svm_kernel_epsilon must be finite and >= 0");
  if (svm_grid_points < 2 || svm_grid_points > 1000) return bad("/svm_grid_points", "svm_grid_points must be in [2, 1000]");
  if (small_sample_count < 1) return bad("/small_sample_count", "small_sample_count must be at least 1");
  if (!(small_sample_alpha > 0 && small_sample_alpha < 1)) {
    return bad("/small_sample_alpha", "small_sample_alpha must be in (0, 1)");
  }
  if (!std::isfinite(small_sample_noise_variance) || !(small_sample_noise_variance > 0)) {
    return bad("/small_sample_noise_variance", "small_sample_noise_variance must be > 0");
  }
  if (!std::isfinite(trajectory_lambda)) return bad("/trajectory_lambda", "trajectory_lambda must be finite");
  if (Status valid = svm_training.Validate(); !valid.ok()) {
    return bad("/svm_training", "svm_training: " + valid.message());
  }
  if (Status valid = svm_dataset.Validate(); !valid.ok()) return bad("/svm_dataset", "svm_dataset: " + valid.message());
  return Status();
}

int WriteFigures(const FiguresOptions& options, std::ostream& output, std::ostream& error) {
  if (Status valid = options.Validate(); !valid.ok()) {
    error << "drc: " << valid.message() << "\n";
    return kExitBadInput;
  }
  std::error_code code;
  fs::create_directories(options.out_dir, code);
  if (code || !fs::is_directory(options.out_dir)) {
    error << "drc: cannot create " << options.out_dir << ": " << code.message() << "\n";
    return kExitFailure;
  }
  FiguresJob job(options, output, error);
  job.mismatched.lambda = options.trajectory_lambda;
  for (Status (*step)(FiguresJob&) : {LinearFigure, SvmFigure, SmallSampleFigure, KernelFigureAndGrid,
                                      SummaryScriptAndPngs}) {
    if (Status done = step(job); !done.ok()) {
      error << "drc: " << done.message() << "\n";
      return kExitFailure;
    }
  }
  return kExitOk;
}

int RunFiguresCommand(const std::vector<std::string>& arguments, std::ostream& output, std::ostream& error) {
  // The command line (CLI11, see common/command_line.h), its values bound
  // as text and checked here, so that each message names its flag.
  FiguresOptions options;
  std::string runs, seed, steps;
  std::unique_ptr<CLI::App> app = MakeCommandLine("drc experiment figures", "");
  app->add_option("--out", options.out_dir, "the directory the CSVs and PNGs go to (created if missing)")
      ->type_name("DIR");
  app->add_option("--runs", runs, "closed-loop runs per method and setting; default 5")->type_name("R");
  app->add_option("--seed", seed, "the seed all methods share; default 1")->type_name("S");
  app->add_option("--steps", steps, "steps per run; default 20")->type_name("T");
  auto bad = [&](const std::string& problem) {
    error << "drc: " << problem << "\n" << app->help();
    return kExitBadInput;
  };
  StatusOr<CommandLineOutcome> parsed = ParseCommandLine(*app, arguments);
  if (!parsed.ok()) return bad(parsed.status().message());
  if (*parsed == CommandLineOutcome::kShowHelp) {
    output << app->help();
    return kExitOk;
  }
  for (const auto& [flag, text] : {std::pair{"--runs", &runs}, std::pair{"--seed", &seed}, std::pair{"--steps", &steps}}) {
    if (app->count(flag) == 0) continue;
    std::istringstream stream(*text);
    double value = 0;
    stream >> value;
    if (!stream || stream.peek() != EOF || !std::isfinite(value) || value < 0 || value != std::floor(value)) {
      return bad(std::string(flag) + " needs a non-negative integer, got '" + *text + "'");
    }
    if (std::string(flag) == "--seed") {
      options.seed = static_cast<std::uint64_t>(value);
    } else {
      if (value < 1 || value > 100000) return bad(std::string(flag) + " needs an integer from 1 to 100000");
      (std::string(flag) == "--runs" ? options.runs : options.steps) = static_cast<int>(value);
    }
  }
  if (options.out_dir.empty()) return bad("--out DIR is required");
  if (options.out_dir.find_first_of("\n\r") != std::string::npos) return bad("--out must not contain newlines");
  return WriteFigures(options, output, error);
}

}  // namespace drc::cli
