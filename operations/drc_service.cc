#include "operations/drc_service.h"

#include <cmath>

#include "operations/request_builder.h"
#include "solvers/constraints/expression_constraint.h"
#include "solvers/kernel/bootstrap_radius.h"
#include "solvers/kernel/gaussian_kernel.h"
#include "solvers/program/scenario_program.h"
#include "solvers/robust/robust_counterpart.h"
#include "solvers/robust/scenario_bounds.h"

namespace drc::operations {
namespace {

// The most Gram lookups (resamples * rows^2 multiply-adds) one bootstrap
// radius may cost: 0.3 s of a worker measured at N = 1000, B = 2000; at
// N = 5000, B = 80 it is 2.9 s, most of it the Gram matrix and the median
// heuristic, well inside the default 10 s deadline.
constexpr double kMaxBootstrapLookups = 2e9;

Status TooLarge(const std::string& field, const std::string& what, int limit) {
  return Status(StatusCode::kResourceExhausted, what + " exceeds the limit of " + std::to_string(limit), field);
}

api::KernelCertificateModel ToModel(const KernelCertificate& certificate) {
  api::KernelCertificateModel model;
  model.f0 = certificate.f0;
  model.alpha = FromEigen(certificate.alpha);
  model.bandwidth = certificate.bandwidth;
  model.support_points = FromEigen(certificate.support_points);
  model.rkhs_norm = certificate.rkhs_norm;
  return model;
}

}  // namespace

Status DrcService::CheckSamples(const api::Matrix& samples, const std::string& field) const {
  if (samples.empty()) return Status::Invalid(field, "must have at least one row");
  if (static_cast<int>(samples.size()) > limits_.max_scenarios) {
    return TooLarge(field, "the number of rows", limits_.max_scenarios);
  }
  if (static_cast<int>(samples[0].size()) > limits_.max_dimension) {
    return TooLarge(field + "/0", "the dimension", limits_.max_dimension);
  }
  return Status();
}

StatusOr<api::TightenResponse> DrcService::Tighten(const api::TightenRequest& request) {
  DRC_RETURN_IF_ERROR(CheckSamples(request.scenarios, "/scenarios"));
  if (static_cast<int>(request.points.size()) > limits_.max_points) {
    return TooLarge("/points", "the number of points", limits_.max_points);
  }
  const int m = static_cast<int>(request.scenarios[0].size());
  const int n = request.points.empty() ? ImpliedDecisionDimension(request.constraint)
                                       : static_cast<int>(request.points[0].size());
  if (n > limits_.max_dimension) return TooLarge("/points/0", "the dimension", limits_.max_dimension);
  for (size_t i = 0; i < request.points.size(); ++i) {
    if (static_cast<int>(request.points[i].size()) != n) {
      return Status::Invalid("/points/" + std::to_string(i), "has " + std::to_string(request.points[i].size()) +
                                                                 " entries but point 0 has " + std::to_string(n));
    }
  }
  DRC_RETURN_IF_ERROR(CheckScenarioWidthUsed(request.constraint, m, "/scenarios"));
  StatusOr<std::shared_ptr<const UncertainConstraint>> constraint =
      BuildConstraint(request.constraint, n, m, "/constraint");
  if (!constraint.ok()) return constraint.status();
  StatusOr<RobustMethod> method = BuildMethod(request.method, "/method");
  if (!method.ok()) return method.status();
  StatusOr<RobustCounterpart> counterpart =
      RobustCounterpart::Create(*constraint, ToEigen(request.scenarios), *method);
  if (!counterpart.ok()) return counterpart.status();

  api::TightenResponse response;
  response.method = request.method;
  response.epsilon = method->kind == RobustMethodKind::kScenario ? 0 : method->epsilon;
  response.scenario_count = static_cast<int>(request.scenarios.size());
  if (const LinearTighteningResult* closed = counterpart->linear_closed_form()) {
    response.linear = api::LinearTightening{FromEigen(closed->a), closed->b_tightened, std::nullopt};
    if (method->kind == RobustMethodKind::kKernel) response.linear->status = SolveStatusName(closed->kernel_status);
  }
  for (size_t i = 0; i < request.points.size(); ++i) {
    StatusOr<RobustEvaluation> evaluation = counterpart->Evaluate(ToEigen(request.points[i]), &backend_);
    if (!evaluation.ok()) {
      // A method parameter that fails at this point is the method's field.
      if (evaluation.status().field().rfind("/method", 0) == 0) return evaluation.status();
      return evaluation.status().WithFieldPrefix("/points/" + std::to_string(i));
    }
    api::TightenPoint point;
    point.x = request.points[i];
    point.scenario_value = evaluation->scenario_value;
    point.regularizer = evaluation->regularizer;
    point.robust_value = evaluation->robust_value;
    point.satisfied = evaluation->robust_value <= 0;
    point.argmax_scenario = evaluation->argmax_scenario;
    point.gradient = FromEigen(evaluation->gradient);
    if (evaluation->certificate) point.certificate = ToModel(*evaluation->certificate);
    if (method->kind == RobustMethodKind::kKernel) point.status = SolveStatusName(evaluation->kernel_status);
    response.points.push_back(std::move(point));
  }
  return response;
}

StatusOr<api::SolveResponse> DrcService::Solve(const api::SolveRequest& request) {
  const int n = request.variables.dimension;
  if (n < 1) return Status::Invalid("/variables/dimension", "must be at least 1");
  if (n > limits_.max_variables) return TooLarge("/variables/dimension", "the dimension", limits_.max_variables);
  if (static_cast<int>(request.constraints.size()) > limits_.max_constraints) {
    return TooLarge("/constraints", "the number of constraints", limits_.max_constraints);
  }
  ScenarioProgram program(n);
  const double infinity = std::numeric_limits<double>::infinity();
  Eigen::VectorXd lower = request.variables.lower.empty() ? Eigen::VectorXd::Constant(n, -infinity)
                                                          : ToEigen(request.variables.lower);
  Eigen::VectorXd upper = request.variables.upper.empty() ? Eigen::VectorXd::Constant(n, infinity)
                                                          : ToEigen(request.variables.upper);
  DRC_RETURN_IF_ERROR(program.SetBounds(lower, upper).WithFieldPrefix("/variables"));
  if (!request.variables.initial.empty()) {
    DRC_RETURN_IF_ERROR(program.SetInitialGuess(ToEigen(request.variables.initial)).WithFieldPrefix("/variables"));
  }
  if (request.objective.expr) {
    StatusOr<std::unique_ptr<ExpressionConstraint>> objective =
        ExpressionConstraint::Create(*request.objective.expr, n, 0);
    if (!objective.ok()) return objective.status().WithFieldPrefix("/objective/expr");
    DRC_RETURN_IF_ERROR(program.SetObjective(std::move(*objective)).WithFieldPrefix("/objective"));
  } else if (request.objective.quadratic) {
    const api::QuadraticObjective& quadratic = *request.objective.quadratic;
    DRC_RETURN_IF_ERROR(program
                            .SetQuadraticObjective(ToEigen(quadratic.H, n), ToEigen(quadratic.c), quadratic.constant)
                            .WithFieldPrefix("/objective/quadratic"));
  }
  for (size_t c = 0; c < request.constraints.size(); ++c) {
    const api::ProgramConstraintSpec& spec = request.constraints[c];
    const std::string pointer = "/constraints/" + std::to_string(c);
    const int k = spec.variables.empty() ? n : static_cast<int>(spec.variables.size());
    if (spec.scenarios.empty()) {
      StatusOr<std::shared_ptr<const UncertainConstraint>> plain =
          BuildConstraint(spec.constraint, k, 0, pointer + "/constraint");
      if (!plain.ok()) return plain.status();
      DRC_RETURN_IF_ERROR(
          program.AddPlainConstraint(*plain, spec.variables, spec.equality).WithFieldPrefix(pointer));
      continue;
    }
    DRC_RETURN_IF_ERROR(CheckSamples(spec.scenarios, pointer + "/scenarios"));
    const int m = static_cast<int>(spec.scenarios[0].size());
    DRC_RETURN_IF_ERROR(CheckScenarioWidthUsed(spec.constraint, m, pointer + "/scenarios"));
    StatusOr<std::shared_ptr<const UncertainConstraint>> uncertain =
        BuildConstraint(spec.constraint, k, m, pointer + "/constraint");
    if (!uncertain.ok()) return uncertain.status();
    StatusOr<RobustMethod> method = BuildMethod(spec.method, pointer + "/method");
    if (!method.ok()) return method.status();
    StatusOr<RobustCounterpart> counterpart =
        RobustCounterpart::Create(*uncertain, ToEigen(spec.scenarios), *method);
    if (!counterpart.ok()) return counterpart.status().WithFieldPrefix(pointer);
    DRC_RETURN_IF_ERROR(program.AddRobustConstraint(std::move(*counterpart), spec.variables).WithFieldPrefix(pointer));
  }
  ScenarioProgramResult result;
  StatusOr<SolverOptions> options = BuildSolveOptions(request.options);
  if (!options.ok()) return options.status();
  DRC_RETURN_IF_ERROR(SolveScenarioProgram(program, *options, &backend_, &result));
  api::SolveResponse response;
  response.status = SolveStatusName(result.status);
  response.x = FromEigen(result.x);
  response.objective = result.objective;
  for (const ProgramConstraintReport& report : result.constraints) {
    response.constraints.push_back({report.robust_value, -report.robust_value, report.satisfied});
  }
  response.iterations = result.iterations;
  response.solve_time_ms = result.solve_time_ms;
  response.solver = result.solver;
  response.kkt_residual = result.kkt_residual;
  return response;
}

StatusOr<api::ScenarioCountResponse> DrcService::ScenarioCount(const api::ScenarioCountRequest& request) {
  StatusOr<drc::ScenarioCount> counts = ScenarioCounts(request.level, request.beta, request.dimension);
  if (!counts.ok()) return counts.status();
  return api::ScenarioCountResponse{counts->simplified_bound, counts->simplified, counts->exact};
}

StatusOr<api::MmdResponse> DrcService::Mmd(const api::MmdRequest& request) {
  DRC_RETURN_IF_ERROR(CheckSamples(request.x, "/x"));
  DRC_RETURN_IF_ERROR(CheckSamples(request.y, "/y"));
  const Eigen::MatrixXd x = ToEigen(request.x), y = ToEigen(request.y);
  double bandwidth = 0;
  if (request.bandwidth) {
    bandwidth = *request.bandwidth;
  } else {
    // The median heuristic over both samples pooled.
    Eigen::MatrixXd pooled(x.rows() + y.rows(), x.cols());
    if (x.cols() != y.cols()) return Status::Invalid("/y", "rows have " + std::to_string(y.cols()) + " entries but rows of x have " + std::to_string(x.cols()));
    pooled << x, y;
    StatusOr<double> median = MedianHeuristicBandwidth(pooled);
    if (!median.ok()) return median.status().WithFieldPrefix("/bandwidth");
    bandwidth = *median;
  }
  StatusOr<double> mmd2 = UnbiasedMmdSquared(x, y, bandwidth);
  if (!mmd2.ok()) return mmd2.status();
  return api::MmdResponse{*mmd2, MmdFromSquared(*mmd2), bandwidth};
}

StatusOr<api::RadiusResponse> DrcService::Radius(const api::RadiusRequest& request) {
  api::RadiusResponse response;
  response.method = request.method;
  const bool bootstrap = request.method == "bootstrap";
  if (!bootstrap && request.method != "lemma1") return Status::Invalid("/method", "must be lemma1 or bootstrap");
  if (bootstrap) {
    DRC_RETURN_IF_ERROR(CheckSamples(request.samples, "/samples"));
    const int rows = static_cast<int>(request.samples.size());
    if (request.n != rows) {
      return Status::Invalid("/n", "must equal the number of rows of samples (" + std::to_string(rows) + ")");
    }
    // B resamples cost B N^2 multiply-adds on the Gram matrix; a request at
    // the decoder's bounds (B = 1e5, N = 5000) would hold a worker for hours.
    const double squared_rows = static_cast<double>(rows) * rows;
    if (request.resamples * squared_rows > kMaxBootstrapLookups) {
      return Status(StatusCode::kResourceExhausted,
                    "resamples * rows^2 exceeds the limit of 2e9 Gram lookups: at most " +
                        std::to_string(static_cast<long long>(kMaxBootstrapLookups / squared_rows)) +
                        " resamples for " + std::to_string(rows) + " samples",
                    "/resamples");
    }
  } else {
    StatusOr<double> radius = MmdBallRadius(request.n, request.alpha, request.kernel_bound);
    if (!radius.ok()) return radius.status();
    response.concentration = *radius;
  }
  // The shift before the bootstrap, so that a bad shift costs no resampling.
  if (request.shift) {
    DRC_RETURN_IF_ERROR(CheckSamples(request.shift->train, "/shift/train"));
    DRC_RETURN_IF_ERROR(CheckSamples(request.shift->test, "/shift/test"));
    // Only its shift term is used: the concentration is the method's, and
    // eq. eps_verify's triangle inequality holds for either.
    StatusOr<ShiftedRadius> shifted =
        ShiftedMmdRadius(request.n, request.alpha, 1.0, ToEigen(request.shift->train), ToEigen(request.shift->test),
                         request.shift->bandwidth);
    if (!shifted.ok()) return shifted.status();
    response.shift_mmd = shifted->shift_mmd;
  }
  if (bootstrap) {
    BootstrapRadiusOptions options;
    options.resamples = request.resamples;
    options.alpha = request.alpha;
    options.seed = request.seed;
    options.bandwidth = request.bandwidth;
    StatusOr<BootstrapRadius> radius = BootstrapMmdRadius(ToEigen(request.samples), options);
    if (!radius.ok()) return radius.status();
    response.concentration = radius->epsilon;
    response.resamples = radius->resamples;
    response.bandwidth = radius->bandwidth;
  }
  response.epsilon = response.concentration + response.shift_mmd;
  return response;
}

}  // namespace drc::operations
