#include "server/http/problem.h"

#include <algorithm>
#include <utility>

namespace drc::http {
namespace {

struct ProblemKind {
  std::string_view urn;
  std::string_view title;
  int status;
};

ProblemKind KindOf(ProblemType type) {
  switch (type) {
    case ProblemType::kMalformedJson:
      return {"urn:drc:problem:malformed-json", "Malformed JSON", 400};
    case ProblemType::kUnauthorized:
      return {"urn:drc:problem:unauthorized", "Unauthorized", 401};
    case ProblemType::kNotFound:
      return {"urn:drc:problem:not-found", "Not found", 404};
    case ProblemType::kMethodNotAllowed:
      return {"urn:drc:problem:method-not-allowed", "Method not allowed", 405};
    case ProblemType::kPayloadTooLarge:
      return {"urn:drc:problem:payload-too-large", "Payload too large", 413};
    case ProblemType::kUnsupportedMediaType:
      return {"urn:drc:problem:unsupported-media-type", "Unsupported media type", 415};
    case ProblemType::kMalformedRequest:
      return {"urn:drc:problem:malformed-request", "Malformed request", 400};
    case ProblemType::kUriTooLong:
      return {"urn:drc:problem:uri-too-long", "URI too long", 414};
    case ProblemType::kHeaderFieldsTooLarge:
      return {"urn:drc:problem:header-fields-too-large", "Request header fields too large", 431};
    case ProblemType::kInvalidArgument:
      return {"urn:drc:problem:invalid-argument", "Invalid request", 422};
    case ProblemType::kResourceLimit:
      return {"urn:drc:problem:resource-limit", "Request too large", 422};
    case ProblemType::kQuotaExceeded:
      return {"urn:drc:problem:quota-exceeded", "Quota exceeded", 429};
    case ProblemType::kInsufficientStorage:
      return {"urn:drc:problem:insufficient-storage", "Insufficient storage", 507};
    case ProblemType::kOverloaded:
      return {"urn:drc:problem:overloaded", "Service overloaded", 503};
    case ProblemType::kDeadlineExceeded:
      return {"urn:drc:problem:deadline-exceeded", "Deadline exceeded", 504};
    case ProblemType::kUnavailable:
      return {"urn:drc:problem:unavailable", "Not ready", 503};
    case ProblemType::kInternal:
      break;
  }
  return {"urn:drc:problem:internal", "Internal error", 500};
}

HttpResponse WithRetryAfter(HttpResponse response, int retry_after_seconds) {
  response.headers.emplace_back("Retry-After", std::to_string(std::max(0, retry_after_seconds)));
  return response;
}

}  // namespace

std::string_view ProblemTypeUrn(ProblemType type) { return KindOf(type).urn; }
std::string_view ProblemTitle(ProblemType type) { return KindOf(type).title; }
int ProblemHttpStatus(ProblemType type) { return KindOf(type).status; }

bool IsJsonPointer(std::string_view pointer) {
  if (pointer.empty()) return true;
  if (pointer.front() != '/') return false;
  for (size_t i = 0; i < pointer.size(); ++i) {
    if (pointer[i] != '~') continue;
    if (i + 1 >= pointer.size() || (pointer[i + 1] != '0' && pointer[i + 1] != '1')) return false;
  }
  return true;
}

HttpResponse MakeProblemResponse(const Problem& problem) {
  const ProblemKind kind = KindOf(problem.type);
  nlohmann::json body = {
      {"type", kind.urn}, {"title", kind.title}, {"status", kind.status}, {"detail", problem.detail}};
  if (problem.field) body["field"] = IsJsonPointer(*problem.field) ? *problem.field : "";
  if (problem.instance) body["instance"] = *problem.instance;
  HttpResponse response;
  response.status = kind.status;
  response.content_type = std::string(kProblemContentType);
  response.body = DumpJson(body);
  return response;
}

HttpResponse MalformedJsonProblem(std::string detail, std::string field) {
  return MakeProblemResponse({ProblemType::kMalformedJson, std::move(detail), std::move(field), {}});
}

HttpResponse UnauthorizedProblem(bool token_was_presented) {
  HttpResponse response = MakeProblemResponse(
      {ProblemType::kUnauthorized,
       token_was_presented ? "the bearer token is not valid" : "a valid bearer token is required",
       {},
       {}});
  response.headers.emplace_back(
      "WWW-Authenticate",
      token_was_presented ? R"(Bearer realm="drcd", error="invalid_token")" : R"(Bearer realm="drcd")");
  return response;
}

HttpResponse NotFoundProblem(std::string detail) {
  return MakeProblemResponse({ProblemType::kNotFound, std::move(detail), {}, {}});
}

HttpResponse MethodNotAllowedProblem(std::string_view method,
                                     const std::vector<std::string>& allowed_methods) {
  std::string allow;
  for (const std::string& allowed : allowed_methods) {
    if (!allow.empty()) allow += ", ";
    allow += allowed;
  }
  HttpResponse response = MakeProblemResponse(
      {ProblemType::kMethodNotAllowed,
       std::string(method) + " is not allowed here; allowed: " + allow,
       {},
       {}});
  response.headers.emplace_back("Allow", allow);
  return response;
}

HttpResponse PayloadTooLargeProblem(size_t body_bytes, size_t limit_bytes) {
  return MakeProblemResponse({ProblemType::kPayloadTooLarge,
                              "JSON text of " + std::to_string(body_bytes) +
                                  " bytes exceeds the limit of " + std::to_string(limit_bytes) +
                                  " bytes",
                              {},
                              {}});
}

HttpResponse UnsupportedMediaTypeProblem(std::string_view received_content_type) {
  std::string detail = "the body must be application/json";
  if (received_content_type.empty()) {
    detail += " (no Content-Type was sent)";
  } else {
    // Bounded, so that a hostile header cannot bloat the answer.
    constexpr size_t kMaxEchoedLength = 100;
    detail += " (got " + std::string(received_content_type.substr(0, kMaxEchoedLength)) + ")";
  }
  return MakeProblemResponse({ProblemType::kUnsupportedMediaType, std::move(detail), {}, {}});
}

HttpResponse OverloadedProblem(std::string detail, int retry_after_seconds) {
  return WithRetryAfter(MakeProblemResponse({ProblemType::kOverloaded, std::move(detail), {}, {}}),
                        retry_after_seconds);
}

HttpResponse NotReadyProblem(std::string detail, int retry_after_seconds) {
  return WithRetryAfter(MakeProblemResponse({ProblemType::kUnavailable, std::move(detail), {}, {}}),
                        retry_after_seconds);
}

HttpResponse InternalProblem(std::string detail) {
  return MakeProblemResponse({ProblemType::kInternal, std::move(detail), {}, {}});
}

HttpResponse ProblemFromStatus(const Status& status, ResourceExhaustedMeaning resource_exhausted,
                               int retry_after_seconds) {
  // A field is sent only when the Status names one, except for 422, whose
  // contract text says `field` points at the culprit ("" = whole body).
  std::optional<std::string> field;
  if (!status.field().empty()) field = status.field();
  switch (status.code()) {
    case StatusCode::kInvalidArgument:
      return MakeProblemResponse(
          {ProblemType::kInvalidArgument, status.message(), status.field(), {}});
    case StatusCode::kResourceExhausted:
      if (resource_exhausted == ResourceExhaustedMeaning::kQueueFull) {
        return OverloadedProblem(status.message(), retry_after_seconds);
      }
      return MakeProblemResponse({ProblemType::kResourceLimit, status.message(), status.field(), {}});
    case StatusCode::kDeadlineExceeded:
      return MakeProblemResponse({ProblemType::kDeadlineExceeded, status.message(), field, {}});
    case StatusCode::kNotFound:
      return MakeProblemResponse({ProblemType::kNotFound, status.message(), field, {}});
    case StatusCode::kUnavailable:
    case StatusCode::kCancelled:
    case StatusCode::kAborted:
      return WithRetryAfter(
          MakeProblemResponse({ProblemType::kOverloaded, status.message(), field, {}}),
          retry_after_seconds);
    case StatusCode::kQuotaExceeded:
      return MakeProblemResponse({ProblemType::kQuotaExceeded, status.message(), field, {}});
    case StatusCode::kInsufficientStorage:
      return MakeProblemResponse({ProblemType::kInsufficientStorage, status.message(), field, {}});
    case StatusCode::kInternal:
      return MakeProblemResponse({ProblemType::kInternal, status.message(), field, {}});
    case StatusCode::kUnauthenticated: {
      HttpResponse response = MakeProblemResponse({ProblemType::kUnauthorized, status.message(), field, {}});
      response.headers.emplace_back("WWW-Authenticate", R"(Bearer realm="drcd")");
      return response;
    }
    case StatusCode::kOk:
      break;
  }
  return InternalProblem("an ok status was reported as an error");
}

}  // namespace drc::http
