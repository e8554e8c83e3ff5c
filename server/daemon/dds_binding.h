#pragma once

// The daemon's DdsService: DDS requests reach the same controller registry
// and worker pool as HTTP, through the request model and its JSON codec.

#include "server/daemon/controller_registry.h"
#include "server/daemon/job_runner.h"
#include "server/dds/dds_service.h"

namespace drc::daemon {

/// DdsService over the registry and the job runner; both must outlive it.
class DaemonDdsService final : public server_dds::DdsService {
 public:
  /// Serves over `controllers` and `runner`, which must outlive it.
  DaemonDdsService(ControllerRegistry& controllers, JobRunner& runner) : controllers_(controllers), runner_(runner) {}

  /// The store's answering claim of the controller (Store::ClaimAnswering).
  StatusOr<bool> Answers(const std::string& controller_id) override;
  /// ControllerRegistry::StepAnyOwner, decoded into the model.
  StatusOr<api::StepResponse> Step(const std::string& controller_id, const api::StepRequest& request,
                                   std::chrono::steady_clock::time_point deadline) override;
  /// The "tighten" job of POST /v1/tighten, decoded into the model.
  StatusOr<api::TightenResponse> Tighten(const api::TightenRequest& request,
                                         std::chrono::steady_clock::time_point deadline) override;

 private:
  ControllerRegistry& controllers_;
  JobRunner& runner_;
};

}  // namespace drc::daemon
