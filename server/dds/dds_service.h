#pragma once

// What the DDS adapter submits to: the daemon's service core (the same
// controller registry and worker pool as HTTP). An interface so that the
// adapter is tested with a scripted service and the daemon wires the real one.

#include <chrono>
#include <string>

#include "api/controller_model.h"
#include "api/model.h"
#include "common/status.h"

namespace drc::server_dds {

/// The operations reachable over DDS. Implementations are thread-safe and
/// return by `deadline` (kDeadlineExceeded after it); they never throw.
class DdsService {
 public:
  virtual ~DdsService() = default;
  /// Whether this process answers controller `controller_id`'s
  /// measurements: false when another drcd on the same store does (every
  /// replica on a domain receives every measurement, and exactly one may
  /// answer it). A failure (the store unreachable) is answered as the step
  /// would fail. Any id, unknown ones included.
  virtual StatusOr<bool> Answers(const std::string& controller_id) = 0;
  /// One step of controller `controller_id`; kNotFound when there is none.
  virtual StatusOr<api::StepResponse> Step(const std::string& controller_id, const api::StepRequest& request,
                                           std::chrono::steady_clock::time_point deadline) = 0;
  /// One tightening (as POST /v1/tighten).
  virtual StatusOr<api::TightenResponse> Tighten(const api::TightenRequest& request,
                                                 std::chrono::steady_clock::time_point deadline) = 0;
};

}  // namespace drc::server_dds
