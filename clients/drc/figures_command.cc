#include "clients/drc/figures_command.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <tuple>
#include <utility>

#include "clients/drc/drc_command.h"
#include "common/command_line.h"
#include "solvers/constraints/linear_constraint.h"
#include "solvers/constraints/svm_constraint.h"
#include "solvers/kernel/gaussian_kernel.h"
#include "solvers/learning/svm_training.h"
#include "solvers/mpc/dare.h"
#include "solvers/mpc/error_scenarios.h"
#include "solvers/mpc/paper_experiment.h"
#include "solvers/nlp/ipopt_solver.h"
#include "solvers/robust/robust_counterpart.h"

extern char** environ;

namespace drc::cli {
namespace {

namespace fs = std::filesystem;

// One evaluated (method, epsilon, lambda); kept so the trajectory figure and
// the grid share the Kernel DRC cells they have in common instead of paying
// for the expensive kernel solves twice (common random numbers make them equal).
struct Evaluation {
  ClosedLoopResult result;
  std::vector<ClosedLoopRun> runs;
};

using EvaluationKey = std::tuple<RobustMethodKind, double, double>;

std::string Number(double value) {
  char text[64];
  std::snprintf(text, sizeof text, "%.15g", value);
  return text;
}

// gnuplot single-quoted strings have no escapes but '' for a quote, so a
// quoted path cannot break out of the string; newlines are refused upstream.
std::string GnuplotQuote(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) {
    quoted += c;
    if (c == '\'') quoted += '\'';
  }
  return quoted + "'";
}

bool FindProgram(const std::string& name) {
  if (name.find('/') != std::string::npos) return access(name.c_str(), X_OK) == 0;
  const char* path = std::getenv("PATH");
  std::stringstream directories(path ? path : "");
  std::string directory;
  while (std::getline(directories, directory, ':')) {
    // An empty PATH entry means the current directory.
    const std::string candidate = directory.empty() ? name : directory + "/" + name;
    if (access(candidate.c_str(), X_OK) == 0 && !fs::is_directory(candidate)) return true;
  }
  return false;
}

// Runs `gnuplot script` with output into `log`; returns an error, empty on success.
std::string RunGnuplot(const std::string& program, const std::string& script, const std::string& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  std::vector<char*> argv = {const_cast<char*>(program.c_str()), const_cast<char*>(script.c_str()), nullptr};
  pid_t pid = 0;
  const int spawned = posix_spawnp(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) return "cannot run " + program + ": " + std::strerror(spawned);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return std::string("waitpid: ") + std::strerror(errno);
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    // gnuplot exits 0 after some plotting errors; it reports them in the log.
    std::ifstream in(log);
    std::string line;
    while (std::getline(in, line)) {
      if (line.find("rror") != std::string::npos) return "gnuplot reported: " + line + " (see " + log + ")";
    }
    return "";
  }
  if (WIFEXITED(status)) return program + " exited with status " + std::to_string(WEXITSTATUS(status)) + " (see " + log + ")";
  return program + " was killed by signal " + std::to_string(WTERMSIG(status));
}

std::string Tics(const std::vector<double>& values) {
  std::string tics = "(";
  for (size_t i = 0; i < values.size(); ++i) {
    if (i) tics += ", ";
    tics += '"';
    tics += Number(values[i]);
    tics += "\" ";
    tics += std::to_string(i);
  }
  return tics + ")";
}

// One closed-loop setting of a figure: what the legend and the CSVs say
// about it, and what it produced.
struct Series {
  std::string method;  // RobustMethodName of its constraints' method
  double epsilon = 0;
  double lambda = 0;
  int scenario_count = 0;
  double noise_variance = 0;
  ClosedLoopResult result;
  std::vector<ClosedLoopRun> runs;
};

std::string Percent(double fraction) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f%%", 100 * fraction);
  return text;
}

// The legend entry of a series: its method, radius and satisfaction rate.
std::string SeriesTitle(const Series& series) {
  std::string name = series.method == "kernel" ? "Kernel DRC" : series.method;
  if (series.method != "scenario") {
    char epsilon[32];
    std::snprintf(epsilon, sizeof epsilon, "%.3g", series.epsilon);
    name += std::string(", eps = ") + epsilon;
  }
  return name + " (satisfied " + Percent(series.result.satisfaction) + ")";
}

// Runs `spec` and keeps every run; progress lines name the figure.
StatusOr<Series> RunSeries(const ClosedLoopSpec& spec, const std::string& figure, RobustMethodKind method,
                           double epsilon, double noise_variance, std::ostream& error) {
  Series series;
  series.method = RobustMethodName(method);
  series.epsilon = epsilon;
  series.lambda = spec.mismatch_lambda;
  series.scenario_count = spec.scenario_count;
  series.noise_variance = noise_variance;
  auto progress = [&](int done, int total) {
    error << "figures: " << figure << " " << series.method << " eps " << epsilon << " lambda " << series.lambda
          << ": " << done << "/" << total << " runs\n";
  };
  StatusOr<ClosedLoopResult> result = EvaluateClosedLoop(spec, progress, &series.runs);
  if (!result.ok()) return result.status();
  series.result = *result;
  return series;
}

// The paper's closed loop with `method` on every constraint of `constraints`
// (or on C_exp when empty).
StatusOr<ClosedLoopSpec> PaperSpec(const FiguresOptions& options, PaperExperiment experiment,
                                   RobustMethodKind method, double epsilon,
                                   const std::vector<std::shared_ptr<const UncertainConstraint>>& constraints) {
  experiment.method = method;
  experiment.epsilon = epsilon;
  experiment.runs = options.runs;
  experiment.steps = options.steps;
  experiment.seed = options.seed;
  StatusOr<ClosedLoopSpec> spec = BuildPaperClosedLoop(experiment);
  if (!spec.ok() || constraints.empty()) return spec;
  const RobustMethod robust = spec->controller.constraints.front().method;
  spec->controller.constraints.clear();
  for (const auto& constraint : constraints) spec->controller.constraints.push_back({constraint, robust});
  return spec;
}

// One row per (series, run, step): the layout of trajectories.csv, whose
// first column is named `index_name` ("panel" there, "series" elsewhere).
bool WriteTrajectoryCsv(const fs::path& path, const std::string& index_name, const std::vector<const Series*>& series) {
  std::ofstream csv(path);
  csv << index_name << ",method,epsilon,lambda,run,step,x1,x2,z1,z2\n";
  for (size_t s = 0; s < series.size(); ++s) {
    for (size_t r = 0; r < series[s]->runs.size(); ++r) {
      const ClosedLoopRun& run = series[s]->runs[r];
      for (Eigen::Index k = 0; k < run.states.rows(); ++k) {
        csv << s << "," << series[s]->method << "," << Number(series[s]->epsilon) << ","
            << Number(series[s]->lambda) << "," << r << "," << k << "," << Number(run.states(k, 0)) << ","
            << Number(run.states(k, 1)) << "," << Number(run.nominal(k, 0)) << "," << Number(run.nominal(k, 1))
            << "\n";
      }
    }
  }
  return static_cast<bool>(csv);
}

// The offline error scenarios a controller of `spec` would draw, from the
// figure's own seed: the tightening bands are drawn from this one set,
// because each run's set stays inside SimulateClosedLoopRun. It has the
// size and law of every run's, so the band shows the typical tightening,
// not the exact one of each plotted run.
StatusOr<ErrorScenarios> RepresentativeScenarios(const ClosedLoopSpec& spec, std::uint64_t seed) {
  StatusOr<DareSolution> gains = SolveDare(spec.controller.system, spec.controller.cost);
  if (!gains.ok()) return gains.status();
  return ErrorScenarios::Sample(gains->closed_loop, spec.noise,
                                ErrorScenarioOptions{spec.scenario_count, spec.steps + spec.controller.horizon, seed});
}

// gnuplot commands drawing `plotted` runs of series `index` of `csv`:
// realized (x_column, y_column) solid, nominal (x_column + 2, y_column + 2
// for state columns, or the same x for the step axis) dashed.
std::string TrajectoryPlots(const std::string& csv, size_t index, int plotted, const std::string& color,
                            const std::string& title, const std::string& x_realized, const std::string& y_realized,
                            const std::string& x_nominal, const std::string& y_nominal) {
  if (plotted <= 0) return "";
  const std::string select = "($1 == " + std::to_string(index) + " && $5 == r) ? ";
  std::string plots;
  plots += ", \\\n  for [r=0:" + std::to_string(plotted - 1) + "] " + csv + " skip 1 using (" + select + x_realized +
           " : NaN):(" + y_realized + ") with linespoints pt 7 ps 0.4 lw 1.5 lc rgb '" + color +
           "' title (r == 0 ? " + GnuplotQuote(title + ", realized") + " : '')";
  plots += ", \\\n  for [r=0:" + std::to_string(plotted - 1) + "] " + csv + " skip 1 using (" + select + x_nominal +
           " : NaN):(" + y_nominal + ") with lines dt 2 lw 1.5 lc rgb '" + color + "' title (r == 0 ? " +
           GnuplotQuote(title + ", nominal") + " : '')";
  return plots;
}

constexpr const char* kScenarioColor = "#e08000";  // orange, as in the paper
constexpr const char* kRobustColor = "#000000";    // black: the regularized method
constexpr const char* kThirdColor = "#1b9e77";     // green: Kernel DRC in (b)

// Checks the numbers WriteFigures needs before it runs anything; returns
// the problem, empty when there is none.
std::string OptionsProblem(const FiguresOptions& options) {
  if (options.out_dir.empty() || options.out_dir.find_first_of("\n\r") != std::string::npos) {
    return "--out needs a directory name without newlines";
  }
  if (options.runs < 1 || options.steps < 1) return "runs and steps must be at least 1";
  auto radius = [](double value) { return std::isfinite(value) && value >= 0; };
  if (!radius(options.linear_epsilon) || !(options.linear_epsilon > 0)) return "linear_epsilon must be > 0";
  if (!radius(options.svm_epsilon)) return "svm_epsilon must be finite and >= 0";
  if (!radius(options.svm_kernel_epsilon)) return "svm_kernel_epsilon must be finite and >= 0";
  if (options.svm_grid_points < 2 || options.svm_grid_points > 1000) return "svm_grid_points must be in [2, 1000]";
  if (options.small_sample_count < 1) return "small_sample_count must be at least 1";
  if (!(options.small_sample_alpha > 0 && options.small_sample_alpha < 1)) return "small_sample_alpha must be in (0, 1)";
  if (!std::isfinite(options.small_sample_noise_variance) || !(options.small_sample_noise_variance > 0)) {
    return "small_sample_noise_variance must be > 0";
  }
  if (!std::isfinite(options.trajectory_lambda)) return "trajectory_lambda must be finite";
  std::string why;
  if (!options.svm_training.IsValid(&why)) return "svm_training: " + why;
  if (!options.svm_dataset.IsValid(&why)) return "svm_dataset: " + why;
  return "";
}

}  // namespace

int WriteFigures(const FiguresOptions& options, std::ostream& output, std::ostream& error) {
  if (const std::string problem = OptionsProblem(options); !problem.empty()) {
    error << "drc: " << problem << "\n";
    return kExitBadInput;
  }
  std::error_code code;
  fs::create_directories(options.out_dir, code);
  if (code || !fs::is_directory(options.out_dir)) {
    error << "drc: cannot create " << options.out_dir << ": " << code.message() << "\n";
    return kExitFailure;
  }
  const fs::path dir(options.out_dir);
  const int plotted = std::min(options.plotted_runs, options.runs);
  auto fail = [&](const std::string& problem) {
    error << "drc: " << problem << "\n";
    return kExitFailure;
  };
  auto written = [&](const fs::path& path, bool ok) {
    if (ok) output << path.string() << "\n";
    return ok;
  };
  // The gnuplot script names files by absolute path so it works from any cwd.
  auto quoted = [](const fs::path& path) { return GnuplotQuote(fs::absolute(path).string()); };
  // (figure, series) rows of figure2_summary.csv.
  std::vector<std::pair<std::string, const Series*>> summary;
  const PaperExperiment mismatched = [&] {
    PaperExperiment experiment;
    experiment.lambda = options.trajectory_lambda;
    return experiment;
  }();

  // ---- Figure 2(a): C_lin = |x2 + xi2| - 3 as x2 + xi2 - 3 <= 0 and -x2 - xi2 - 3 <= 0.
  StatusOr<std::unique_ptr<LinearConstraint>> upper =
      LinearConstraint::Create(Eigen::Vector2d(0, 1), Eigen::Vector2d(0, 1), 3);
  StatusOr<std::unique_ptr<LinearConstraint>> lower =
      LinearConstraint::Create(Eigen::Vector2d(0, -1), Eigen::Vector2d(0, -1), 3);
  if (!upper.ok() || !lower.ok()) return fail("cannot build C_lin");
  const std::vector<std::shared_ptr<const UncertainConstraint>> linear = {std::move(*upper), std::move(*lower)};
  std::vector<Series> linear_series;
  ClosedLoopSpec linear_spec;
  for (auto [method, epsilon] : {std::pair{RobustMethodKind::kScenario, 0.0},
                                 std::pair{RobustMethodKind::kKernel, options.linear_epsilon}}) {
    StatusOr<ClosedLoopSpec> spec = PaperSpec(options, mismatched, method, epsilon, linear);
    if (!spec.ok()) return fail(spec.status().ToString());
    StatusOr<Series> series = RunSeries(*spec, "2a", method, epsilon, mismatched.noise_variance, error);
    if (!series.ok()) return fail(series.status().ToString());
    linear_series.push_back(std::move(*series));
    linear_spec = std::move(*spec);
  }
  const fs::path linear_csv = dir / "figure2a_linear.csv";
  if (!written(linear_csv, WriteTrajectoryCsv(linear_csv, "series", {&linear_series[0], &linear_series[1]}))) {
    return fail("cannot write " + linear_csv.string());
  }
  for (const Series& series : linear_series) summary.push_back({"2a", &series});
  // The tightened bounds per scenario time t: the nominal z(t) is always
  // constrained with the scenarios of time t (stage i of step t - i).
  const fs::path linear_tightening = dir / "figure2a_tightening.csv";
  {
    StatusOr<ErrorScenarios> scenarios = RepresentativeScenarios(linear_spec, options.seed);
    if (!scenarios.ok()) return fail(scenarios.status().ToString());
    std::ofstream csv(linear_tightening);
    csv << "step,upper_bound,scenario_upper,kernel_upper,lower_bound,scenario_lower,kernel_lower\n";
    for (int t = 1; t <= options.steps; ++t) {
      double bounds[2][2];  // [constraint][scenario, kernel]: a.x <= b'
      for (int c = 0; c < 2; ++c) {
        for (int m = 0; m < 2; ++m) {
          RobustMethod method;
          method.kind = m == 0 ? RobustMethodKind::kScenario : RobustMethodKind::kKernel;
          method.epsilon = m == 0 ? 0 : options.linear_epsilon;
          StatusOr<RobustCounterpart> counterpart =
              RobustCounterpart::Create(linear[static_cast<size_t>(c)], scenarios->At(t), method);
          if (!counterpart.ok()) return fail(counterpart.status().ToString());
          bounds[c][m] = counterpart->linear_closed_form()->b_tightened;
        }
      }
      // Upper: x2 <= b'; lower: -x2 <= b', i.e. x2 >= -b'.
      csv << t << ",3," << Number(bounds[0][0]) << "," << Number(bounds[0][1]) << ",-3," << Number(-bounds[1][0])
          << "," << Number(-bounds[1][1]) << "\n";
    }
    if (!written(linear_tightening, static_cast<bool>(csv))) return fail("cannot write " + linear_tightening.string());
  }

  // ---- Figure 2(b): the learned SVM constraint.
  StatusOr<SvmDataset> dataset = ArtificialSvmDataset(options.svm_dataset);
  if (!dataset.ok()) return fail(dataset.status().WithFieldPrefix("/svm_dataset").ToString());
  StatusOr<std::unique_ptr<SvmConstraint>> trained =
      TrainSvmConstraint(dataset->samples, dataset->labels, options.svm_training);
  if (!trained.ok()) return fail(trained.status().ToString());
  const std::shared_ptr<const SvmConstraint> svm = std::move(*trained);
  error << "figures: 2b SVM trained on " << dataset->samples.rows() << " samples: " << svm->support_vectors().rows()
        << " support vectors, ||C||_H = " << svm->RkhsNorm() << "\n";
  std::vector<Series> svm_series;
  std::vector<std::pair<RobustMethodKind, double>> svm_methods = {{RobustMethodKind::kScenario, 0.0},
                                                                  {RobustMethodKind::kRkhsNorm, options.svm_epsilon}};
  if (options.svm_kernel_epsilon > 0) svm_methods.push_back({RobustMethodKind::kKernel, options.svm_kernel_epsilon});
  for (auto [method, epsilon] : svm_methods) {
    StatusOr<ClosedLoopSpec> spec = PaperSpec(options, mismatched, method, epsilon, {svm});
    if (!spec.ok()) return fail(spec.status().ToString());
    StatusOr<Series> series = RunSeries(*spec, "2b", method, epsilon, mismatched.noise_variance, error);
    if (!series.ok()) return fail(series.status().ToString());
    svm_series.push_back(std::move(*series));
  }
  const fs::path svm_csv = dir / "figure2b_svm.csv";
  {
    std::vector<const Series*> pointers;
    for (const Series& series : svm_series) pointers.push_back(&series);
    if (!written(svm_csv, WriteTrajectoryCsv(svm_csv, "series", pointers))) return fail("cannot write " + svm_csv.string());
  }
  for (const Series& series : svm_series) summary.push_back({"2b", &series});
  // C on a regular grid over the plotted plane, in gnuplot's grid layout
  // (blocks of constant x1 separated by an empty line) for its contourer.
  constexpr double kPlaneX1[2] = {-4, 12}, kPlaneX2[2] = {-6, 3};
  const fs::path svm_grid = dir / "figure2b_svm_grid.csv";
  {
    std::ofstream csv(svm_grid);
    csv << "x1,x2,constraint\n";
    const int points = options.svm_grid_points;
    const Eigen::Vector2d no_error = Eigen::Vector2d::Zero();
    for (int i = 0; i < points; ++i) {
      const double x1 = kPlaneX1[0] + (kPlaneX1[1] - kPlaneX1[0]) * i / (points - 1);
      if (i > 0) csv << "\n";
      for (int j = 0; j < points; ++j) {
        const double x2 = kPlaneX2[0] + (kPlaneX2[1] - kPlaneX2[0]) * j / (points - 1);
        csv << Number(x1) << "," << Number(x2) << "," << Number(svm->Eval(Eigen::Vector2d(x1, x2), no_error)) << "\n";
      }
    }
    if (!written(svm_grid, static_cast<bool>(csv))) return fail("cannot write " + svm_grid.string());
  }
  const fs::path svm_dataset_csv = dir / "figure2b_svm_dataset.csv";
  {
    std::ofstream csv(svm_dataset_csv);
    csv << "x1,x2,label\n";
    for (Eigen::Index i = 0; i < dataset->samples.rows(); ++i) {
      csv << Number(dataset->samples(i, 0)) << "," << Number(dataset->samples(i, 1)) << "," << dataset->labels[i]
          << "\n";
    }
    if (!written(svm_dataset_csv, static_cast<bool>(csv))) return fail("cannot write " + svm_dataset_csv.string());
  }
  const double rkhs_margin = options.svm_epsilon * svm->RkhsNorm();

  // ---- Figure 2(c): no shift, few scenarios, C_exp, the Lemma 1 radius.
  StatusOr<double> small_radius = MmdBallRadius(options.small_sample_count, options.small_sample_alpha, 1.0);
  if (!small_radius.ok()) return fail(small_radius.status().ToString());
  PaperExperiment small = mismatched;
  small.lambda = 0;
  small.scenario_count = options.small_sample_count;
  small.noise_variance = options.small_sample_noise_variance;
  std::vector<Series> small_series;
  ClosedLoopSpec small_spec;
  for (auto [method, epsilon] : {std::pair{RobustMethodKind::kScenario, 0.0},
                                 std::pair{RobustMethodKind::kKernel, *small_radius}}) {
    StatusOr<ClosedLoopSpec> spec = PaperSpec(options, small, method, epsilon, {});
    if (!spec.ok()) return fail(spec.status().ToString());
    StatusOr<Series> series = RunSeries(*spec, "2c", method, epsilon, small.noise_variance, error);
    if (!series.ok()) return fail(series.status().ToString());
    small_series.push_back(std::move(*series));
    small_spec = std::move(*spec);
  }
  const fs::path small_csv = dir / "figure2c_small_samples.csv";
  if (!written(small_csv, WriteTrajectoryCsv(small_csv, "series", {&small_series[0], &small_series[1]}))) {
    return fail("cannot write " + small_csv.string());
  }
  for (const Series& series : small_series) summary.push_back({"2c", &series});
  // C_exp = F(x1, xi) - x2, so both counterparts are g(x1, 0) - x2 (the
  // kernel majorant's constant absorbs -x2): the tightened boundary is
  // x2 = g(x1, 0). Drawn at the last closed-loop time T, where the error
  // spread has (nearly) settled: the widest band the loop meets.
  const fs::path small_tightening = dir / "figure2c_tightening.csv";
  {
    StatusOr<ErrorScenarios> scenarios = RepresentativeScenarios(small_spec, options.seed);
    if (!scenarios.ok()) return fail(scenarios.status().ToString());
    const std::shared_ptr<const UncertainConstraint>& exponential = small_spec.controller.constraints.front().constraint;
    RobustMethod scenario_method, kernel_method = small_spec.controller.constraints.front().method;
    StatusOr<RobustCounterpart> scenario_counterpart =
        RobustCounterpart::Create(exponential, scenarios->At(options.steps), scenario_method);
    StatusOr<RobustCounterpart> kernel_counterpart =
        RobustCounterpart::Create(exponential, scenarios->At(options.steps), kernel_method);
    if (!scenario_counterpart.ok()) return fail(scenario_counterpart.status().ToString());
    if (!kernel_counterpart.ok()) return fail(kernel_counterpart.status().ToString());
    std::ofstream csv(small_tightening);
    csv << "x1,boundary_x2,scenario_x2,kernel_x2\n";
    constexpr int kPoints = 33;
    IpoptSolver solver;
    for (int i = 0; i < kPoints; ++i) {
      const double x1 = kPlaneX1[0] + (kPlaneX1[1] - kPlaneX1[0]) * i / (kPoints - 1);
      const Eigen::Vector2d x(x1, 0);
      StatusOr<RobustEvaluation> scenario_value = scenario_counterpart->Evaluate(x, &solver);
      StatusOr<RobustEvaluation> kernel_value = kernel_counterpart->Evaluate(x, &solver);
      if (!scenario_value.ok()) return fail(scenario_value.status().ToString());
      if (!kernel_value.ok()) return fail(kernel_value.status().ToString());
      csv << Number(x1) << "," << Number(exponential->Eval(x, Eigen::Vector2d::Zero())) << ","
          << Number(scenario_value->robust_value) << "," << Number(kernel_value->robust_value) << "\n";
    }
    if (!written(small_tightening, static_cast<bool>(csv))) return fail("cannot write " + small_tightening.string());
  }

  // ---- Figure 2(d) and the appendix grid share Kernel DRC cells: common
  // random numbers make them equal, so each is solved once.
  std::map<EvaluationKey, Evaluation> cache;
  std::string failure;
  auto evaluate = [&](RobustMethodKind method, double epsilon, double lambda) -> const Evaluation* {
    const EvaluationKey key{method, epsilon, lambda};
    if (auto found = cache.find(key); found != cache.end()) return &found->second;
    PaperExperiment experiment;
    experiment.lambda = lambda;
    StatusOr<ClosedLoopSpec> spec = PaperSpec(options, experiment, method, epsilon, {});
    if (!spec.ok()) {
      failure = spec.status().ToString();
      return nullptr;
    }
    Evaluation evaluation;
    auto progress = [&](int done, int total) {
      error << "figures: " << RobustMethodName(method) << " eps " << epsilon << " lambda " << lambda << ": " << done
            << "/" << total << " runs\n";
    };
    StatusOr<ClosedLoopResult> result = EvaluateClosedLoop(*spec, progress, &evaluation.runs);
    if (!result.ok()) {
      failure = result.status().ToString();
      return nullptr;
    }
    evaluation.result = *result;
    return &cache.emplace(key, std::move(evaluation)).first->second;
  };

  struct Panel {
    RobustMethodKind method;
    double epsilon;
  };
  std::vector<Panel> panels;
  for (double epsilon : options.trajectory_epsilons) panels.push_back({RobustMethodKind::kKernel, epsilon});
  panels.push_back({RobustMethodKind::kScenario, 0});
  std::vector<Series> kernel_series;
  for (const Panel& panel : panels) {
    const Evaluation* evaluation = evaluate(panel.method, panel.epsilon, options.trajectory_lambda);
    if (!evaluation) return fail(failure);
    Series series;
    series.method = RobustMethodName(panel.method);
    series.epsilon = panel.epsilon;
    series.lambda = options.trajectory_lambda;
    series.scenario_count = mismatched.scenario_count;
    series.noise_variance = mismatched.noise_variance;
    series.result = evaluation->result;
    series.runs = evaluation->runs;
    kernel_series.push_back(std::move(series));
  }
  const fs::path trajectories = dir / "trajectories.csv";
  {
    std::vector<const Series*> pointers;
    for (const Series& series : kernel_series) pointers.push_back(&series);
    if (!written(trajectories, WriteTrajectoryCsv(trajectories, "panel", pointers))) {
      return fail("cannot write " + trajectories.string());
    }
  }
  for (const Series& series : kernel_series) summary.push_back({"2d", &series});

  const RobustMethodKind grid_methods[] = {RobustMethodKind::kKernel, RobustMethodKind::kGradient};
  const fs::path grid = dir / "satisfaction_grid.csv";
  double lowest = 1;
  {
    std::ofstream csv(grid);
    csv << "method,lambda,epsilon,lambda_index,epsilon_index,satisfaction,standard_error,mean_cost,failed_steps,runs,"
           "steps\n";
    for (RobustMethodKind method : grid_methods) {
      for (size_t l = 0; l < options.grid_lambdas.size(); ++l) {
        for (size_t e = 0; e < options.grid_epsilons.size(); ++e) {
          const Evaluation* evaluation = evaluate(method, options.grid_epsilons[e], options.grid_lambdas[l]);
          if (!evaluation) return fail(failure);
          const ClosedLoopResult& result = evaluation->result;
          lowest = std::min(lowest, result.satisfaction);
          csv << RobustMethodName(method) << "," << Number(options.grid_lambdas[l]) << ","
              << Number(options.grid_epsilons[e]) << "," << l << "," << e << "," << Number(result.satisfaction) << ","
              << Number(result.standard_error) << "," << Number(result.mean_cost) << "," << result.failed_steps << ","
              << result.runs << "," << result.steps << "\n";
        }
      }
    }
    if (!written(grid, static_cast<bool>(csv))) return fail("cannot write " + grid.string());
  }

  const fs::path summary_csv = dir / "figure2_summary.csv";
  {
    std::ofstream csv(summary_csv);
    csv << "figure,method,epsilon,lambda,scenario_count,noise_variance,satisfaction,standard_error,mean_cost,"
           "failed_steps,runs,steps\n";
    for (const auto& [figure, series] : summary) {
      const ClosedLoopResult& result = series->result;
      csv << figure << "," << series->method << "," << Number(series->epsilon) << "," << Number(series->lambda) << ","
          << series->scenario_count << "," << Number(series->noise_variance) << "," << Number(result.satisfaction)
          << "," << Number(result.standard_error) << "," << Number(result.mean_cost) << "," << result.failed_steps
          << "," << result.runs << "," << result.steps << "\n";
    }
    if (!written(summary_csv, static_cast<bool>(csv))) return fail("cannot write " + summary_csv.string());
  }

  // ---- The gnuplot script.
  const fs::path linear_png = dir / "figure2a_linear.png";
  const fs::path svm_png = dir / "figure2b_svm.png";
  const fs::path small_png = dir / "figure2c_small_samples.png";
  const fs::path kernel_png = dir / "figure2d_kernel.png";
  const fs::path grid_png = dir / "satisfaction_grid.png";
  const fs::path script = dir / "figures.gp";
  {
    std::ofstream gp(script);
    const std::string brown = "fc rgb '#a0522d' fs transparent solid 0.35 noborder";
    const std::string blue = "fc rgb '#3b6fd6' fs transparent solid 0.35 noborder";
    const std::string terminal = "set terminal pngcairo size 900,760 font 'sans,10' noenhanced\n";
    gp << "set datafile separator ','\n";

    // (a) x2 over time with the bands of C_lin.
    const std::string a_csv = quoted(linear_csv), a_bands = quoted(linear_tightening);
    gp << terminal << "set output " << quoted(linear_png) << "\n"
       << "set title " << GnuplotQuote("Figure 2(a): linear constraint |x2| <= 3, lambda = " +
                                       Number(options.trajectory_lambda) + ", " + std::to_string(options.runs) +
                                       " runs (" + std::to_string(plotted) + " drawn)") << "\n"
       << "set xlabel 'time step k'\nset ylabel 'x2'\nset grid\nset key below\n"
       << "set xrange [0:" << options.steps << "]\nset yrange [-5:4]\n"
       << "plot " << a_bands << " skip 1 using 1:5:6 with filledcurves " << brown
       << " title 'scenario tightening', \\\n  " << a_bands << " skip 1 using 1:6:7 with filledcurves " << blue
       << " title 'additional Kernel DRC tightening', \\\n  " << a_bands << " skip 1 using 1:2:3 with filledcurves "
       << brown << " notitle, \\\n  " << a_bands << " skip 1 using 1:3:4 with filledcurves " << blue
       << " notitle, \\\n  3 with lines lw 2 lc rgb 'red' title 'constraint x2 = +-3', -3 with lines lw 2 lc rgb 'red' "
          "notitle"
       << TrajectoryPlots(a_csv, 0, plotted, kScenarioColor, SeriesTitle(linear_series[0]), "$6", "$8", "$6", "$10")
       << TrajectoryPlots(a_csv, 1, plotted, kRobustColor, SeriesTitle(linear_series[1]), "$6", "$8", "$6", "$10")
       << "\n";

    // (b) the state plane over the SVM's zero contour.
    const std::string b_csv = quoted(svm_csv), b_grid = quoted(svm_grid);
    gp << "reset\nset datafile separator ','\n"
       << "set view map\nunset surface\nset contour base\n"
       // Contour tables come out whitespace-separated whatever `set table
       // ... separator` says; re-tabulating them `with table` applies it, so
       // the comma-separated plot below can read them.
       << "set cntrparam levels discrete 0\nset table $boundary_raw\nsplot " << b_grid << " skip 1 using 1:2:3 with lines\n"
       << "unset table\nset cntrparam levels discrete " << Number(-rkhs_margin) << "\nset table $margin_raw\nsplot "
       << b_grid << " skip 1 using 1:2:3 with lines\nunset table\n"
       << "set datafile separator whitespace\n"
       // Column 3 keeps each point's contour segment (column(-1), the data
       // block), which `with table` would otherwise lose: the plot breaks
       // the line where it changes instead of joining separate branches.
       << "set table $boundary separator comma\nplot $boundary_raw using 1:2:(column(-1)) with table\nunset table\n"
       << "set table $margin separator comma\nplot $margin_raw using 1:2:(column(-1)) with table\nunset table\n"
       << "reset\nset datafile separator ','\n"
       << terminal << "set output " << quoted(svm_png) << "\nlast = -1\n"
       << "set title " << GnuplotQuote("Figure 2(b): learned SVM constraint (libsvm, " +
                                       std::to_string(svm->support_vectors().rows()) + " SVs, ||C||_H = " +
                                       Number(std::round(svm->RkhsNorm() * 100) / 100) + "), lambda = " +
                                       Number(options.trajectory_lambda)) << "\n"
       << "set xlabel 'x1'\nset ylabel 'x2'\nset grid\nset key below\n"
       << "set xrange [" << kPlaneX1[0] << ":" << kPlaneX1[1] << "]\nset yrange [" << kPlaneX2[0] << ":"
       << kPlaneX2[1] << "]\n"
       << "plot " << quoted(svm_dataset_csv) << " skip 1 using 1:($3 > 0 ? $2 : NaN) with points pt 7 ps 0.25 "
          "lc rgb '#9ecae1' title 'training data, safe', \\\n  "
       << quoted(svm_dataset_csv) << " skip 1 using 1:($3 < 0 ? $2 : NaN) with points pt 7 ps 0.25 "
          "lc rgb '#fcbba1' title 'training data, unsafe', \\\n  "
       << "-2.5 + 0.75 * sin(0.5 * x) with lines dt 3 lw 1 lc rgb 'gray40' title 'true boundary of the data', \\\n  "
       << "$boundary using 1:(segment = $3, y = (segment == last ? $2 : NaN), last = segment, y) with lines lw 2 "
          "lc rgb 'red' title 'SVM boundary C = 0', \\\n  "
       << "$margin using 1:(segment = $3, y = (segment == last ? $2 : NaN), last = segment, y) with lines lw 1.5 dt 4 "
          "lc rgb 'blue' title "
       << GnuplotQuote("C = -eps ||C||_H (rkhs_norm margin, eps = " + Number(options.svm_epsilon) + ")");
    const char* svm_colors[] = {kScenarioColor, kRobustColor, kThirdColor};
    for (size_t s = 0; s < svm_series.size(); ++s) {
      gp << TrajectoryPlots(b_csv, s, plotted, svm_colors[s], SeriesTitle(svm_series[s]), "$7", "$8", "$9", "$10");
    }
    gp << "\n";

    // (c) the state plane with the C_exp bands at time T.
    const std::string c_csv = quoted(small_csv), c_bands = quoted(small_tightening);
    gp << "reset\nset datafile separator ','\n" << terminal << "set output " << quoted(small_png) << "\n"
       << "set title " << GnuplotQuote("Figure 2(c): no shift, N = " + std::to_string(options.small_sample_count) +
                                       " scenarios, noise " + Number(options.small_sample_noise_variance) +
                                       " I, Kernel DRC eps = " + Number(std::round(*small_radius * 1000) / 1000) +
                                       " (Lemma 1, alpha = " + Number(options.small_sample_alpha) + ")") << "\n"
       << "set xlabel 'x1'\nset ylabel 'x2'\nset grid\nset key below\n"
       << "set xrange [" << kPlaneX1[0] << ":" << kPlaneX1[1] << "]\nset yrange [" << kPlaneX2[0] << ":"
       << kPlaneX2[1] << "]\n"
       << "plot " << c_bands << " skip 1 using 1:2:3 with filledcurves " << brown
       << " title 'scenario tightening at t = T', \\\n  " << c_bands << " skip 1 using 1:3:4 with filledcurves " << blue << " title 'additional Kernel DRC tightening', \\\n  "
       << "-5 + exp(0.1 * x) with lines lw 2 lc rgb 'red' title 'C_exp boundary x2 = -5 + exp(0.1 x1)'"
       << TrajectoryPlots(c_csv, 0, plotted, kScenarioColor, SeriesTitle(small_series[0]), "$7", "$8", "$9", "$10")
       << TrajectoryPlots(c_csv, 1, plotted, kRobustColor, SeriesTitle(small_series[1]), "$7", "$8", "$9", "$10")
       << "\n";

    // (d) Kernel DRC per radius, one panel each.
    const std::string d_csv = quoted(trajectories);
    const int columns = panels.size() > 1 ? 2 : 1;
    const int rows = static_cast<int>((panels.size() + columns - 1) / columns);
    gp << "reset\nset datafile separator ','\n"
       << "set terminal pngcairo size " << 560 * columns << "," << 420 * rows << " font 'sans,10' noenhanced\n"
       << "set output " << quoted(kernel_png) << "\n"
       << "boundary(x) = -5 + exp(0.1 * x)\n"
       << "set multiplot layout " << rows << "," << columns << " title 'Figure 2(d): closed-loop trajectories, lambda = "
       << Number(options.trajectory_lambda) << " (solid: realized x, dashed: nominal z; red: C_exp boundary)'\n"
       << "set xlabel 'x1'\nset ylabel 'x2'\nset grid\nset key top right\n"
       << "set xrange [-4:12]\nset yrange [-6:3]\n";
    for (size_t p = 0; p < panels.size(); ++p) {
      const std::string name = panels[p].method == RobustMethodKind::kKernel
                                   ? "Kernel DRC, eps = " + Number(panels[p].epsilon)
                                   : std::string(RobustMethodName(panels[p].method)) + " method";
      gp << "set title " << GnuplotQuote(name + " (satisfied " + Percent(kernel_series[p].result.satisfaction) + ")")
         << "\n"
         << "plot boundary(x) with lines lw 2 lc rgb 'red' title 'x2 = -5 + exp(0.1 x1)'";
      if (plotted > 0) {
        gp << ", \\\n  for [r=0:" << plotted - 1 << "] " << d_csv << " skip 1 using (($1 == " << p
           << " && $5 == r) ? $7 : NaN):8 with linespoints pt 7 ps 0.5 lw 1.5 lc r+1 title sprintf('run %d', r)"
           << ", \\\n  for [r=0:" << plotted - 1 << "] " << d_csv << " skip 1 using (($1 == " << p
           << " && $5 == r) ? $9 : NaN):10 with lines dt 2 lc r+1 notitle";
      }
      gp << "\n";
    }
    gp << "unset multiplot\n";

    // The appendix grid.
    const std::string grid_csv = quoted(grid);
    gp << "reset\nset datafile separator ','\n"
       << "set terminal pngcairo size 1120,460 font 'sans,10' noenhanced\n"
       << "set output " << quoted(grid_png) << "\n"
       << "set multiplot layout 1,2 title 'Closed-loop satisfaction rate of C_exp, " << options.runs << " runs x "
       << options.steps << " steps'\n"
       << "set xlabel 'model mismatch lambda'\nset ylabel 'radius eps'\n"
       << "set xtics " << Tics(options.grid_lambdas) << "\nset ytics " << Tics(options.grid_epsilons) << "\n"
       << "set xrange [-0.5:" << options.grid_lambdas.size() - 0.5 << "]\n"
       << "set yrange [-0.5:" << options.grid_epsilons.size() - 0.5 << "]\n"
       << "set cbrange [" << Number(std::min(lowest, 1.0 - 1e-3)) << ":1]\nset palette defined (0 '#b2182b', 1 '#fddbc7', 2 '#2166ac')\n"
       << "set style fill solid 1.0 noborder\nunset key\n";
    for (RobustMethodKind method : grid_methods) {
      const std::string name = method == RobustMethodKind::kKernel ? "Kernel DRC" : "gradient regularization";
      gp << "set title " << GnuplotQuote(name) << "\n"
         << "plot " << grid_csv << " skip 1 using (strcol(1) eq '" << RobustMethodName(method)
         << "' ? $4 : NaN):5:(0.5):(0.5):6 with boxxyerror fc palette, \\\n  " << grid_csv
         << " skip 1 using (strcol(1) eq '" << RobustMethodName(method)
         << "' ? $4 : NaN):5:(sprintf('%.3f', $6)) with labels font 'sans,12'\n";
    }
    gp << "unset multiplot\n";
    if (!written(script, static_cast<bool>(gp))) return fail("cannot write " + script.string());
  }

  if (!FindProgram(options.gnuplot)) {
    return fail(options.gnuplot +
                " not found on PATH; the CSVs and figures.gp are written but no PNGs (install gnuplot-nox)");
  }
  error << "figures: rendering with " << options.gnuplot << "\n";
  const std::string problem =
      RunGnuplot(options.gnuplot, fs::absolute(script).string(), fs::absolute(dir / "gnuplot.log").string());
  if (!problem.empty()) return fail(problem);
  for (const fs::path& png : {linear_png, svm_png, small_png, kernel_png, grid_png}) output << png.string() << "\n";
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
