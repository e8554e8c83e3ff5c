#include "solvers/mpc/paper_experiment.h"

#include <cmath>

#include "solvers/constraints/expression_constraint.h"

namespace drc {

StatusOr<ClosedLoopSpec> BuildPaperClosedLoop(const PaperExperiment& experiment) {
  if (!(experiment.noise_variance > 0) || !std::isfinite(experiment.noise_variance)) {
    return Status::Invalid("/noise_variance", "must be positive");
  }
  if (!std::isfinite(experiment.lambda)) return Status::Invalid("/lambda", "must be finite");
  ClosedLoopSpec spec;
  TubeControllerSpec& controller = spec.controller;
  controller.system.A = (Eigen::Matrix2d() << 1, 1, 0, 1).finished();
  controller.system.B = Eigen::Vector2d(0.5, 1);
  controller.cost.Q = Eigen::Matrix2d::Identity();
  controller.cost.R = Eigen::MatrixXd::Identity(1, 1);
  controller.horizon = 10;
  RobustMethod method;
  method.kind = experiment.method;
  method.epsilon = experiment.method == RobustMethodKind::kScenario ? 0 : experiment.epsilon;
  StatusOr<std::unique_ptr<ExpressionConstraint>> constraint =
      ExpressionConstraint::Create("-5 + exp(0.1*(x1 + xi1)) - x2 - xi2", 2, 2);
  if (!constraint.ok()) return constraint.status();
  controller.constraints.push_back({std::move(*constraint), method});
  controller.input_lower = Eigen::VectorXd::Constant(1, -10);
  controller.input_upper = Eigen::VectorXd::Constant(1, 10);
  controller.initial_state = Eigen::Vector2d(10, 0);
  if (experiment.max_iterations < 1) return Status::Invalid("/max_iterations", "must be at least 1");
  controller.options.max_iterations = experiment.max_iterations;
  controller.options.solver = experiment.solver;
  // The wall clock only guards against a hung solve; the iteration cap is
  // what ends a hopeless one.
  controller.options.time_limit_s = 600;
  controller.adaptation = experiment.adaptation;
  spec.noise = NoiseModel::Gaussian(experiment.noise_variance * Eigen::Matrix2d::Identity());
  spec.scenario_count = experiment.scenario_count;
  spec.mismatch_lambda = experiment.lambda;
  if (experiment.lambda_on_every_entry) spec.mismatch_pattern = Eigen::Matrix2d::Ones();
  spec.runs = experiment.runs;
  spec.steps = experiment.steps;
  spec.seed = experiment.seed;
  return spec;
}

double PaperTableOneRate(RobustMethodKind method, double lambda) {
  const bool low = std::abs(lambda - 0.075) < 1e-12, high = std::abs(lambda - 0.1) < 1e-12;
  if (!low && !high) return -1;
  switch (method) {
    case RobustMethodKind::kScenario: return low ? 0.907 : 0.812;
    case RobustMethodKind::kGradient: return low ? 0.999 : 0.994;
    case RobustMethodKind::kKernel: return low ? 0.999 : 0.996;
    case RobustMethodKind::kRkhsNorm: return -1;
  }
  return -1;
}

}  // namespace drc
