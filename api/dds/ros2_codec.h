#pragma once

// The ROS 2 codec: api/dds/ros2/drc_ros2.idl's C samples (the types a ROS 2
// node with rmw_cyclonedds exchanges, drc::msg::dds_::X_) to and from the
// request model, through the same *Values structs and checks as the IDL
// codec (idl_codec.h). The ROS 2 structs carry api/drc.idl's fields in the
// same order with the same C types, so each one maps onto its api/drc.idl
// sample field by field, sharing storage: a ROS 2 sample is decoded by
// viewing it as the api/drc.idl sample and decoding that, and encoded by
// viewing a *Values' View() as the ROS 2 sample. One request model; JSON,
// api/drc.idl and the ROS 2 types are its codecs.
//
// Views point into their source (a received sample or a *Values' storage)
// and are valid while it is neither changed nor freed.

#include <cstdint>

#include "api/dds/idl_codec.h"
#include "common/status.h"
#include "drc.h"
#include "drc_ros2.h"

namespace drc::api::dds {

/// The DDS topic names under ROS 2's rules: "rt/" + the ROS topic name
/// (/drc_state etc., in the root namespace), as rmw_cyclonedds names them.
inline constexpr const char* kRos2StateTopic = "rt/drc_state";
inline constexpr const char* kRos2ControlTopic = "rt/drc_control";
inline constexpr const char* kRos2TightenRequestTopic = "rt/drc_tighten_request";
inline constexpr const char* kRos2TightenReplyTopic = "rt/drc_tighten_reply";

/// The DDS type names of drc_ros2.idl: the ROS 2 package drc's messages as
/// rmw_cyclonedds registers them ("<package>::msg::dds_::<Message>_").
inline constexpr const char* kRos2StateType = "drc::msg::dds_::StateMeasurement_";
inline constexpr const char* kRos2ControlType = "drc::msg::dds_::ControlAction_";
inline constexpr const char* kRos2TightenRequestType = "drc::msg::dds_::TightenRequest_";
inline constexpr const char* kRos2TightenReplyType = "drc::msg::dds_::TightenReply_";

// ---- views between the two IDLs (no copy, no check) --------------------------

/// The ROS 2 sample sharing `sample`'s storage.
drc_msg_dds__StateMeasurement_ ToRos2Sample(const drc_StateMeasurement& sample);
/// The ROS 2 sample sharing `sample`'s storage.
drc_msg_dds__ControlAction_ ToRos2Sample(const drc_ControlAction& sample);
/// The ROS 2 sample sharing `sample`'s storage.
drc_msg_dds__TightenRequest_ ToRos2Sample(const drc_TightenRequest& sample);
/// The ROS 2 sample sharing `sample`'s storage.
drc_msg_dds__TightenReply_ ToRos2Sample(const drc_TightenReply& sample);

/// The api/drc.idl sample sharing the ROS 2 `sample`'s storage.
drc_StateMeasurement FromRos2Sample(const drc_msg_dds__StateMeasurement_& sample);
/// The api/drc.idl sample sharing the ROS 2 `sample`'s storage.
drc_ControlAction FromRos2Sample(const drc_msg_dds__ControlAction_& sample);
/// The api/drc.idl sample sharing the ROS 2 `sample`'s storage.
drc_TightenRequest FromRos2Sample(const drc_msg_dds__TightenRequest_& sample);
/// The api/drc.idl sample sharing the ROS 2 `sample`'s storage.
drc_TightenReply FromRos2Sample(const drc_msg_dds__TightenReply_& sample);

// ---- the codec --------------------------------------------------------------

/// The ROS 2 sample over `values`' storage, for dds_write.
drc_msg_dds__StateMeasurement_ Ros2View(const StateMeasurementValues& values);
/// The ROS 2 sample over `values`' storage, for dds_write.
drc_msg_dds__ControlAction_ Ros2View(const ControlActionValues& values);
/// The ROS 2 sample over `values`' storage, for dds_write.
drc_msg_dds__TightenRequest_ Ros2View(const TightenRequestValues& values);
/// The ROS 2 sample over `values`' storage (the booleans copied into it
/// first, as TightenReplyValues::View does), for dds_write.
drc_msg_dds__TightenReply_ Ros2View(TightenReplyValues& values);

/// Copies a received ROS 2 measurement; fails as the api/drc.idl decoder
/// does (kInvalidArgument at "/controller_id", "/x" or "/x/i").
StatusOr<StateMeasurementValues> DecodeRos2StateMeasurement(const drc_msg_dds__StateMeasurement_& sample);
/// Copies a received ROS 2 control action.
ControlActionValues DecodeRos2ControlAction(const drc_msg_dds__ControlAction_& sample);
/// Copies a received ROS 2 tightening request (DecodeTightenRequest makes
/// the model request of it).
TightenRequestValues CopyRos2TightenRequest(const drc_msg_dds__TightenRequest_& sample);
/// Copies a received ROS 2 tightening reply.
TightenReplyValues DecodeRos2TightenReply(const drc_msg_dds__TightenReply_& sample);

}  // namespace drc::api::dds
