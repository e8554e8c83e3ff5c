#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "common/status.h"
#include "solvers/constraints/uncertain_constraint.h"
#include "solvers/mpc/closed_loop.h"
#include "solvers/mpc/error_scenarios.h"
#include "solvers/robust/robust_method.h"

namespace drc::cli {

/// The part of the state plane that figures (b) and (c) draw, x1 in
/// [x1_low, x1_high] and x2 in [x2_low, x2_high].
struct StatePlane {
  double x1_low, x1_high, x2_low, x2_high;
};
inline constexpr StatePlane kFigurePlane = {-4, 12, -6, 3};

/// The offline error scenarios a controller of `spec` would draw, from the
/// figure's own `seed`: the tightening bands are drawn from this one set,
/// because each run's set stays inside SimulateClosedLoopRun. It has the
/// size and law of every run's, so a band shows the typical tightening,
/// not the exact one of each plotted run.
StatusOr<ErrorScenarios> RepresentativeScenarios(const ClosedLoopSpec& spec, std::uint64_t seed);

/// Figure 2(a)'s bands at one scenario time t: C_lin's bounds on x2 as the
/// scenario method and Kernel DRC tighten them (|x2| <= 3 untightened).
struct LinearBand {
  int step = 0;  ///< t in 1..T
  double scenario_upper = 0, kernel_upper = 0;  ///< x2 <= these
  double scenario_lower = 0, kernel_lower = 0;  ///< x2 >= these
};

/// The bands of `linear` = {upper, lower} (x2 + xi2 - 3 <= 0 and
/// -x2 - xi2 - 3 <= 0, both LinearConstraint) for t = 1..steps, with the
/// scenarios of time t (the nominal z(t) is always constrained with them:
/// stage i of step t - i), Kernel DRC at radius `kernel_epsilon`.
StatusOr<std::vector<LinearBand>> LinearTighteningBands(
    const std::vector<std::shared_ptr<const UncertainConstraint>>& linear, const ErrorScenarios& scenarios,
    int steps, double kernel_epsilon);

/// Figure 2(c)'s band at one x1: the x2 of C_exp's boundary and of its
/// tightened boundaries.
struct ExponentialBand {
  double x1 = 0;
  double boundary_x2 = 0, scenario_x2 = 0, kernel_x2 = 0;
};

/// C_exp = F(x1, xi) - x2, so both counterparts are g(x1, 0) - x2 (the
/// kernel majorant's constant absorbs -x2) and the tightened boundary is
/// x2 = g(x1, 0). `points` (>= 2) values of x1 across kFigurePlane, with the
/// scenarios of time `step` (the last closed-loop time T, where the error
/// spread has nearly settled: the widest band the loop meets), Kernel DRC
/// with `kernel_method`. Each kernel point is an Ipopt solve.
StatusOr<std::vector<ExponentialBand>> ExponentialTighteningBand(
    const std::shared_ptr<const UncertainConstraint>& exponential, const ErrorScenarios& scenarios, int step,
    const RobustMethod& kernel_method, int points);

}  // namespace drc::cli
