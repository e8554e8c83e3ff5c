#pragma once

// HttpApplication::Handle's contract (server/http/http_application.h) on
// any request, without a socket. The application is drcd's adapter with
// its operational routes (/healthz, /readyz, /metrics, /v1/openapi.yaml)
// and every drcd route path answered decode-only: a JSON route decodes its
// body with the request model's decoder and answers the re-encoded request
// (or the decoder's problem), the GET and DELETE routes of one object
// answer 404. Every response must
//   - have a status 200..499 (nothing here may answer a 5xx);
//   - carry exactly one sane X-Request-Id, the client's when it was sane;
//   - have no CR, LF or NUL in a header (no response splitting);
//   - be a problem+json object with the contract's type, title, status,
//     instance and a JSON pointer as field, for every 4xx;
//   - carry Allow on a 405 and WWW-Authenticate on a 401;
//   - never contain the bearer token unless the client put it elsewhere
//     than in Authorization (nor may the log line);
//   - answer a JSON route with a valid token, a JSON Content-Type and a
//     body that parses and decodes with success and the re-encoded request;
//   - render /metrics as well-formed Prometheus text, whatever methods and
//     paths came before.
//
// Fuzz input: up to four requests separated by a line "--next--"; each is
// a request line "METHOD PATH", header lines "name: value", an empty line
// and the body (lines end with "\n"; a "\r" before it is dropped).

#include <string>
#include <string_view>

#include "fuzz/contract_status.h"

namespace drc::fuzz {

/// The bearer token the fuzzed application accepts.
inline constexpr std::string_view kFuzzToken = "fuzz-token";
/// Bodies over this get 413 (small, so that fuzzing reaches it).
inline constexpr std::size_t kFuzzMaxBodyBytes = 4096;

/// Handles every request of `input` on a fresh application and checks
/// each response.
Status CheckHttpContract(std::string_view input);

/// A fuzz input of one request with a valid token and a JSON body.
std::string HttpJsonInput(std::string_view method, std::string_view path, std::string_view body);

}  // namespace drc::fuzz
