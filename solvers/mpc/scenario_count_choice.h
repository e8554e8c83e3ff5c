#pragma once

// How many offline error trajectories a tube controller samples: a count
// given outright, or the count the scenario bound asks for at a chance level
// and confidence. (Supplied error scenarios carry their own count.)

#include <optional>

#include "common/status.h"

namespace drc {

/// Which scenario bound turns (level, beta) into a count.
enum class ScenarioBoundKind {
  /// ceil(2/(1-p) ((d-1) ln 2 - ln beta)), the bound the paper uses (it
  /// truncates 34.54 to 34 for Table 1; 35 is the smallest count meeting it).
  kSimplified,
  /// The smallest N of Campi and Garatti's exact binomial tail (22 for the
  /// paper's numbers): fewer scenarios for the same guarantee.
  kExact,
};

/// Exactly one of `count` and (`level`, `beta`) is set.
struct ScenarioCountChoice {
  std::optional<int> count;     ///< N_s, in [1, kMaxErrorScenarioCount]
  std::optional<double> level;  ///< chance level p in (0, 1)
  std::optional<double> beta;   ///< confidence parameter beta in (0, 1)
  ScenarioBoundKind bound = ScenarioBoundKind::kSimplified;
  /// d of the bound: the number of support constraints of the tightening
  /// problem. 0 means the state dimension n, as for the paper's double
  /// integrator (d = 2 gives 34.54 at p = 0.85, beta = 0.15).
  int dimension = 0;
};

/// The count `choice` asks for, for a system with `state_dimension` states.
/// Fails with kInvalidArgument at "/scenarios" when neither or both forms
/// are given or only one of level and beta, at "/scenarios/count" outside
/// [1, kMaxErrorScenarioCount], at "/scenarios/level", "/scenarios/beta" or
/// "/scenarios/dimension" as the bounds do, and when the bound's count
/// exceeds kMaxErrorScenarioCount (at "/scenarios/level").
StatusOr<int> ChooseScenarioCount(const ScenarioCountChoice& choice, int state_dimension);

}  // namespace drc
