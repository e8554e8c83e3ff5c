#include "solvers/backend/nlp_backend.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace drc {
namespace {

/// The iterations the SQP runs at most, whatever the caller allows Ipopt.
constexpr int kSqpMaxIterations = 200;
/// The real-time iteration count's upper bound.
constexpr int kMaxRealTimeIterations = 100;

}  // namespace

bool IsRealTimeAnswer(const SolverOptions& options, const NlpSolution& solution) {
  return options.real_time_iterations > 0 && solution.status == SolveStatus::kIterationLimit &&
         solution.constraint_violation <= kRealTimeFeasibility;
}

const char* SolverChoiceName(SolverChoice choice) {
  switch (choice) {
    case SolverChoice::kAuto: return "auto";
    case SolverChoice::kSqp: return "sqp";
    case SolverChoice::kIpopt: return "ipopt";
  }
  return "auto";
}

StatusOr<SolverChoice> ParseSolverChoice(const std::string& name) {
  for (SolverChoice choice : {SolverChoice::kAuto, SolverChoice::kSqp, SolverChoice::kIpopt}) {
    if (name == SolverChoiceName(choice)) return choice;
  }
  return Status::Invalid("", "solver must be \"auto\", \"sqp\" or \"ipopt\", not \"" + name + "\"");
}

Status SolverOptions::Validate() const {
  const auto fail = [](const char* message) { return Status::Invalid("", message); };
  if (solver != SolverChoice::kAuto && solver != SolverChoice::kSqp && solver != SolverChoice::kIpopt) {
    return fail("solver must be \"auto\", \"sqp\" or \"ipopt\"");
  }
  if (!(tolerance > 0) || !std::isfinite(tolerance)) return fail("tolerance must be a positive number");
  if (max_iterations < 0) return fail("max_iterations must not be negative");
  if (!(time_limit_s > 0) || !std::isfinite(time_limit_s)) return fail("time_limit_s must be positive");
  if (print_level < 0 || print_level > 12) return fail("print_level must be between 0 and 12");
  if (real_time_iterations < 0 || real_time_iterations > kMaxRealTimeIterations) {
    return fail("real_time_iterations must be between 0 and 100");
  }
  return Status();
}

IpoptOptions SolverOptions::ForIpopt() const {
  IpoptOptions ipopt;
  ipopt.tolerance = tolerance;
  ipopt.max_iterations = max_iterations;
  ipopt.time_limit_s = time_limit_s;
  ipopt.print_level = print_level;
  return ipopt;
}

SqpOptions SolverOptions::ForSqp() const {
  SqpOptions sqp;
  sqp.tolerance = tolerance;
  sqp.max_iterations = std::min(max_iterations, kSqpMaxIterations);
  sqp.time_limit_s = time_limit_s;
  sqp.real_time_iterations = real_time_iterations;
  sqp.print_level = print_level;
  return sqp;
}

Status NlpBackend::Solve(const NonlinearProgram& program, const SolverOptions& options,
                         const NlpWarmStart* warm_start, NlpSolution* solution) {
  if (Status valid = options.Validate(); !valid.ok()) return valid.WithFieldPrefix("/options");
  const auto start = std::chrono::steady_clock::now();
  IpoptOptions ipopt_options = options.ForIpopt();
  // Fewer iterations from a warm start (see IpoptOptions::adaptive_barrier).
  ipopt_options.adaptive_barrier = warm_start != nullptr;
  if (options.solver == SolverChoice::kIpopt) {
    return ipopt_.Solve(program, ipopt_options, warm_start, solution);
  }
  DRC_RETURN_IF_ERROR(sqp_.Solve(program, options.ForSqp(), warm_start, solution));
  if (options.solver == SolverChoice::kSqp || solution->status == SolveStatus::kOptimal ||
      IsRealTimeAnswer(options, *solution)) {
    return Status();
  }
  const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double remaining_s = options.time_limit_s - elapsed_s;
  if (!(remaining_s > 0)) return Status();  // no time left: the SQP's answer stands
  ipopt_options.time_limit_s = remaining_s;
  NlpSolution fallback;
  DRC_RETURN_IF_ERROR(ipopt_.Solve(program, ipopt_options, warm_start, &fallback));
  std::string log = std::move(solution->log);
  *solution = std::move(fallback);
  if (!log.empty()) solution->log = log + solution->log;
  solution->solve_time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return Status();
}

}  // namespace drc
