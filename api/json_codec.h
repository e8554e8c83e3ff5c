#pragma once

// JSON <-> request model (api/model.h). Every transport that speaks JSON (the
// HTTP adapter, drcctl, contract tests) goes through these functions, so the
// wire shape and the first line of input validation live in one place.
//
// Decoding checks shape only: strict objects (unknown fields are errors),
// types, required fields, enum strings, finite numbers, integer-valued
// integers, non-ragged matrices, simple ranges (epsilon >= 0, ...) and sizes
// local to one object (H square, one bias per weight row). Agreement between
// separate parts of a request (point length vs constraint dimension) is left
// to the service, which knows the semantics. Errors are Status::Invalid with
// a JSON pointer to the offending field and a short lower-case message.
//
// Nothing here throws: nlohmann exceptions are caught at the boundary.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "api/model.h"
#include "solvers/common/status.h"

namespace drc::api {

/// Default cap on JSON text size: large enough for tens of thousands of
/// scenarios, small enough that one request cannot exhaust the daemon.
inline constexpr size_t kDefaultMaxJsonBytes = size_t{8} << 20;

/// Deepest array/object nesting ParseJson accepts. Real requests nest under
/// ten levels; the cap keeps recursive code downstream (copy, dump, compare)
/// away from stack exhaustion on hostile input.
inline constexpr int kMaxJsonDepth = 128;

/// What ParseJson refuses while it streams, before the document costs
/// memory: nlohmann's DOM spends about 16 bytes per value and 60 more per
/// array, object or member, so "[0]," (4 bytes of text) costs 80 bytes;
/// the counts below keep a document within a small multiple of its text.
struct JsonLimits {
  /// Longest text (checked before any parsing work).
  size_t max_bytes = kDefaultMaxJsonBytes;
  /// Deepest array/object nesting.
  int max_depth = kMaxJsonDepth;
  /// Most items of any one array.
  size_t max_array_items = SIZE_MAX;
  /// Most arrays, objects and object members in the whole document.
  size_t max_nodes = SIZE_MAX;
};

/// The longest array of any request of the model: 100000 rows of
/// `error_samples` or bootstrap `samples` (the stateless operations allow
/// 10000 rows, points or samples; vectors and matrix rows 64 or 5000).
inline constexpr size_t kMaxRequestArrayItems = 100000;
/// Twice the longest array plus room for the objects around it: a request
/// with 100000 sample rows and its controller spec fits; a body made of
/// millions of tiny rows or members does not.
inline constexpr size_t kMaxRequestJsonNodes = 2 * kMaxRequestArrayItems + 50000;

/// The limits of a request body (HTTP, the drc command line): what the
/// request model can hold, so that nothing a decoder would accept is refused.
/// Failures of the two counts are kResourceExhausted with the field of the
/// array ("has more than 100000 entries") or of the value that broke the
/// node count.
inline constexpr JsonLimits kRequestJsonLimits{kDefaultMaxJsonBytes, kMaxJsonDepth, kMaxRequestArrayItems,
                                               kMaxRequestJsonNodes};

/// Parses `text` as one strict JSON document within `limits` (see the
/// overload below for the rules and its failures).
StatusOr<nlohmann::json> ParseJson(std::string_view text, const JsonLimits& limits);

/// Parses `text` as one strict JSON document (no comments, no trailing data,
/// no duplicate keys, valid UTF-8). Failures: kResourceExhausted when `text`
/// is longer than `max_bytes` (checked before any parsing work); otherwise
/// invalid-argument, either at the field holding an out-of-range number
/// ("must be a finite number", e.g. 1e999), at a repeated key ("duplicate
/// field"), at an over-deep container, or with field "" and
/// "malformed JSON at byte K: ..." for syntax errors.
StatusOr<nlohmann::json> ParseJson(std::string_view text,
                                   size_t max_bytes = kDefaultMaxJsonBytes);

/// Decodes a constraint object found at `pointer` of a larger document;
/// exported because controller and experiment requests embed constraints and
/// must report errors relative to their own root (e.g. "/state_constraints/1").
StatusOr<ConstraintSpec> DecodeConstraint(const nlohmann::json& value,
                                          const std::string& pointer);
/// Decodes a method object found at `pointer`; exported for the same reason
/// as DecodeConstraint.
StatusOr<MethodSpec> DecodeMethod(const nlohmann::json& value, const std::string& pointer);

/// Request decoders: the argument is the whole body, errors are relative to it.
StatusOr<TightenRequest> DecodeTightenRequest(const nlohmann::json& value);
/// See DecodeTightenRequest.
StatusOr<SolveRequest> DecodeSolveRequest(const nlohmann::json& value);
/// See DecodeTightenRequest.
StatusOr<ScenarioCountRequest> DecodeScenarioCountRequest(const nlohmann::json& value);
/// See DecodeTightenRequest.
StatusOr<MmdRequest> DecodeMmdRequest(const nlohmann::json& value);
/// See DecodeTightenRequest.
StatusOr<RadiusRequest> DecodeRadiusRequest(const nlohmann::json& value);

/// Response decoders, for clients of the daemon and round-trip tests. They
/// are as strict as the request decoders except that a number may be null or
/// non-finite (read as NaN or kept): a diverged solve can legitimately report
/// a NaN objective, which JSON can only carry as null, and a client must
/// still be able to read the rest of the answer.
StatusOr<TightenResponse> DecodeTightenResponse(const nlohmann::json& value);
/// See DecodeTightenResponse.
StatusOr<SolveResponse> DecodeSolveResponse(const nlohmann::json& value);
/// See DecodeTightenResponse.
StatusOr<ScenarioCountResponse> DecodeScenarioCountResponse(const nlohmann::json& value);
/// See DecodeTightenResponse.
StatusOr<MmdResponse> DecodeMmdResponse(const nlohmann::json& value);
/// See DecodeTightenResponse.
StatusOr<RadiusResponse> DecodeRadiusResponse(const nlohmann::json& value);

/// Encoders produce exactly what the decoders accept (optional fields are
/// omitted when empty/absent), so Decode(Encode(x)) == x for valid x. Parts
/// (constraint, method) are exported for the requests that embed them.
nlohmann::json Encode(const ConstraintSpec& constraint);
/// See Encode(const ConstraintSpec&). The grid and bandwidth are written
/// only for "kernel", the one method that reads them.
nlohmann::json Encode(const MethodSpec& method);
/// See Encode(const ConstraintSpec&).
nlohmann::json Encode(const TightenRequest& request);
/// See Encode(const ConstraintSpec&).
nlohmann::json Encode(const SolveRequest& request);
/// See Encode(const ConstraintSpec&).
nlohmann::json Encode(const ScenarioCountRequest& request);
/// See Encode(const ConstraintSpec&).
nlohmann::json Encode(const MmdRequest& request);
/// See Encode(const ConstraintSpec&).
nlohmann::json Encode(const RadiusRequest& request);
/// Response encoders; non-finite numbers become null on the wire (dump()).
nlohmann::json Encode(const TightenResponse& response);
/// See Encode(const TightenResponse&).
nlohmann::json Encode(const SolveResponse& response);
/// See Encode(const TightenResponse&).
nlohmann::json Encode(const ScenarioCountResponse& response);
/// See Encode(const TightenResponse&).
nlohmann::json Encode(const MmdResponse& response);
/// See Encode(const TightenResponse&).
nlohmann::json Encode(const RadiusResponse& response);

}  // namespace drc::api
