#include "operations/json_operations.h"

#include <array>

#include "api/json_codec.h"

namespace drc::operations {
namespace {

// Decode, run, encode: the same three steps for every operation.
template <typename Request, typename Response>
StatusOr<nlohmann::json> Run(StatusOr<Request> (*decode)(const nlohmann::json&),
                             StatusOr<Response> (DrcService::*operation)(const Request&), DrcService& service,
                             const nlohmann::json& json) {
  StatusOr<Request> request = decode(json);
  if (!request.ok()) return request.status();
  StatusOr<Response> response = (service.*operation)(*request);
  if (!response.ok()) return response.status();
  nlohmann::json encoded = api::Encode(*response);
  DRC_RETURN_IF_ERROR(api::RequireFiniteNumbers(encoded));
  return encoded;
}

constexpr std::array<std::string_view, 5> kOperations = {"tighten", "solve", "scenario-count", "mmd", "radius"};

}  // namespace

bool IsJsonOperation(std::string_view name) {
  for (std::string_view operation : kOperations) {
    if (operation == name) return true;
  }
  return false;
}

StatusOr<nlohmann::json> RunJsonOperation(DrcService& service, std::string_view name,
                                          const nlohmann::json& request) {
  if (name == "tighten") return Run(&api::DecodeTightenRequest, &DrcService::Tighten, service, request);
  if (name == "solve") return Run(&api::DecodeSolveRequest, &DrcService::Solve, service, request);
  if (name == "scenario-count") {
    return Run(&api::DecodeScenarioCountRequest, &DrcService::ScenarioCount, service, request);
  }
  if (name == "mmd") return Run(&api::DecodeMmdRequest, &DrcService::Mmd, service, request);
  if (name == "radius") return Run(&api::DecodeRadiusRequest, &DrcService::Radius, service, request);
  return Status(StatusCode::kNotFound, "unknown operation '" + std::string(name) + "'");
}

}  // namespace drc::operations
