#pragma once

#include <cstdint>
#include <string>

#include "common/status.h"
#include "solvers/backend/nlp_backend.h"
#include "solvers/mpc/closed_loop.h"

namespace drc {

/// The closed-loop setup of the paper's section 4 (Table 1), as the authors'
/// code runs it: double integrator A = [[1,1],[0,1]], B = [0.5, 1]', Q = I,
/// R = 1, horizon 10, |u| <= 10, w ~ N(0, noise_variance I), the constraint
/// C_exp = -5 + exp(0.1 (x1 + xi1)) - x2 - xi2, 34 scenarios (p = 0.85,
/// beta = 0.15), x0 = (10, 0), plant A + lambda I.
struct PaperExperiment {
  RobustMethodKind method = RobustMethodKind::kScenario;
  double epsilon = 0;          ///< radius of gradient / kernel
  double lambda = 0.1;         ///< model mismatch
  /// Add lambda to every entry of A (one reading of the paper's "adding a
  /// constant to the dynamics matrix") instead of to its diagonal.
  bool lambda_on_every_entry = false;
  double noise_variance = 0.1;
  int scenario_count = 34;
  /// The backend of every step's solve.
  SolverChoice solver = SolverChoice::kAuto;
  /// The iteration cap per step (Ipopt's; the SQP's is min(this, 200)). A
  /// deterministic cap rather than the wall-clock limit decides when an
  /// infeasible step gives up, so that a loaded machine gives the same table.
  int max_iterations = 3000;
  /// Online adaptation of every run's controller (off: the paper's).
  AdaptationOptions adaptation;
  int runs = 400;
  int steps = 20;
  std::uint64_t seed = 1;
};

/// The closed-loop spec of `experiment`; fails only on invalid numbers.
StatusOr<ClosedLoopSpec> BuildPaperClosedLoop(const PaperExperiment& experiment);

/// The paper's Table 1 satisfaction rates, for the comparison column.
/// Returns a negative value for a (method, lambda) the paper does not list.
double PaperTableOneRate(RobustMethodKind method, double lambda);

}  // namespace drc
