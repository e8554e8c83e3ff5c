#include "server/daemon/dds_binding.h"

#include "api/controller_codec.h"
#include "api/json_codec.h"

namespace drc::daemon {

StatusOr<api::StepResponse> DaemonDdsService::Step(const std::string& controller_id, const api::StepRequest& request,
                                                   std::chrono::steady_clock::time_point deadline) {
  StatusOr<nlohmann::json> response = controllers_.StepAnyOwner(controller_id, api::Encode(request), deadline);
  if (!response.ok()) return response.status();
  return api::DecodeStepResponse(*response);
}

StatusOr<api::TightenResponse> DaemonDdsService::Tighten(const api::TightenRequest& request,
                                                         std::chrono::steady_clock::time_point deadline) {
  StatusOr<nlohmann::json> response =
      runner_.Run({{"op", "tighten"}, {"request", api::Encode(request)}}, {pool::JobPriority::kInteractive, deadline, ""});
  if (!response.ok()) return response.status();
  return api::DecodeTightenResponse(*response);
}

}  // namespace drc::daemon
