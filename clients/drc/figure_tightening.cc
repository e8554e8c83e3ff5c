#include "clients/drc/figure_tightening.h"

#include <Eigen/Dense>

#include "solvers/mpc/dare.h"
#include "solvers/backend/nlp_backend.h"
#include "solvers/robust/robust_counterpart.h"

namespace drc::cli {

StatusOr<ErrorScenarios> RepresentativeScenarios(const ClosedLoopSpec& spec, std::uint64_t seed) {
  StatusOr<DareSolution> gains = SolveDare(spec.controller.system, spec.controller.cost);
  if (!gains.ok()) return gains.status();
  return ErrorScenarios::Sample(gains->closed_loop, spec.noise,
                                ErrorScenarioOptions{spec.scenario_count, spec.steps + spec.controller.horizon, seed});
}

StatusOr<std::vector<LinearBand>> LinearTighteningBands(
    const std::vector<std::shared_ptr<const UncertainConstraint>>& linear, const ErrorScenarios& scenarios,
    int steps, double kernel_epsilon) {
  if (linear.size() != 2) return Status::Invalid("/constraints", "C_lin is two linear constraints");
  std::vector<LinearBand> bands;
  for (int t = 1; t <= steps; ++t) {
    double bounds[2][2];  // [constraint][scenario, kernel]: a.x <= b'
    for (int c = 0; c < 2; ++c) {
      for (int m = 0; m < 2; ++m) {
        RobustMethod method;
        method.kind = m == 0 ? RobustMethodKind::kScenario : RobustMethodKind::kKernel;
        method.epsilon = m == 0 ? 0 : kernel_epsilon;
        StatusOr<RobustCounterpart> counterpart =
            RobustCounterpart::Create(linear[static_cast<size_t>(c)], scenarios.At(t), method);
        if (!counterpart.ok()) return counterpart.status();
        if (counterpart->linear_closed_form() == nullptr) {
          return Status::Invalid("/constraints", "C_lin must tighten in closed form");
        }
        bounds[c][m] = counterpart->linear_closed_form()->b_tightened;
      }
    }
    // Upper: x2 <= b'; lower: -x2 <= b', i.e. x2 >= -b'.
    bands.push_back({t, bounds[0][0], bounds[0][1], -bounds[1][0], -bounds[1][1]});
  }
  return bands;
}

StatusOr<std::vector<ExponentialBand>> ExponentialTighteningBand(
    const std::shared_ptr<const UncertainConstraint>& exponential, const ErrorScenarios& scenarios, int step,
    const RobustMethod& kernel_method, int points) {
  if (points < 2) return Status::Invalid("/points", "must be at least 2");
  StatusOr<RobustCounterpart> scenario_counterpart =
      RobustCounterpart::Create(exponential, scenarios.At(step), RobustMethod{});
  if (!scenario_counterpart.ok()) return scenario_counterpart.status();
  StatusOr<RobustCounterpart> kernel_counterpart =
      RobustCounterpart::Create(exponential, scenarios.At(step), kernel_method);
  if (!kernel_counterpart.ok()) return kernel_counterpart.status();
  std::vector<ExponentialBand> band;
  NlpBackend solver;
  for (int i = 0; i < points; ++i) {
    const double x1 = kFigurePlane.x1_low + (kFigurePlane.x1_high - kFigurePlane.x1_low) * i / (points - 1);
    const Eigen::Vector2d x(x1, 0);
    StatusOr<RobustEvaluation> scenario_value = scenario_counterpart->Evaluate(x, &solver);
    if (!scenario_value.ok()) return scenario_value.status();
    StatusOr<RobustEvaluation> kernel_value = kernel_counterpart->Evaluate(x, &solver);
    if (!kernel_value.ok()) return kernel_value.status();
    band.push_back({x1, exponential->Eval(x, Eigen::Vector2d::Zero()), scenario_value->robust_value,
                    kernel_value->robust_value});
  }
  return band;
}

}  // namespace drc::cli
