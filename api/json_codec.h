#pragma once

// JSON <-> request model (api/model.h). Everything that speaks JSON (the
// HTTP adapter of drcd, the drc command line, the contract and fuzz tests)
// goes through these functions, so the wire shape and the first line of
// input validation live in one place. The decoders are in json_codec.cc,
// the encoders in json_codec_encode.cc.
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
#include "common/json_parse.h"
#include "common/status.h"

namespace drc::api {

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

/// Bounds of the robust methods' numbers, checked at decode (422 at the
/// field) so that every accepted request has a finite answer:
/// - linear `a` and `g` entries in [-1e150, 1e150]: the methods and the
///   solver square them (||g||, Hessians), and 1e150^2 * 64 is a double;
/// - Gaussian `bandwidth` sigma in [1e-150, 1e150]: 2 sigma^2 stays a normal,
///   nonzero double, so ||z - xi||^2 / (2 sigma^2) is never 0/0;
/// - grid `margin` <= 1e150: the support box keeps a finite width;
/// - `epsilon` <= 1e150 (gradient: eps * ||grad|| stays finite for gradients
///   below 1e150), and for the kernel method <= 100: with the Gaussian
///   kernel (k(x, x) = 1) every MMD is at most sqrt(2), so every radius
///   beyond sqrt(2) describes the same ambiguity set (all distributions),
///   and /v1/radius answers at most 39.6 for kernel_bound 1; a radius of
///   1e308 only makes the majorant program's objective unscalable.
inline constexpr double kMaxLinearCoefficient = 1e150;
/// See kMaxLinearCoefficient.
inline constexpr double kMinBandwidth = 1e-150;
/// See kMaxLinearCoefficient.
inline constexpr double kMaxBandwidth = 1e150;
/// See kMaxLinearCoefficient.
inline constexpr double kMaxGridMargin = 1e150;
/// See kMaxLinearCoefficient.
inline constexpr double kMaxEpsilon = 1e150;
/// See kMaxLinearCoefficient.
inline constexpr double kMaxKernelEpsilon = 100;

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
/// Response encoders. Nullable fields (see NullableNumber) are explicit
/// nulls when non-finite; any other non-finite number stays in the document
/// and is refused by RequireFiniteNumbers.
nlohmann::json Encode(const TightenResponse& response);
/// See Encode(const TightenResponse&).
nlohmann::json Encode(const SolveResponse& response);
/// See Encode(const TightenResponse&).
nlohmann::json Encode(const ScenarioCountResponse& response);
/// See Encode(const TightenResponse&).
nlohmann::json Encode(const MmdResponse& response);
/// See Encode(const TightenResponse&).
nlohmann::json Encode(const RadiusResponse& response);

/// A response number the contract declares nullable (`[number, "null"]`:
/// a diverged solve's objective, x, robust values; a closed loop's costs):
/// the number itself when finite, else an explicit null. Every other
/// response number is written as the number it is, so a non-finite one
/// stays a non-finite double in the document for RequireFiniteNumbers.
nlohmann::json NullableNumber(double value);

/// The guard every encoded answer passes before it leaves a worker or the
/// CLI: ok when `document` holds no non-finite number (nullable numbers are
/// already explicit nulls, see NullableNumber); otherwise kInternal naming
/// the JSON pointer of the first one, so that a number the contract
/// promises is never silently written as null by dump().
Status RequireFiniteNumbers(const nlohmann::json& document);

}  // namespace drc::api
