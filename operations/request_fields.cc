#include "operations/request_fields.h"

#include <array>
#include <string>
#include <string_view>
#include <utility>

#include "solvers/mpc/argument_path.h"

namespace drc::operations {
namespace {

// Solver argument path -> request field path, where they differ. A path
// that is not listed is spelled as it is ("horizon" -> "/horizon",
// "constraints[0].method" -> "/constraints/0/method").
constexpr std::array<std::pair<std::string_view, std::string_view>, 7> kRequestNames{{
    // TubeControllerSpec keeps the two bounds apart; the request nests them.
    {"input_lower", "input_bounds.lower"},
    {"input_upper", "input_bounds.upper"},
    // TubeController::Reset's argument is the new initial state.
    {"x0", "initial_state"},
    // ErrorScenarios::FromSamples: the request's supplied scenarios.
    {"samples", "scenarios.error_samples"},
    // ErrorScenarios::Sample: the scenarios' count is the request's; their
    // length follows from the horizon (the request has no "steps").
    {"options.count", "scenarios.count"},
    {"options.steps", "horizon"},
    // ErrorScenarios::Sample's closed loop A + B K comes from the system.
    {"closed_loop", "system"},
}};

// True when `path` is `name` or continues it with a member or an element.
bool StartsWithMember(std::string_view path, std::string_view name) {
  return path.substr(0, name.size()) == name &&
         (path.size() == name.size() || path[name.size()] == '.' || path[name.size()] == '[');
}

}  // namespace

Status InRequestTerms(const Status& status) {
  const std::string& field = status.field();
  if (field.empty() || field[0] == '/') return status;
  std::string_view path = field;
  std::string renamed;
  std::size_t longest = 0;
  for (const auto& [solver_name, request_name] : kRequestNames) {
    if (solver_name.size() > longest && StartsWithMember(path, solver_name)) {
      longest = solver_name.size();
      renamed = std::string(request_name) + std::string(path.substr(solver_name.size()));
    }
  }
  return Status(status.code(), status.message(), ArgumentPointer(longest == 0 ? path : std::string_view(renamed)));
}

}  // namespace drc::operations
