#include "api/dds/ros2_codec.h"

namespace drc::api::dds {
namespace {

// The bounds of drc_ros2.idl are literals (a .msg file has no shared
// constants); they must be api/drc.idl's, or a sample one side accepts
// could be refused by the other.
static_assert(drc_MAX_STATE_DIMENSION == 64 && drc_MAX_LINEAR_COEFFICIENTS == 4096 &&
                  drc_MAX_SCENARIO_VALUES == 524288 && drc_MAX_POINT_VALUES == 65536,
              "api/dds/ros2/drc_ros2.idl and clients/ros2/drc/msg/ spell api/drc.idl's bounds as literals");

// The views below name every field (designated initializers: a field renamed
// or reordered fails to compile); a field added to one IDL only fails these.
static_assert(sizeof(drc_StateMeasurement) == sizeof(drc_msg_dds__StateMeasurement_), "StateMeasurement_: api/drc.idl's fields");
static_assert(sizeof(drc_ControlAction) == sizeof(drc_msg_dds__ControlAction_), "ControlAction_: api/drc.idl's fields");
static_assert(sizeof(drc_TightenRequest) == sizeof(drc_msg_dds__TightenRequest_), "TightenRequest_: api/drc.idl's fields");
static_assert(sizeof(drc_TightenReply) == sizeof(drc_msg_dds__TightenReply_), "TightenReply_: api/drc.idl's fields");

// Every field of StateMeasurement, by name: the same in both IDLs.
template <typename To, typename From>
To WithStateMeasurementFields(const From& s) {
  return {.controller_id = s.controller_id,
          .seq = s.seq,
          .x = s.x};
}

// Every field of ControlAction, by name: the same in both IDLs.
template <typename To, typename From>
To WithControlActionFields(const From& s) {
  return {.controller_id = s.controller_id,
          .seq = s.seq,
          .u = s.u,
          .status = s.status,
          .solve_time_ms = s.solve_time_ms,
          .error_message = s.error_message,
          .error_field = s.error_field,
          .step = s.step,
          .v = s.v,
          .fallback = s.fallback,
          .iterations = s.iterations,
          .solver = s.solver,
          .kkt_residual = s.kkt_residual,
          .scenario_source = s.scenario_source,
          .adaptation_radius = s.adaptation_radius,
          .adaptation_shift = s.adaptation_shift,
          .adaptation_window = s.adaptation_window};
}

// Every field of TightenRequest, by name: the same in both IDLs.
template <typename To, typename From>
To WithTightenRequestFields(const From& s) {
  return {.client_id = s.client_id,
          .request_id = s.request_id,
          .constraint_kind = s.constraint_kind,
          .expression = s.expression,
          .linear_a = s.linear_a,
          .linear_g = s.linear_g,
          .linear_b = s.linear_b,
          .state_dimension = s.state_dimension,
          .uncertainty_dimension = s.uncertainty_dimension,
          .scenarios = s.scenarios,
          .method = s.method,
          .epsilon = s.epsilon,
          .kernel_bandwidth = s.kernel_bandwidth,
          .grid_points_per_dim = s.grid_points_per_dim,
          .grid_margin = s.grid_margin,
          .points = s.points};
}

// Every field of TightenReply, by name: the same in both IDLs.
template <typename To, typename From>
To WithTightenReplyFields(const From& s) {
  return {.client_id = s.client_id,
          .request_id = s.request_id,
          .status = s.status,
          .error_message = s.error_message,
          .error_field = s.error_field,
          .epsilon = s.epsilon,
          .scenario_count = s.scenario_count,
          .scenario_values = s.scenario_values,
          .regularizers = s.regularizers,
          .robust_values = s.robust_values,
          .satisfied = s.satisfied,
          .has_linear = s.has_linear,
          .b_tightened = s.b_tightened};
}

}  // namespace

drc_msg_dds__StateMeasurement_ ToRos2Sample(const drc_StateMeasurement& s) {
  return WithStateMeasurementFields<drc_msg_dds__StateMeasurement_>(s);
}

drc_StateMeasurement FromRos2Sample(const drc_msg_dds__StateMeasurement_& s) {
  return WithStateMeasurementFields<drc_StateMeasurement>(s);
}

drc_msg_dds__ControlAction_ ToRos2Sample(const drc_ControlAction& s) {
  return WithControlActionFields<drc_msg_dds__ControlAction_>(s);
}

drc_ControlAction FromRos2Sample(const drc_msg_dds__ControlAction_& s) {
  return WithControlActionFields<drc_ControlAction>(s);
}

drc_msg_dds__TightenRequest_ ToRos2Sample(const drc_TightenRequest& s) {
  return WithTightenRequestFields<drc_msg_dds__TightenRequest_>(s);
}

drc_TightenRequest FromRos2Sample(const drc_msg_dds__TightenRequest_& s) {
  return WithTightenRequestFields<drc_TightenRequest>(s);
}

drc_msg_dds__TightenReply_ ToRos2Sample(const drc_TightenReply& s) {
  return WithTightenReplyFields<drc_msg_dds__TightenReply_>(s);
}

drc_TightenReply FromRos2Sample(const drc_msg_dds__TightenReply_& s) {
  return WithTightenReplyFields<drc_TightenReply>(s);
}

drc_msg_dds__StateMeasurement_ Ros2View(const StateMeasurementValues& values) { return ToRos2Sample(values.View()); }
drc_msg_dds__ControlAction_ Ros2View(const ControlActionValues& values) { return ToRos2Sample(values.View()); }
drc_msg_dds__TightenRequest_ Ros2View(const TightenRequestValues& values) { return ToRos2Sample(values.View()); }
drc_msg_dds__TightenReply_ Ros2View(TightenReplyValues& values) { return ToRos2Sample(values.View()); }

StatusOr<StateMeasurementValues> DecodeRos2StateMeasurement(const drc_msg_dds__StateMeasurement_& sample) {
  return DecodeStateMeasurement(FromRos2Sample(sample));
}

ControlActionValues DecodeRos2ControlAction(const drc_msg_dds__ControlAction_& sample) {
  return DecodeControlAction(FromRos2Sample(sample));
}

TightenRequestValues CopyRos2TightenRequest(const drc_msg_dds__TightenRequest_& sample) {
  return CopyTightenRequest(FromRos2Sample(sample));
}

TightenReplyValues DecodeRos2TightenReply(const drc_msg_dds__TightenReply_& sample) {
  return DecodeTightenReply(FromRos2Sample(sample));
}

}  // namespace drc::api::dds
