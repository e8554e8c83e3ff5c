#pragma once

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "operations/drc_service.h"

namespace drc::operations {

/// The operations reachable by name, as the CLI and the HTTP routes spell
/// them: "tighten", "solve", "scenario-count", "mmd", "radius".
bool IsJsonOperation(std::string_view name);

/// Decodes `request` for operation `name`, runs it on `service`, and encodes
/// the response. Errors (unknown operation, bad input, limits) are Status,
/// with the JSON pointer of the offending field.
StatusOr<nlohmann::json> RunJsonOperation(DrcService& service, std::string_view name,
                                          const nlohmann::json& request);

}  // namespace drc::operations
