#include "api/working_set.h"

#include <algorithm>
#include <cstdio>
#include <string>
#include <variant>

#include "solvers/kernel/support_points.h"

namespace drc::api {
namespace {

// Bytes per item, from peak RSS measured on moderate sizes (README
// "Limits"): a worker idles at about 12 MB; an NLP row costs about 1.1 kB
// (Ipopt's per-row vectors and the KKT system), a Jacobian or Hessian entry
// 16 bytes (triplet and value), an entry of the kernel program's fill-in 28
// bytes in a controller's stages, 64 in a tighten's or solve's single
// program (the dense rows of h make MUMPS's factor dense in f0, beta); the
// tube MPC's objective Hessian is a dense (T (n + m))^2 matrix held about
// three times (24 bytes an entry), a solve's dense objective triangle 96
// bytes an entry with its fill; a stored error scenario value about 110
// bytes (the samples, their flattened copy, the reply's JSON array and its
// text), an experiment's in-memory one 10.
constexpr double kBaseBytes = 12e6;
constexpr double kRowBytes = 1100;
constexpr double kNonzeroBytes = 16;
constexpr double kStagedFillBytes = 28;
constexpr double kSingleFillBytes = 64;
constexpr double kDensePlanEntryBytes = 24;
constexpr double kDenseObjectiveEntryBytes = 96;
constexpr double kStoredScenarioValueBytes = 110;
constexpr double kSimulatedScenarioValueBytes = 10;
constexpr double kMatrixEntryBytes = 8;

// The sizes of one robust constraint over `variables` decision variables
// with `scenarios` scenarios of `uncertainty` coordinates.
struct Block {
  double rows = 0;
  double jacobian = 0;
  double hessian = 0;
  double fill = 0;
  double basis_bytes = 0;  // the kernel basis, per time index it is built for

  double SolveBytes(double fill_bytes = kSingleFillBytes) const {
    return kRowBytes * rows + kNonzeroBytes * (jacobian + hessian) + fill_bytes * fill;
  }
};

Block RobustBlock(const ConstraintSpec& constraint, const MethodSpec& method, double variables, double scenarios,
                  int uncertainty) {
  Block block;
  const double triangle = variables * (variables + 1) / 2;
  if (method.name == "kernel") {
    SupportGridOptions grid;
    grid.points_per_dim = method.grid.points_per_dim;
    const double support = scenarios + SupportGridPointCount(grid, std::max(uncertainty, 1));
    block.basis_bytes = kMatrixEntryBytes * (2 * scenarios * scenarios + 2 * support * scenarios);
    // A linear constraint's closed form still builds the basis once.
    if (std::holds_alternative<LinearSpec>(constraint)) {
      block.rows = 1;
      block.jacobian = variables;
      return block;
    }
    block.rows = scenarios + support + 1;
    block.jacobian = (scenarios + support) * (scenarios + 2) + support * variables;
    block.hessian = scenarios * (scenarios + 1) / 2 + support * triangle;
    block.fill = (scenarios + support) * (scenarios + support);
    return block;
  }
  if (std::holds_alternative<LinearSpec>(constraint)) {  // the closed form: one row
    block.rows = 1;
    block.jacobian = variables;
    return block;
  }
  const double copies = method.name == "gradient" ? 2 : 1;  // values and gradient norms
  block.rows = copies * scenarios;
  block.jacobian = copies * scenarios * (variables + 1);
  block.hessian = copies * scenarios * triangle;
  return block;
}

void AddSolve(const Block& block, double times, WorkingSetEstimate* estimate) {
  estimate->constraints += times * block.rows;
  estimate->jacobian_nonzeros += times * block.jacobian;
  estimate->hessian_nonzeros += times * block.hessian;
}

// Keeps the field whose share is the largest so far.
struct Attribution {
  double largest = -1;
  std::string field;
  void Add(double bytes, const std::string& pointer) {
    if (bytes > largest) {
      largest = bytes;
      field = pointer;
    }
  }
};

std::string ScenarioField(const ScenarioSourceSpec& scenarios) {
  if (std::holds_alternative<ScenarioCountSpec>(scenarios)) return "/scenarios/count";
  if (std::holds_alternative<ScenarioLevelSpec>(scenarios)) return "/scenarios/level";
  return "/scenarios/error_samples";
}

std::string Megabytes(double bytes) {
  char text[32];
  std::snprintf(text, sizeof text, "%.0f MB", bytes / 1e6);
  return text;
}

}  // namespace

WorkingSetEstimate EstimateControllerWorkingSet(const ControllerBodySpec& body, int scenario_count,
                                                int experiment_steps) {
  WorkingSetEstimate estimate;
  const double n = static_cast<double>(body.system.A.size());
  const double m = body.system.B.empty() ? 1.0 : static_cast<double>(body.system.B[0].size());
  const double horizon = body.horizon;
  const double count = scenario_count;
  const bool supplied = std::holds_alternative<ScenarioSamplesSpec>(body.scenarios);

  estimate.variables = horizon * (n + m);
  // The dense objective Hessian and the dynamics rows grow with the horizon.
  const double dynamics_rows = horizon * n;
  estimate.constraints = dynamics_rows;
  estimate.jacobian_nonzeros = dynamics_rows * (1 + m + n);
  double horizon_bytes = kDensePlanEntryBytes * estimate.variables * estimate.variables + kRowBytes * dynamics_rows +
                         kNonzeroBytes * estimate.jacobian_nonzeros;

  // Scenarios: e(0..2N) for a controller (stored and shipped as JSON), one
  // set when supplied, e(0..T + N) per experiment run (in memory only).
  double time_indices = supplied ? 1 : 2 * horizon + 1;
  double value_bytes = kStoredScenarioValueBytes;
  if (experiment_steps > 0) {
    time_indices = experiment_steps + horizon + 1;
    value_bytes = kSimulatedScenarioValueBytes;
  }
  double scenario_bytes = value_bytes * time_indices * count * n;
  // A refreshing controller also keeps its offline set while a refreshed one
  // is drawn beside it: two more dense copies.
  const std::string mode = body.adaptation ? body.adaptation->mode : "off";
  if (mode == "auto" || mode == "refresh" || mode == "radius_and_refresh") {
    scenario_bytes += 2 * sizeof(double) * time_indices * count * n;
  }
  // Kernel bases exist per time index the stages use (one when stationary).
  const double basis_times = body.stationary || supplied ? 1 : std::min(2 * horizon, time_indices);
  for (const StateConstraintSpec& constraint : body.constraints) {
    const Block block = RobustBlock(constraint.constraint, constraint.method, n, count, static_cast<int>(n));
    AddSolve(block, horizon, &estimate);
    scenario_bytes += horizon * block.SolveBytes(kStagedFillBytes) + basis_times * block.basis_bytes;
  }
  estimate.bytes = kBaseBytes + horizon_bytes + scenario_bytes;
  Attribution attribution;
  attribution.Add(horizon_bytes, "/horizon");
  attribution.Add(scenario_bytes, ScenarioField(body.scenarios));
  estimate.dominating_field = attribution.field;
  return estimate;
}

WorkingSetEstimate EstimateTightenWorkingSet(const TightenRequest& request) {
  WorkingSetEstimate estimate;
  const double count = static_cast<double>(request.scenarios.size());
  const int uncertainty = request.scenarios.empty() ? 1 : static_cast<int>(request.scenarios[0].size());
  const double n = request.points.empty() ? 1.0 : static_cast<double>(request.points[0].size());
  const Block block = RobustBlock(request.constraint, request.method, n, count, uncertainty);
  double scenario_bytes = kMatrixEntryBytes * count * uncertainty * 4;  // request, model and Eigen copies
  if (request.method.name == "kernel") {
    estimate.variables = count + 3;
    AddSolve(block, 1, &estimate);
    scenario_bytes += block.SolveBytes() + block.basis_bytes;
    // The median heuristic holds every pairwise distance.
    if (!request.method.bandwidth) scenario_bytes += kMatrixEntryBytes * count * (count - 1) / 2;
  }
  const double point_bytes = kMatrixEntryBytes * static_cast<double>(request.points.size()) * n * 8;
  estimate.bytes = kBaseBytes + scenario_bytes + point_bytes;
  estimate.dominating_field = scenario_bytes >= point_bytes ? "/scenarios" : "/points";
  return estimate;
}

WorkingSetEstimate EstimateSolveWorkingSet(const SolveRequest& request) {
  WorkingSetEstimate estimate;
  const double n = request.variables.dimension;
  estimate.variables = n;
  Attribution attribution;
  // The objective's Hessian is a dense triangle over all n variables
  // (ScenarioNlp), and so is the KKT factor's fill.
  const double objective_bytes = kDenseObjectiveEntryBytes * n * (n + 1) / 2;
  estimate.hessian_nonzeros = n * (n + 1) / 2;
  double bytes = kBaseBytes + objective_bytes;
  attribution.Add(objective_bytes, "/variables/dimension");
  for (size_t c = 0; c < request.constraints.size(); ++c) {
    const ProgramConstraintSpec& spec = request.constraints[c];
    const double variables = spec.variables.empty() ? n : static_cast<double>(spec.variables.size());
    const std::string pointer = "/constraints/" + std::to_string(c);
    if (spec.scenarios.empty()) {
      Block plain;
      plain.rows = 1;
      plain.jacobian = variables;
      plain.hessian = variables * (variables + 1) / 2;
      AddSolve(plain, 1, &estimate);
      bytes += plain.SolveBytes();
      attribution.Add(plain.SolveBytes(), pointer + "/constraint");
      continue;
    }
    const double count = static_cast<double>(spec.scenarios.size());
    const int uncertainty = static_cast<int>(spec.scenarios[0].size());
    const Block block = RobustBlock(spec.constraint, spec.method, variables, count, uncertainty);
    AddSolve(block, 1, &estimate);
    if (spec.method.name == "kernel") estimate.variables += count + 2;
    const double constraint_bytes =
        block.SolveBytes() + block.basis_bytes + kMatrixEntryBytes * count * uncertainty * 4;
    bytes += constraint_bytes;
    attribution.Add(constraint_bytes, pointer + "/scenarios");
  }
  estimate.bytes = bytes;
  estimate.dominating_field = attribution.field;
  return estimate;
}

Status CheckWorkingSet(const WorkingSetEstimate& estimate) {
  if (estimate.bytes <= kMaxWorkingSetBytes) return Status();
  return Status(StatusCode::kResourceExhausted,
                "the request needs an estimated " + Megabytes(estimate.bytes) + " of solver memory (" +
                    Megabytes(estimate.jacobian_nonzeros * kNonzeroBytes) + " of it Jacobian, " +
                    std::to_string(static_cast<long long>(estimate.constraints)) +
                    " constraints), over the limit of " + Megabytes(kMaxWorkingSetBytes) + "; reduce this size",
                estimate.dominating_field);
}

}  // namespace drc::api
