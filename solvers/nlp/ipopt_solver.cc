#include "solvers/nlp/ipopt_solver.h"

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>

#include "solvers/nlp/ipopt_solver_internal.h"

namespace drc {
namespace {

using Clock = std::chrono::steady_clock;

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

const char* ReturnStatusName(Ipopt::ApplicationReturnStatus status) {
  switch (status) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception: return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory: return "Insufficient_Memory";
    case Ipopt::Internal_Error: return "Internal_Error";
  }
  return "Unknown";
}

// Violation of the bounds and constraints at the returned point, so that a
// "restoration failed" can be told apart from a genuinely infeasible problem.
double ConstraintViolation(const NonlinearProgram& program, const NlpSolution& solution) {
  Eigen::VectorXd w_lower, w_upper, g_lower, g_upper;
  program.Bounds(&w_lower, &w_upper, &g_lower, &g_upper);
  double violation = 0;
  for (int i = 0; i < solution.w.size(); ++i) {
    violation = std::max({violation, w_lower[i] - solution.w[i], solution.w[i] - w_upper[i]});
  }
  for (int i = 0; i < solution.constraint_values.size(); ++i) {
    const double g = solution.constraint_values[i];
    violation = std::max({violation, g_lower[i] - g, g - g_upper[i]});
  }
  return violation;
}

}  // namespace

Status IpoptOptions::Validate() const {
  const auto fail = [](const char* message) { return Status::Invalid("", message); };
  if (!(tolerance > 0) || !std::isfinite(tolerance)) return fail("tolerance must be a positive number");
  if (max_iterations < 0) return fail("max_iterations must not be negative");
  if (!(time_limit_s > 0) || !std::isfinite(time_limit_s)) return fail("time_limit_s must be positive");
  if (print_level < 0 || print_level > 12) return fail("print_level must be between 0 and 12");
  if (!(bound_relax_factor >= 0) || !std::isfinite(bound_relax_factor)) {
    return fail("bound_relax_factor must not be negative");
  }
  return Status();
}

NlpWarmStart NlpSolution::AsWarmStart() const {
  return NlpWarmStart{w, bound_lower_multipliers, bound_upper_multipliers, constraint_multipliers};
}

void StringJournal::PrintImpl(Ipopt::EJournalCategory, Ipopt::EJournalLevel, const char* str) {
  text += str;
}

void StringJournal::PrintfImpl(Ipopt::EJournalCategory, Ipopt::EJournalLevel, const char* format, va_list ap) {
  char buffer[1024];
  va_list copy;
  va_copy(copy, ap);
  const int length = std::vsnprintf(buffer, sizeof buffer, format, copy);
  va_end(copy);
  if (length < 0) return;
  if (static_cast<size_t>(length) < sizeof buffer) {
    text.append(buffer, static_cast<size_t>(length));
    return;
  }
  std::string large(static_cast<size_t>(length) + 1, '\0');
  std::vsnprintf(large.data(), large.size(), format, ap);
  large.pop_back();
  text += large;
}

IpoptApplicationHolder::IpoptApplicationHolder()
    // No console journal: drc never prints to stdout.
    : application(new Ipopt::IpoptApplication(/*create_console_out=*/false)) {}

ProgramAdapter::ProgramAdapter(const NonlinearProgram& program, const NlpWarmStart* warm_start,
                               Clock::time_point deadline, NlpSolution* solution)
    : program_(program), warm_start_(warm_start), deadline_(deadline), solution_(solution) {}

bool ProgramAdapter::get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g,
                                  Ipopt::Index& nnz_h_lag, IndexStyleEnum& index_style) {
  n = program_.num_variables();
  m = program_.num_constraints();
  nnz_jac_g = static_cast<Ipopt::Index>(program_.JacobianStructure().size());
  nnz_h_lag = static_cast<Ipopt::Index>(program_.HessianStructure().size());
  index_style = C_STYLE;
  return true;
}

bool ProgramAdapter::get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m,
                                     Ipopt::Number* g_l, Ipopt::Number* g_u) {
  Eigen::VectorXd w_lower, w_upper, g_lower, g_upper;
  program_.Bounds(&w_lower, &w_upper, &g_lower, &g_upper);
  // Ipopt reads +-1e19 as infinite.
  auto copy = [](const Eigen::VectorXd& from, Ipopt::Number* to, Ipopt::Index size) {
    for (Ipopt::Index i = 0; i < size; ++i) to[i] = std::clamp(from[i], -1e19, 1e19);
  };
  copy(w_lower, x_l, n);
  copy(w_upper, x_u, n);
  copy(g_lower, g_l, m);
  copy(g_upper, g_u, m);
  return true;
}

bool ProgramAdapter::get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z,
                                        Ipopt::Number* z_L, Ipopt::Number* z_U, Ipopt::Index m,
                                        bool init_lambda, Ipopt::Number* lambda) {
  if (init_x) {
    const Eigen::VectorXd start = warm_start_ != nullptr ? warm_start_->w : program_.InitialGuess();
    Eigen::Map<Eigen::VectorXd>(x, n) = start;
  }
  if (init_z) {
    if (warm_start_ == nullptr) return false;
    Eigen::Map<Eigen::VectorXd>(z_L, n) = warm_start_->bound_lower_multipliers;
    Eigen::Map<Eigen::VectorXd>(z_U, n) = warm_start_->bound_upper_multipliers;
  }
  if (init_lambda) {
    if (warm_start_ == nullptr) return false;
    Eigen::Map<Eigen::VectorXd>(lambda, m) = warm_start_->constraint_multipliers;
  }
  return true;
}

bool ProgramAdapter::eval_f(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number& obj_value) {
  point_ = Point(x);
  return program_.Objective(point_, &obj_value) && std::isfinite(obj_value);
}

bool ProgramAdapter::eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool, Ipopt::Number* grad_f) {
  point_ = Point(x);
  Eigen::VectorXd gradient;
  if (!program_.ObjectiveGradient(point_, &gradient) || !gradient.allFinite()) return false;
  Eigen::Map<Eigen::VectorXd>(grad_f, n) = gradient;
  return true;
}

bool ProgramAdapter::eval_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index m, Ipopt::Number* g) {
  point_ = Point(x);
  Eigen::VectorXd values;
  if (!program_.Constraints(point_, &values) || !values.allFinite()) return false;
  Eigen::Map<Eigen::VectorXd>(g, m) = values;
  return true;
}

bool ProgramAdapter::eval_jac_g(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Index, Ipopt::Index nele_jac,
                                Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) {
  if (values == nullptr) {
    const std::vector<SparseEntry> structure = program_.JacobianStructure();
    for (Ipopt::Index k = 0; k < nele_jac; ++k) {
      iRow[k] = structure[k].row;
      jCol[k] = structure[k].col;
    }
    return true;
  }
  point_ = Point(x);
  return program_.JacobianValues(point_, values) &&
         Eigen::Map<const Eigen::VectorXd>(values, nele_jac).allFinite();
}

bool ProgramAdapter::eval_h(Ipopt::Index, const Ipopt::Number* x, bool, Ipopt::Number obj_factor,
                            Ipopt::Index m, const Ipopt::Number* lambda, bool, Ipopt::Index nele_hess,
                            Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) {
  if (values == nullptr) {
    const std::vector<SparseEntry> structure = program_.HessianStructure();
    for (Ipopt::Index k = 0; k < nele_hess; ++k) {
      iRow[k] = structure[k].row;
      jCol[k] = structure[k].col;
    }
    return true;
  }
  point_ = Point(x);
  const Eigen::VectorXd multipliers = Eigen::Map<const Eigen::VectorXd>(lambda, m);
  return program_.HessianValues(point_, obj_factor, multipliers, values) &&
         Eigen::Map<const Eigen::VectorXd>(values, nele_hess).allFinite();
}

void ProgramAdapter::finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const Ipopt::Number* x,
                                       const Ipopt::Number* z_L, const Ipopt::Number* z_U, Ipopt::Index m,
                                       const Ipopt::Number* g, const Ipopt::Number* lambda,
                                       Ipopt::Number obj_value, const Ipopt::IpoptData*,
                                       Ipopt::IpoptCalculatedQuantities*) {
  solution_->w = Eigen::Map<const Eigen::VectorXd>(x, n);
  solution_->bound_lower_multipliers = Eigen::Map<const Eigen::VectorXd>(z_L, n);
  solution_->bound_upper_multipliers = Eigen::Map<const Eigen::VectorXd>(z_U, n);
  solution_->constraint_values = Eigen::Map<const Eigen::VectorXd>(g, m);
  solution_->constraint_multipliers = Eigen::Map<const Eigen::VectorXd>(lambda, m);
  solution_->objective = obj_value;
}

bool ProgramAdapter::intermediate_callback(Ipopt::AlgorithmMode, Ipopt::Index iter, Ipopt::Number,
                                           Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number,
                                           Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Index,
                                           const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) {
  solution_->iterations = iter;
  return Clock::now() < deadline_;
}

Status CheckProgramAndWarmStart(const NonlinearProgram& program, const NlpWarmStart* warm_start) {
  const int n = program.num_variables(), m = program.num_constraints();
  if (n <= 0) return Status::Invalid("", "the program has no variables");
  if (warm_start != nullptr &&
      (warm_start->w.size() != n || warm_start->bound_lower_multipliers.size() != n ||
       warm_start->bound_upper_multipliers.size() != n || warm_start->constraint_multipliers.size() != m)) {
    return Status(StatusCode::kInternal, "warm start does not match the program's sizes");
  }
  return Status();
}

IpoptSolver::IpoptSolver() : application_(std::make_unique<IpoptApplicationHolder>()) {}
IpoptSolver::~IpoptSolver() = default;

Status IpoptSolver::Solve(const NonlinearProgram& program, const IpoptOptions& options,
                          const NlpWarmStart* warm_start, NlpSolution* solution) {
  const Clock::time_point start = Clock::now();
  if (Status valid = options.Validate(); !valid.ok()) return valid.WithFieldPrefix("/options");
  DRC_RETURN_IF_ERROR(CheckProgramAndWarmStart(program, warm_start));
  const int n = program.num_variables();

  Ipopt::IpoptApplication& app = *application_->application;
  if (!application_->initialized) {
    // Initialize("") keeps Ipopt from reading ./ipopt.opt.
    if (app.Initialize("") != Ipopt::Solve_Succeeded) {
      return Status(StatusCode::kInternal, "Ipopt failed to initialize");
    }
    application_->initialized = true;
  }
  if (Ipopt::IsValid(application_->journal)) app.Jnlst()->DeleteAllJournals();
  application_->journal = nullptr;
  if (options.print_level > 0) {
    application_->journal = new StringJournal(static_cast<Ipopt::EJournalLevel>(options.print_level));
    app.Jnlst()->AddJournal(Ipopt::GetRawPtr(application_->journal));
  }

  Ipopt::OptionsList& list = *app.Options();
  list.SetStringValue("sb", "yes");
  list.SetIntegerValue("print_level", options.print_level);
  list.SetNumericValue("tol", options.tolerance);
  // Ipopt's default absolute violation (1e-4) is far looser than tol.
  list.SetNumericValue("constr_viol_tol", std::max(options.tolerance, 1e-10));
  list.SetIntegerValue("max_iter", options.max_iterations);
  list.SetNumericValue("max_cpu_time", options.time_limit_s);
  list.SetNumericValue("bound_relax_factor", options.bound_relax_factor);
  list.SetStringValue("mu_strategy", options.adaptive_barrier ? "adaptive" : "monotone");
  list.SetIntegerValue("mumps_pivot_order", 0);
  list.SetStringValue("hessian_approximation", "exact");
  if (warm_start != nullptr) {
    list.SetStringValue("warm_start_init_point", "yes");
    list.SetNumericValue("warm_start_bound_push", 1e-9);
    list.SetNumericValue("warm_start_bound_frac", 1e-9);
    list.SetNumericValue("warm_start_slack_bound_push", 1e-9);
    list.SetNumericValue("warm_start_slack_bound_frac", 1e-9);
    list.SetNumericValue("warm_start_mult_bound_push", 1e-9);
  } else {
    list.SetStringValue("warm_start_init_point", "no");
  }

  *solution = NlpSolution{};
  const auto deadline = start + std::chrono::duration_cast<Clock::duration>(
                                    std::chrono::duration<double>(options.time_limit_s));
  Ipopt::SmartPtr<ProgramAdapter> adapter =
      new ProgramAdapter(program, warm_start, deadline, solution);
  Ipopt::ApplicationReturnStatus status;
  try {
    status = app.OptimizeTNLP(Ipopt::GetRawPtr(adapter));
  } catch (const std::exception& error) {
    return Status(StatusCode::kInternal, std::string("Ipopt threw: ") + error.what());
  } catch (...) {
    return Status(StatusCode::kInternal, "Ipopt threw an unknown exception");
  }
  solution->solve_time_ms = MillisecondsSince(start);
  solution->backend_status = ReturnStatusName(status);
  if (Ipopt::IsValid(application_->journal)) solution->log = application_->journal->text;
  if (Ipopt::IsValid(app.Statistics())) {
    solution->iterations = app.Statistics()->IterationCount();
    Ipopt::Number dual, violation, complementarity, kkt_error;
    app.Statistics()->ScaledInfeasibilities(dual, violation, complementarity, kkt_error);
    solution->kkt_residual = kkt_error;
  }
  if (solution->w.size() != n) {
    // Ipopt stopped before it had a point (problem definition errors).
    if (status == Ipopt::Not_Enough_Degrees_Of_Freedom) {
      return Status::Invalid("", "the program has more equality constraints than variables");
    }
    if (status == Ipopt::Invalid_Number_Detected) {
      solution->status = SolveStatus::kNumericalError;
      solution->w = program.InitialGuess();
      return Status();
    }
    return Status(StatusCode::kInternal, std::string("Ipopt could not start: ") + solution->backend_status);
  }
  solution->constraint_violation = ConstraintViolation(program, *solution);

  switch (status) {
    case Ipopt::Solve_Succeeded:
    case Ipopt::Solved_To_Acceptable_Level:
      solution->status = SolveStatus::kOptimal;
      break;
    case Ipopt::Infeasible_Problem_Detected:
      solution->status = SolveStatus::kInfeasible;
      break;
    case Ipopt::Maximum_Iterations_Exceeded:
      solution->status = SolveStatus::kIterationLimit;
      break;
    case Ipopt::Maximum_CpuTime_Exceeded:
      solution->status = SolveStatus::kTimeLimit;
      break;
    case Ipopt::User_Requested_Stop:
      // Only the deadline (intermediate_callback) requests a stop.
      solution->status = SolveStatus::kTimeLimit;
      break;
    case Ipopt::Restoration_Failed:
      // Ipopt's restoration phase fails on most infeasible programs.
      solution->status = solution->constraint_violation > 1e-6 ? SolveStatus::kInfeasible
                                                               : SolveStatus::kNumericalError;
      break;
    case Ipopt::Insufficient_Memory:
    case Ipopt::Internal_Error:
    case Ipopt::Unrecoverable_Exception:
    case Ipopt::NonIpopt_Exception_Thrown:
    case Ipopt::Invalid_Option:
      return Status(StatusCode::kInternal, std::string("Ipopt failed: ") + solution->backend_status);
    default:
      solution->status = SolveStatus::kNumericalError;
      break;
  }
  return Status();
}

}  // namespace drc
