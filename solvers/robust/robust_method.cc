#include "solvers/robust/robust_method.h"

#include <cmath>

namespace drc {

const char* RobustMethodName(RobustMethodKind kind) {
  switch (kind) {
    case RobustMethodKind::kScenario: return "scenario";
    case RobustMethodKind::kGradient: return "gradient";
    case RobustMethodKind::kRkhsNorm: return "rkhs_norm";
    case RobustMethodKind::kKernel: return "kernel";
  }
  return "unknown";
}

StatusOr<RobustMethodKind> ParseRobustMethodName(const std::string& name) {
  for (RobustMethodKind kind : {RobustMethodKind::kScenario, RobustMethodKind::kGradient,
                                RobustMethodKind::kRkhsNorm, RobustMethodKind::kKernel}) {
    if (name == RobustMethodName(kind)) return kind;
  }
  return Status::Invalid("/name", "must be one of scenario, gradient, kernel, rkhs_norm");
}

Status RobustMethod::Validate(int dimension) const {
  if (!std::isfinite(epsilon) || epsilon < 0) return Status::Invalid("/epsilon", "must be a finite number >= 0");
  if (kind == RobustMethodKind::kKernel) {
    if (!(epsilon > 0)) return Status::Invalid("/epsilon", "must be > 0 for the kernel method");
    if (bandwidth && !(*bandwidth > 0 && std::isfinite(*bandwidth))) {
      return Status::Invalid("/bandwidth", "must be a finite number > 0");
    }
    if (Status valid = grid.Validate(dimension); !valid.ok()) return valid.WithFieldPrefix("/grid");
  }
  return Status();
}

}  // namespace drc
