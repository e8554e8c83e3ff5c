#include "solvers/constraints/uncertain_constraint.h"

namespace drc {

const char* ConstraintKindName(ConstraintKind kind) {
  switch (kind) {
    case ConstraintKind::kLinear: return "linear";
    case ConstraintKind::kExpression: return "expression";
    case ConstraintKind::kSvm: return "svm";
    case ConstraintKind::kMlp: return "mlp";
  }
  return "unknown";
}

}  // namespace drc
