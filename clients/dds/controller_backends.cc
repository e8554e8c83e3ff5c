#include "clients/dds/controller_backends.h"

#include "clients/http/server_client.h"
#include "operations/controller_operations.h"
#include "operations/request_builder.h"
#include "operations/request_fields.h"
#include "solvers/nlp/solve_status.h"

namespace drc::dds_client {
namespace {

// The StatusCode of an answer's error status (api/drc.idl), so that the
// loop's failure keeps its kind (exit code 2 for the caller's mistakes).
StatusCode WireStatusCode(const std::string& status) {
  if (status == "unknown_controller") return StatusCode::kNotFound;
  for (StatusCode code : {StatusCode::kInvalidArgument, StatusCode::kResourceExhausted, StatusCode::kDeadlineExceeded,
                          StatusCode::kUnavailable, StatusCode::kCancelled, StatusCode::kAborted}) {
    if (status == StatusCodeName(code)) return code;
  }
  return StatusCode::kInternal;
}

}  // namespace

StatusOr<ControllerAnswer> DdsController::Step(const Eigen::VectorXd& x) {
  StatusOr<ControlExchange> exchange =
      client_.Exchange(controller_id_, next_seq_++, api::Vector(x.data(), x.data() + x.size()), retry_after_, deadline_);
  if (!exchange.ok()) return exchange.status();
  const api::dds::ControlActionValues& action = exchange->action;
  if (action.status == "stale") {
    // Another participant's measurements of this controller won (or drcd
    // remembers an earlier run of it). Jumping past its seq would let it
    // steer this loop, so the loop stops and says what to do.
    return Status(StatusCode::kAborted,
                  "drcd answered stale to seq " + std::to_string(action.seq) + " of controller " + controller_id_ +
                      ": " + action.error_message + ". Is another plant publishing for this controller?",
                  action.error_field);
  }
  if (action.u.empty()) {
    return Status(WireStatusCode(action.status), "drcd answered " + action.status + ": " + action.error_message,
                  action.error_field);
  }
  return ControllerAnswer{operations::ToEigen(action.u), action.status, action.solve_time_ms, exchange->round_trip_ms,
                          exchange->attempts};
}

Status DdsController::Reset(const Eigen::VectorXd& initial_state) {
  const nlohmann::json body = {{"initial_state", std::vector<double>(initial_state.data(), initial_state.data() + initial_state.size())}};
  DRC_RETURN_IF_ERROR(http_client::PostToServer(server_url_, "controllers/" + controller_id_ + "/reset", body, 60).status());
  // The reset cleared drcd's seq history of this controller: the next run
  // counts from the start again, as a restarted plant would.
  next_seq_ = first_seq_;
  return Status();
}

StatusOr<std::unique_ptr<InProcessController>> InProcessController::Build(const api::ControllerCreateRequest& request) {
  StatusOr<operations::BuiltController> built = operations::BuildController(request);
  if (!built.ok()) return built.status();
  return std::unique_ptr<InProcessController>(new InProcessController(std::move(built->controller)));
}

StatusOr<ControllerAnswer> InProcessController::Step(const Eigen::VectorXd& x) {
  StatusOr<ControlStep> step = controller_->Step(x);
  if (!step.ok()) return operations::InRequestTerms(step.status());
  return ControllerAnswer{step->u, SolveStatusName(step->status), step->solve_time_ms, 0, 1};
}

Status InProcessController::Reset(const Eigen::VectorXd& initial_state) {
  return operations::InRequestTerms(controller_->Reset(initial_state));
}

}  // namespace drc::dds_client
