#include "solvers/sqp/sqp_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdio>

#include "solvers/sqp/sqp_subproblem_internal.h"

namespace drc {

using sqp_internal::KktMeasure;
using sqp_internal::Multipliers;
using sqp_internal::PointEvaluation;
using sqp_internal::SqpSubproblem;

namespace {

using Clock = std::chrono::steady_clock;

// Armijo's sufficient-decrease fraction and the line search's floor.
constexpr double kArmijo = 1e-4;
constexpr double kSmallestStep = 1e-8;
// How far into the cone's interior a QP's warm start is moved: small, so
// that the start stays near the solution it comes from (1e-2 and 1e-3 cost
// one more iteration on an MPC step, 1e-5 gave more outliers), and at least
// kWarmStartMarginPerViolation times the point's constraint violation. At
// d = 0 a violated row's slack is h < 0, moved to the margin, while its
// multiplier is the last QP's: a start that far from the central path
// needed more iterations than the QP's own cold start. As far inside as the
// point is infeasible, it needs fewer: the interior-point iterations of the
// cold MPC steps went 28 -> 22 (Kernel DRC), 21 -> 18 (gradient) and 16 ->
// 13 (scenario), their second QP now warm (0.2 and 0.5 gave 22-25, 17, 14).
constexpr double kWarmStartMargin = 1e-4;
constexpr double kWarmStartMarginPerViolation = 0.3;
// A cold solve's QP tolerance (SqpOptions::inexact_cold_qps): this times
// the KKT residual, at most this, and exact below a residual of
// kExactQpsBelow.
constexpr double kLoosestQpTolerance = 1e-1;
constexpr double kExactQpsBelow = 1e-3;
// The largest constraint violation at which a QP starts from the SQP's
// multipliers: from a point that far off feasibility the step is long and the
// QP's own start (its least-squares point) needs half the iterations (far
// starts of Kernel DRC, violated by 4 to 1e3, took 203 iterations cold and
// 353 warm). Below it the margin above grows with the violation: the second
// QP of a cold solve starts 0.26 (Kernel DRC) to 0.49 (gradient) off.
constexpr double kWarmStartViolation = 1;

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

void AppendLog(std::string* log, const char* format, ...) __attribute__((format(printf, 2, 3)));
void AppendLog(std::string* log, const char* format, ...) {
  char line[256];
  va_list arguments;
  va_start(arguments, format);
  std::vsnprintf(line, sizeof line, format, arguments);
  va_end(arguments);
  *log += line;
}

}  // namespace

Status SqpOptions::Validate() const {
  auto fail = [](const char* message) { return Status::Invalid("", message); };
  if (!(tolerance > 0) || tolerance >= 1) return fail("tolerance must be in (0, 1)");
  if (max_iterations < 0) return fail("max_iterations must not be negative");
  if (!(time_limit_s > 0) || !std::isfinite(time_limit_s)) return fail("time_limit_s must be positive");
  if (real_time_iterations < 0 || real_time_iterations > 100) return fail("real_time_iterations must be in 0..100");
  if (print_level < 0 || print_level > 12) return fail("print_level must be in 0..12");
  return Status();
}

/// The subproblem's layout and its QP solver, kept for the next solve of a
/// program with the same structure.
class SqpWorkspace {
 public:
  explicit SqpWorkspace(const NonlinearProgram& program) : subproblem(program) {}
  SqpSubproblem subproblem;
  ConicQpSolver qp;
  bool qp_ready = false;
};

SqpSolver::SqpSolver() = default;
SqpSolver::~SqpSolver() = default;

Status SqpSolver::Solve(const NonlinearProgram& program, const SqpOptions& options, const NlpWarmStart* warm_start,
                        NlpSolution* solution) {
  const Clock::time_point start = Clock::now();
  if (Status valid = options.Validate(); !valid.ok()) return valid.WithFieldPrefix("/options");
  DRC_RETURN_IF_ERROR(CheckProgramAndWarmStart(program, warm_start));
  const int m = program.num_constraints();
  if (workspace_ == nullptr || !workspace_->subproblem.Matches(program)) {
    workspace_ = std::make_unique<SqpWorkspace>(program);
  } else {
    workspace_->subproblem.ReadBounds(program);
  }
  SqpSubproblem& subproblem = workspace_->subproblem;
  const auto deadline =
      start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.time_limit_s));
  ConicQpSettings qp_settings;
  qp_settings.deadline = deadline;

  *solution = NlpSolution{};
  solution->solver = "sqp";
  std::string& log = solution->log;
  Eigen::VectorXd w = warm_start != nullptr ? warm_start->w : program.InitialGuess();
  subproblem.Clip(&w);
  Multipliers multipliers = subproblem.InitialMultipliers(warm_start, w);
  PointEvaluation point, trial;
  auto finish = [&](SolveStatus status, const char* reason, const KktMeasure& measure) {
    solution->status = status;
    solution->backend_status = reason;
    solution->w = point.w;
    solution->objective = point.objective;
    solution->constraint_values = point.constraints;
    solution->constraint_multipliers = multipliers.constraints;
    solution->bound_lower_multipliers = multipliers.bound_lower;
    solution->bound_upper_multipliers = multipliers.bound_upper;
    solution->kkt_residual = measure.overall;
    solution->constraint_violation = measure.violation;
    solution->solve_time_ms = MillisecondsSince(start);
    if (options.print_level > 0) AppendLog(&log, "sqp: %s after %d iterations\n", reason, solution->iterations);
    return Status();
  };
  if (!subproblem.Evaluate(program, w, &point)) {
    point.w = w;
    point.constraints = Eigen::VectorXd::Zero(m);
    return finish(SolveStatus::kNumericalError, "not_finite_at_start", KktMeasure{});
  }
  // Multipliers that mean something: a warm start's, then every QP's.
  bool multipliers_known = warm_start != nullptr && warm_start->constraint_multipliers.size() == m;
  // (Real-time iterations stop after a fixed count: their QPs are exact.)
  bool inexact_qps = options.inexact_cold_qps && !multipliers_known && options.real_time_iterations == 0;
  const double exact_qp_tolerance = qp_settings.tolerance;
  Eigen::VectorXd last_jacobian, last_hessian;  // the model of the last iteration (for inexact_qps)
  Eigen::VectorXd warm_x, warm_y, warm_z;
  const int iteration_cap = options.real_time_iterations > 0 ? options.real_time_iterations : options.max_iterations;
  double penalty = 0;
  ConicQpSolution step;  // outside the loop: its vectors are reused
  for (int iteration = 0;; ++iteration) {
    const KktMeasure measure = subproblem.Measure(point, multipliers);
    if (options.print_level > 0) {
      AppendLog(&log, "sqp %3d f %+.10e kkt %.2e (stat %.2e viol %.2e compl %.2e)\n", iteration, point.objective,
                measure.overall, measure.stationarity, measure.violation, measure.complementarity);
    }
    if (measure.overall <= options.tolerance) return finish(SolveStatus::kOptimal, "converged", measure);
    if (iteration >= iteration_cap) return finish(SolveStatus::kIterationLimit, "iteration_limit", measure);
    if (Clock::now() >= deadline) return finish(SolveStatus::kTimeLimit, "time_limit", measure);

    // The subproblem; an unbounded or singular one (curvature the
    // convexification left at zero along a free direction) is retried with
    // a growing proximal shift.
    subproblem.FillConstraints(point);
    for (double shift : {0.0, 1e-3, 1e-1, 10.0}) {
      if (!subproblem.FillHessian(program, point, multipliers, shift)) {
        return finish(SolveStatus::kNumericalError, "hessian_not_finite", measure);
      }
      if (inexact_qps && shift == 0.0) {
        // A model that did not change from the last iteration (linear
        // constraints, a quadratic objective) is the problem itself: its
        // exact QP ends the solve.
        if (iteration > 0 && point.jacobian_values == last_jacobian && subproblem.hessian_values() == last_hessian) {
          inexact_qps = false;
        } else {
          last_jacobian = point.jacobian_values;
          last_hessian = subproblem.hessian_values();
        }
      }
      // Loose far away; exact once the residual is small (the last QPs
      // decide how close the answer is to the boundary of its cones).
      qp_settings.tolerance =
          inexact_qps && measure.overall > kExactQpsBelow
              ? std::clamp(kLoosestQpTolerance * measure.overall, exact_qp_tolerance, kLoosestQpTolerance)
              : exact_qp_tolerance;
      ConicQp& qp = subproblem.qp();
      if (!workspace_->qp_ready) {
        DRC_RETURN_IF_ERROR(workspace_->qp.Setup(qp, qp_settings));
        workspace_->qp_ready = true;
      } else {
        DRC_RETURN_IF_ERROR(workspace_->qp.UpdateSettings(qp_settings));
        DRC_RETURN_IF_ERROR(workspace_->qp.UpdateVectors(qp.q, qp.b, qp.h));
        DRC_RETURN_IF_ERROR(workspace_->qp.UpdateMatrices(qp.P, qp.A, qp.G));
      }
      const bool warm = options.warm_start_qp && multipliers_known && measure.violation <= kWarmStartViolation;
      if (warm) {
        // d = 0 leaves the linearization's slacks at h.
        subproblem.QpDualsFrom(multipliers, &warm_y, &warm_z);
        warm_x.setZero(qp.q.size());
        const double margin = std::max(kWarmStartMargin, kWarmStartMarginPerViolation * measure.violation);
        DRC_RETURN_IF_ERROR(workspace_->qp.WarmStart(warm_x, warm_y, warm_z, qp.h, margin));
      }
      DRC_RETURN_IF_ERROR(workspace_->qp.Solve(&step));
      if (warm && step.status != ConicQpStatus::kOptimal && step.status != ConicQpStatus::kTimeLimit) {
        if (options.print_level > 0) {
          AppendLog(&log, "    qp %s from the warm start, solved again cold\n", ConicQpStatusName(step.status));
        }
        DRC_RETURN_IF_ERROR(workspace_->qp.Solve(&step));
      }
      if (step.status != ConicQpStatus::kDualInfeasible && step.status != ConicQpStatus::kNumericalError) break;
    }
    ++solution->iterations;
    if (options.print_level > 0) {
      AppendLog(&log, "    qp %s after %d iterations (tolerance %.0e; residuals %.1e %.1e, gap %.1e)\n",
                ConicQpStatusName(step.status), step.iterations, qp_settings.tolerance, step.primal_residual,
                step.dual_residual, step.gap);
    }
    switch (step.status) {
      case ConicQpStatus::kOptimal:
      case ConicQpStatus::kReducedAccuracy: break;
      case ConicQpStatus::kPrimalInfeasible:
        return finish(SolveStatus::kInfeasible, "subproblem_infeasible", measure);
      case ConicQpStatus::kTimeLimit: return finish(SolveStatus::kTimeLimit, "time_limit", measure);
      case ConicQpStatus::kDualInfeasible:
      case ConicQpStatus::kIterationLimit:
      case ConicQpStatus::kNumericalError:
        return finish(SolveStatus::kNumericalError, ConicQpStatusName(step.status), measure);
    }
    const Multipliers target = subproblem.MultipliersFrom(step);
    multipliers_known = true;

    // l1 merit f + penalty * infeasibility, the penalty above every
    // multiplier so that the QP's step is a descent direction for it.
    penalty = std::max(penalty, 1.5 * target.constraints.lpNorm<Eigen::Infinity>() + 1e-8);
    const double infeasibility = subproblem.Infeasibility(point);
    const double merit = point.objective + penalty * infeasibility;
    const double slope = point.gradient.dot(step.x) - penalty * infeasibility;
    double alpha = 1;
    bool accepted = false;
    for (; alpha >= kSmallestStep; alpha *= 0.5) {
      Eigen::VectorXd next = point.w + alpha * step.x;
      subproblem.Clip(&next);
      if (!subproblem.Evaluate(program, next, &trial)) continue;
      const double trial_merit = trial.objective + penalty * subproblem.Infeasibility(trial);
      // Rounding: near the solution both sides agree to the last digits.
      const double noise = 1e-12 * (1 + std::abs(merit));
      if (trial_merit <= merit + kArmijo * alpha * std::min(slope, 0.0) + noise) {
        accepted = true;
        break;
      }
    }
    if (!accepted) return finish(SolveStatus::kNumericalError, "line_search_failed", measure);
    std::swap(point, trial);
    multipliers.constraints += alpha * (target.constraints - multipliers.constraints);
    multipliers.bound_lower += alpha * (target.bound_lower - multipliers.bound_lower);
    multipliers.bound_upper += alpha * (target.bound_upper - multipliers.bound_upper);
    for (size_t c = 0; c < target.cones.size(); ++c) {
      multipliers.cones[c] += alpha * (target.cones[c] - multipliers.cones[c]);
    }
  }
}

}  // namespace drc
