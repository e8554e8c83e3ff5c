#pragma once

// The IDL codec's contract (api/dds/idl_codec.h) on any C sample a DDS
// participant can publish:
//   - a measurement is accepted exactly when its id and x are non-empty and
//     x is finite, and then keeps every value; a refusal is invalid-argument
//     at a field of the IDL struct ("/x/3");
//   - a tightening request the decoder accepts encodes back (EncodeTighten-
//     Request), travels as a sample again and decodes to the same request;
//   - control actions and replies survive View() and the decoder bit for bit,
//     and an encoded answer carries the step's (or the reply's) values.
// Fuzz input: a kind byte (StateMeasurement, TightenRequest, ControlAction,
// TightenReply), then the sample's fields in declaration order in
// fuzz_bytes.h's encoding.

#include <string>
#include <string_view>

#include "api/dds/idl_codec.h"
#include "fuzz/contract_status.h"

namespace drc::fuzz {

/// Runs the checks on the sample encoded in `input`.
Status CheckIdlCodecContract(std::string_view input);

/// Fuzz inputs holding these samples (for seeds).
std::string IdlInput(const api::dds::StateMeasurementValues& measurement);
/// See IdlInput(const StateMeasurementValues&).
std::string IdlInput(const api::dds::TightenRequestValues& request);
/// See IdlInput(const StateMeasurementValues&).
std::string IdlInput(const api::dds::ControlActionValues& action);
/// See IdlInput(const StateMeasurementValues&).
std::string IdlInput(const api::dds::TightenReplyValues& reply);

}  // namespace drc::fuzz
