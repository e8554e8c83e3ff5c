#pragma once

// The two controllers the plant loop can drive: drcd's over DDS, and the
// same controller request built in this process (operations::BuildController,
// the code drcd's workers run), for comparison.

#include <cstdint>
#include <memory>
#include <string>

#include "api/controller_model.h"
#include "clients/dds/dds_control_client.h"
#include "clients/dds/plant_loop.h"
#include "solvers/mpc/tube_controller.h"

namespace drc::dds_client {

/// drcd's controller `controller_id`, stepped over DDS; Reset goes over
/// HTTP to `server_url` (bearer token from DRC_TOKEN). `client` must
/// outlive it.
class DdsController final : public ControllerUnderTest {
 public:
  /// Each run's measurements carry seq `first_seq`, `first_seq` + 1, ...
  DdsController(DdsControlClient& client, std::string controller_id, std::string server_url,
                std::chrono::milliseconds retry_after, std::chrono::milliseconds deadline, std::uint64_t first_seq = 1)
      : client_(client), controller_id_(std::move(controller_id)), server_url_(std::move(server_url)),
        retry_after_(retry_after), deadline_(deadline), first_seq_(first_seq), next_seq_(first_seq) {}

  /// One DDS round trip; a ControlAction without u (unknown_controller,
  /// invalid_argument, ...) fails with its status and message. A "stale"
  /// answer (another participant published a newer seq for the controller)
  /// fails with kAborted, naming both seqs: the loop stops rather than let
  /// someone else's measurements steer it.
  StatusOr<ControllerAnswer> Step(const Eigen::VectorXd& x) override;
  /// POST /v1/controllers/{id}/reset; the next Step publishes `first_seq`
  /// again (the reset clears drcd's seq history of the controller).
  Status Reset(const Eigen::VectorXd& initial_state) override;

 private:
  DdsControlClient& client_;
  std::string controller_id_;
  std::string server_url_;
  std::chrono::milliseconds retry_after_;
  std::chrono::milliseconds deadline_;
  std::uint64_t first_seq_;
  std::uint64_t next_seq_;
};

/// The controller of `request` built and stepped in this process.
class InProcessController final : public ControllerUnderTest {
 public:
  /// Builds it as a drcd worker would (DARE, scenarios from the request's seed).
  static StatusOr<std::unique_ptr<InProcessController>> Build(const api::ControllerCreateRequest& request);
  /// TubeController::Step.
  StatusOr<ControllerAnswer> Step(const Eigen::VectorXd& x) override;
  /// TubeController::Reset.
  Status Reset(const Eigen::VectorXd& initial_state) override;

 private:
  explicit InProcessController(std::unique_ptr<TubeController> controller) : controller_(std::move(controller)) {}
  std::unique_ptr<TubeController> controller_;
};

}  // namespace drc::dds_client
