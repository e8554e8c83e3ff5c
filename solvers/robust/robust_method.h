#pragma once

#include <optional>
#include <string>

#include "common/status.h"
#include "solvers/kernel/support_points.h"

namespace drc {

/// Which robust counterpart g(x) replaces C(x, xi) <= 0.
enum class RobustMethodKind {
  kScenario,  ///< max_j C(x, xi_j)
  kGradient,  ///< max_j C + eps * max_j ||grad_xi C||  (Wasserstein-1 motivated)
  kRkhsNorm,  ///< max_j C + eps * ||C||_H  (SVM constraints only)
  kKernel,    ///< Kernel DRC, Corollary 4: min over RKHS majorants h
};

/// "scenario", "gradient", "rkhs_norm", "kernel".
const char* RobustMethodName(RobustMethodKind kind);
/// Parses a name above; fails on anything else.
StatusOr<RobustMethodKind> ParseRobustMethodName(const std::string& name);

/// A robust counterpart and its parameters.
struct RobustMethod {
  RobustMethodKind kind = RobustMethodKind::kScenario;
  /// Ambiguity radius (Wasserstein-1 for gradient, MMD otherwise); ignored
  /// by kScenario. Must be > 0 for kKernel (the majorant's norm is
  /// otherwise unpriced and the program unbounded).
  double epsilon = 0;
  /// Gaussian bandwidth sigma of the kernel method; median heuristic over
  /// the scenarios when absent.
  std::optional<double> bandwidth;
  /// Support points of the kernel method beyond the scenarios.
  SupportGridOptions grid;

  /// Checks the fields for uncertainty dimension `dimension`; on failure
  /// names the field relative to a method object ("/epsilon").
  Status Validate(int dimension) const;
};

}  // namespace drc
