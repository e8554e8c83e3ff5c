#include "clients/drc/figure_series.h"

#include <optional>
#include <ostream>
#include <set>
#include <sstream>
#include <utility>

namespace drc::cli {

StatusOr<ClosedLoopSpec> FigureClosedLoop(const FiguresOptions& options, PaperExperiment experiment,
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

int FigureRunCount(const FiguresOptions& options) {
  // (a) scenario and Kernel DRC; (b) scenario, rkhs_norm and maybe Kernel
  // DRC; (c) scenario and Kernel DRC.
  int series = 2 + (options.svm_kernel_epsilon > 0 ? 3 : 2) + 2;
  std::set<std::tuple<RobustMethodKind, double, double>> shared;
  for (double epsilon : options.trajectory_epsilons) {
    shared.insert({RobustMethodKind::kKernel, epsilon, options.trajectory_lambda});
  }
  shared.insert({RobustMethodKind::kScenario, 0.0, options.trajectory_lambda});
  for (RobustMethodKind method : {RobustMethodKind::kKernel, RobustMethodKind::kGradient}) {
    for (double lambda : options.grid_lambdas) {
      for (double epsilon : options.grid_epsilons) shared.insert({method, epsilon, lambda});
    }
  }
  series += static_cast<int>(shared.size());
  return series * options.runs;
}

FigureRunner::FigureRunner(const FiguresOptions& options, int total_runs, std::ostream& error)
    : options_(options),
      error_(error),
      meter_(total_runs, MonotonicSeconds(), {.terminal = IsTerminal(error)}) {}

StatusOr<FigureSeries> FigureRunner::Evaluate(const ClosedLoopSpec& spec, const std::string& context,
                                              RobustMethodKind method, double epsilon, double noise_variance) {
  FigureSeries series;
  series.method = RobustMethodName(method);
  series.epsilon = epsilon;
  series.lambda = spec.mismatch_lambda;
  series.scenario_count = spec.scenario_count;
  series.noise_variance = noise_variance;
  auto progress = [&](int done, int total) {
    std::ostringstream line;
    line << context << series.method << " eps " << epsilon << " lambda " << series.lambda << ": " << done << "/"
         << total << " runs";
    if (std::optional<std::string> report = meter_.Update(line.str(), runs_done_ + done, MonotonicSeconds())) {
      error_ << *report << "\n" << std::flush;
    }
  };
  StatusOr<ClosedLoopResult> result = EvaluateClosedLoop(spec, progress, &series.runs);
  runs_done_ += spec.runs;
  if (!result.ok()) return result.status();
  series.result = *result;
  return series;
}

StatusOr<FigureSeries> FigureRunner::Run(const ClosedLoopSpec& spec, const std::string& figure,
                                         RobustMethodKind method, double epsilon, double noise_variance) {
  return Evaluate(spec, "figures: " + figure + " ", method, epsilon, noise_variance);
}

StatusOr<const FigureSeries*> FigureRunner::Shared(RobustMethodKind method, double epsilon, double lambda) {
  const auto key = std::make_tuple(method, epsilon, lambda);
  if (auto found = shared_.find(key); found != shared_.end()) return &found->second;
  PaperExperiment experiment;
  experiment.lambda = lambda;
  StatusOr<ClosedLoopSpec> spec = FigureClosedLoop(options_, experiment, method, epsilon, {});
  if (!spec.ok()) return spec.status();
  StatusOr<FigureSeries> series = Evaluate(*spec, "figures: ", method, epsilon, experiment.noise_variance);
  if (!series.ok()) return series.status();
  return &shared_.emplace(key, std::move(*series)).first->second;
}

}  // namespace drc::cli
