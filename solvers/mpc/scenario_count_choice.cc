#include "solvers/mpc/scenario_count_choice.h"

#include <string>

#include "solvers/mpc/error_scenarios.h"
#include "solvers/robust/scenario_bounds.h"

namespace drc {

StatusOr<int> ChooseScenarioCount(const ScenarioCountChoice& choice, int state_dimension) {
  const bool has_level = choice.level.has_value() || choice.beta.has_value();
  if (choice.count.has_value() == has_level) {
    return Status::Invalid("/scenarios", "give either a count or a level and beta");
  }
  if (choice.count.has_value()) {
    if (*choice.count < 1 || *choice.count > kMaxErrorScenarioCount) {
      return Status::Invalid("/scenarios/count",
                             "must be from 1 to " + std::to_string(kMaxErrorScenarioCount));
    }
    return *choice.count;
  }
  if (!choice.level.has_value()) return Status::Invalid("/scenarios/level", "is required with beta");
  if (!choice.beta.has_value()) return Status::Invalid("/scenarios/beta", "is required with level");
  if (choice.dimension < 0) return Status::Invalid("/scenarios/dimension", "must not be negative");
  const int dimension = choice.dimension == 0 ? state_dimension : choice.dimension;
  StatusOr<ScenarioCount> counts = ScenarioCounts(*choice.level, *choice.beta, dimension);
  if (!counts.ok()) return counts.status().WithFieldPrefix("/scenarios");
  const int count = choice.bound == ScenarioBoundKind::kExact ? counts->exact : counts->simplified;
  if (count > kMaxErrorScenarioCount) {
    return Status::Invalid("/scenarios/level", "needs " + std::to_string(count) + " scenarios, more than " +
                                                   std::to_string(kMaxErrorScenarioCount));
  }
  return count;
}

}  // namespace drc
