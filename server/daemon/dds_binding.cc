#include "server/daemon/dds_binding.h"

#include "api/controller_codec.h"
#include "api/json_codec.h"

#include <exception>

namespace drc::daemon {
namespace {

// The registry and the codecs use nlohmann::json, which throws on a
// malformed worker reply; DdsService promises a Status instead.
template <typename T, typename Call>
StatusOr<T> WithoutExceptions(Call call) {
  try {
    return call();
  } catch (const std::exception& error) {
    return Status(StatusCode::kInternal, std::string("malformed answer: ") + error.what());
  }
}

}  // namespace

StatusOr<bool> DaemonDdsService::Answers(const std::string& controller_id) {
  return controllers_.Answers(controller_id);
}

StatusOr<api::StepResponse> DaemonDdsService::Step(const std::string& controller_id, const api::StepRequest& request,
                                                   std::chrono::steady_clock::time_point deadline) {
  return WithoutExceptions<api::StepResponse>([&]() -> StatusOr<api::StepResponse> {
    StatusOr<nlohmann::json> response = controllers_.StepAnyOwner(controller_id, api::Encode(request), deadline);
    if (!response.ok()) return response.status();
    return api::DecodeStepResponse(*response);
  });
}

StatusOr<api::TightenResponse> DaemonDdsService::Tighten(const api::TightenRequest& request,
                                                         std::chrono::steady_clock::time_point deadline) {
  return WithoutExceptions<api::TightenResponse>([&]() -> StatusOr<api::TightenResponse> {
    StatusOr<nlohmann::json> response = runner_.Run({{"op", "tighten"}, {"request", api::Encode(request)}},
                                                    {pool::JobPriority::kInteractive, deadline, ""});
    if (!response.ok()) return response.status();
    return api::DecodeTightenResponse(*response);
  });
}

}  // namespace drc::daemon
