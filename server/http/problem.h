#pragma once

// RFC 9457 problem+json responses exactly as api/openapi.yaml's `Problem`
// schema declares them: members type (a `urn:drc:problem:*` from the
// schema's enum), title (fixed per type), status, detail, and optionally
// field (an RFC 6901 JSON pointer into the request body) and instance (the
// request id; HttpApplication adds it to every problem it sends).
//
// Status-code mapping (see ProblemFromStatus):
//   kInvalidArgument   -> 422 invalid-argument (field always present)
//   kResourceExhausted -> 422 resource-limit (a content limit), or, when the
//                         caller says the queue was full, 503 overloaded +
//                         Retry-After
//   kDeadlineExceeded  -> 504 deadline-exceeded
//   kNotFound          -> 404 not-found
//   kUnavailable       -> 503 overloaded + Retry-After (the contract: "503
//                         queue full or shutting down")
//   kCancelled         -> 503 overloaded + Retry-After (the request was
//                         withdrawn, in practice by a shutdown)
//   kAborted           -> 503 overloaded + Retry-After (a concurrent change
//                         won; the contract has no 409, and "retry shortly"
//                         is what the client should do)
//   kQuotaExceeded     -> 429 quota-exceeded (field when the Status names one)
//   kInsufficientStorage -> 507 insufficient-storage (the server's disk is
//                         full: never the client's fault, never a 422)
//   kUnauthenticated   -> 401 unauthorized + WWW-Authenticate: Bearer
//   kInternal          -> 500 internal, detail = the Status message
//   kOk                -> 500 internal (a caller bug; never a 2xx problem)
//
// 5xx details: a Status message is written by drc code for humans (e.g.
// "the kernel majorant solve ended numerical_error", the contract's own
// example) and is sent as is. Exception texts are NOT: HttpApplication
// answers a thrown exception with a generic detail and logs the text.

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "server/http/http_types.h"
#include "common/status.h"

namespace drc::http {

/// Media type of every error response.
inline constexpr std::string_view kProblemContentType = "application/problem+json";

/// The kinds of problem the contract's `Problem.type` enum lists.
enum class ProblemType {
  kMalformedJson,         ///< 400: the body is not one strict JSON document.
  kUnauthorized,          ///< 401: no or an unknown bearer token.
  kNotFound,              ///< 404: no such route or object.
  kMethodNotAllowed,      ///< 405: known path, other method (with Allow).
  kPayloadTooLarge,       ///< 413: body over the size limit.
  kUnsupportedMediaType,  ///< 415: body not sent as application/json.
  kMalformedRequest,      ///< 400: HTTP framing refused (e.g. two Content-Length).
  kUriTooLong,            ///< 414: request line over the transport's limit.
  kHeaderFieldsTooLarge,  ///< 431: a header line or the whole head over its limit.
  kInvalidArgument,       ///< 422: valid JSON, invalid content.
  kResourceLimit,         ///< 422: a size limit of the request's content.
  kQuotaExceeded,         ///< 429: the token owns as much as its quota allows.
  kInsufficientStorage,   ///< 507: the server's disk is full.
  kOverloaded,            ///< 503: queue full or shutting down (Retry-After).
  kDeadlineExceeded,      ///< 504: the request's deadline passed.
  kUnavailable,           ///< 503: not ready (/readyz only, Retry-After).
  kInternal,              ///< 500: not the caller's fault.
};

/// "urn:drc:problem:malformed-json", ... (the contract's enum values).
std::string_view ProblemTypeUrn(ProblemType type);
/// The fixed title of `type` ("Malformed JSON", ...), as in the contract's
/// examples; the same for every occurrence, as the schema requires.
std::string_view ProblemTitle(ProblemType type);
/// The HTTP status code that goes with `type`.
int ProblemHttpStatus(ProblemType type);

/// One problem before serialization.
struct Problem {
  /// The kind; fixes type, title and status.
  ProblemType type = ProblemType::kInternal;
  /// What went wrong in this request.
  std::string detail;
  /// JSON pointer of the offending field; omitted when nullopt. A value that
  /// is not a valid RFC 6901 pointer is replaced by "" (the whole body), so
  /// the response always matches the schema's pattern.
  std::optional<std::string> field;
  /// The request id; omitted when nullopt.
  std::optional<std::string> instance;
};

/// Returns true when `pointer` is an RFC 6901 JSON pointer ("" or a
/// sequence of "/token" with `~` only as `~0` or `~1`).
bool IsJsonPointer(std::string_view pointer);

/// The problem+json response for `problem` (no extra headers).
HttpResponse MakeProblemResponse(const Problem& problem);

/// 400: the body is not strict JSON; `field` locates a duplicate key, an
/// over-deep container or an out-of-range number ("" for syntax errors).
HttpResponse MalformedJsonProblem(std::string detail, std::string field = "");

/// 401 with `WWW-Authenticate: Bearer realm="drcd"`, plus
/// `error="invalid_token"` when a token was presented but is not known
/// (RFC 6750 section 3). The token itself never appears in the response.
HttpResponse UnauthorizedProblem(bool token_was_presented);

/// 404 with `detail` ("no controller c-1", "no route GET /v2/x").
HttpResponse NotFoundProblem(std::string detail);

/// 405 with `Allow: <allowed_methods joined by ", ">`.
HttpResponse MethodNotAllowedProblem(std::string_view method,
                                     const std::vector<std::string>& allowed_methods);

/// 413: "JSON text of <body_bytes> bytes exceeds the limit of <limit_bytes>
/// bytes" (the contract's example wording).
HttpResponse PayloadTooLargeProblem(size_t body_bytes, size_t limit_bytes);

/// 415: the body must be application/json; `received_content_type` (may be
/// empty) is named in the detail.
HttpResponse UnsupportedMediaTypeProblem(std::string_view received_content_type);

/// 503 overloaded with `Retry-After: <retry_after_seconds>` (negative values
/// are sent as 0). Use it for a full queue: the Status of a full queue is
/// kResourceExhausted, which ProblemFromStatus otherwise reads as a content
/// limit (422).
HttpResponse OverloadedProblem(std::string detail, int retry_after_seconds = 1);

/// 503 unavailable ("Not ready") with Retry-After, for /readyz.
HttpResponse NotReadyProblem(std::string detail, int retry_after_seconds = 1);

/// 500 with `detail`; callers must pass text fit for clients (not an
/// exception message).
HttpResponse InternalProblem(std::string detail);

/// How ProblemFromStatus reads kResourceExhausted, which status.h uses both
/// for a size limit of the request's content and for a full queue.
enum class ResourceExhaustedMeaning {
  kContentLimit,  ///< 422 resource-limit with the Status field.
  kQueueFull,     ///< 503 overloaded with Retry-After.
};

/// Maps a failed Status to its problem response (table at the top of this
/// file). `retry_after_seconds` is used by every 503 it produces.
HttpResponse ProblemFromStatus(
    const Status& status,
    ResourceExhaustedMeaning resource_exhausted = ResourceExhaustedMeaning::kContentLimit,
    int retry_after_seconds = 1);

}  // namespace drc::http
