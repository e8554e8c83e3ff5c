#pragma once

// HttpApplication: everything drcd does with an HTTP request except the
// socket. It owns the route table and, in Handle, applies in this order:
//   request id -> body size limit (413) -> route (404 / 405 + Allow) ->
//   bearer auth if the route needs it (401) -> for JSON routes the
//   Content-Type (415) and strict JSON parsing (400) -> the handler ->
//   X-Request-Id header, problem `instance`, metrics, one log line.
// Any exception from a handler becomes a 500 problem; none crosses Handle.
//
// How the application plugs in: it registers its own routes on router()
// before serving, one small lambda per route that decodes, submits and
// encodes, e.g.
//
//   HttpApplication app(options, std::move(authenticator), registry);
//   Router& routes = app.router();
//   DRC_RETURN_IF_ERROR(routes.Add("POST", "/v1/tighten",
//       [&](const HttpRequest&, const RequestContext& context) {
//         return JsonOrProblem(service.Run("tighten", *context.json_body));
//       }, {.requires_auth = true, .json_body = true}));
//   DRC_RETURN_IF_ERROR(routes.Add("POST", "/v1/controllers/{id}/step",
//       [&](const HttpRequest& request, const RequestContext& context) {
//         return JsonOrProblem(controllers.Step(context.principal.owner_key,
//                                               request.path_params.at("id"), *context.json_body));
//       }, {.requires_auth = true, .json_body = true}));
//
// A full queue must be answered with OverloadedProblem (503 + Retry-After),
// or ProblemFromStatus(status, ResourceExhaustedMeaning::kQueueFull).

#include <chrono>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "common/json_parse.h"
#include "server/http/bearer_auth.h"
#include "server/http/http_types.h"
#include "server/http/metrics.h"
#include "server/http/request_log.h"
#include "server/http/router.h"
#include "common/status.h"

namespace drc::http {

/// Default body size limit: 8 MiB, the contract's `kDefaultMaxJsonBytes`.
inline constexpr size_t kDefaultMaxBodyBytes = size_t{8} << 20;

/// Deepest array/object nesting the default parser accepts (the contract:
/// "nesting deeper than 128" is malformed).
inline constexpr int kMaxJsonNestingDepth = drc::kMaxJsonDepth;

/// Parses a request body. A failure is answered 400 malformed-json with
/// the Status message as detail and its field as `field`, except
/// kResourceExhausted (a content limit counted while parsing, e.g. "has more
/// than 100000 entries"), which is 422 resource-limit.
using JsonBodyParser = std::function<StatusOr<nlohmann::json>(std::string_view body)>;

/// The default JsonBodyParser: one strict JSON document (no comments, no
/// trailing data), no duplicate keys ("duplicate field" at the key's
/// pointer), nesting at most kMaxJsonNestingDepth, every number within
/// double range ("must be a finite number" at its pointer); syntax errors
/// say "malformed JSON at byte K: ...". It is drc::ParseJson, the request
/// model's parser, without its size limit (the body limit applies first).
StatusOr<nlohmann::json> ParseStrictJson(std::string_view body);

/// What /readyz reports: ok with the `Readiness` JSON object of the
/// contract (answered 200), or a failure whose message is the 503 detail.
using ReadinessCheck = std::function<StatusOr<nlohmann::json>()>;

/// Settings of an HttpApplication.
struct HttpApplicationOptions {
  /// Bodies longer than this get 413 (checked before any parsing).
  size_t max_body_bytes = kDefaultMaxBodyBytes;
  /// The daemon's version, reported by /healthz.
  std::string version = "0.1.0";
  /// The OpenAPI document served at GET /v1/openapi.yaml, byte for byte.
  std::string openapi_yaml;
  /// Called for every GET /readyz (from request threads; must be
  /// thread-safe). Unset: /readyz answers 503 "readiness is not configured".
  ReadinessCheck readiness;
  /// Body parser of JSON routes; unset means ParseStrictJson.
  JsonBodyParser parse_json;
  /// Receives one line per request; unset means stderr.
  LogSink log_sink;
  /// Retry-After seconds of the /readyz 503.
  int not_ready_retry_after_seconds = 1;
};

/// The transport-independent HTTP application of drcd.
///
/// Thread-safety: after the routes are registered, Handle may be called
/// from any number of threads at once (the router and authenticator are
/// read-only, metrics and the logger synchronize themselves).
class HttpApplication {
 public:
  /// `authenticator` decides who may call routes that require auth;
  /// `registry` (which must outlive this object) receives the HTTP metrics
  /// and is rendered by GET /metrics. Registers /healthz, /readyz, /metrics
  /// (no auth) and /v1/openapi.yaml (auth, as the contract declares).
  HttpApplication(HttpApplicationOptions options, BearerAuthenticator authenticator,
                  MetricsRegistry& registry);

  HttpApplication(const HttpApplication&) = delete;
  HttpApplication& operator=(const HttpApplication&) = delete;

  /// The route table, to register the application's routes on before the
  /// server starts (not synchronized with Handle).
  Router& router() { return router_; }

  /// Answers one request; never throws. See the file comment for the order
  /// of checks.
  HttpResponse Handle(HttpRequest request);

  /// Finishes a request the transport refused before it was read (e.g. a
  /// body over the limit, answered while draining it): assigns the id and
  /// records metrics and the log line like Handle. `request` has headers
  /// but no body; `response` is the problem to send.
  HttpResponse Reject(HttpRequest request, HttpResponse response);

  /// The authenticator (e.g. for CheckListenAddressAllowed).
  const BearerAuthenticator& authenticator() const { return authenticator_; }
  /// drcd's metric families in the registry given at construction.
  DrcdMetrics& metrics() { return metrics_; }
  /// The settings given at construction.
  const HttpApplicationOptions& options() const { return options_; }

 private:
  struct Outcome {
    HttpResponse response;
    std::string route = "unmatched";
    std::optional<Principal> principal;
  };
  static void AssignRequestId(HttpRequest& request);
  Outcome Dispatch(HttpRequest& request, std::chrono::steady_clock::time_point received_at);
  HttpResponse Finish(const HttpRequest& request, Outcome outcome,
                      const std::optional<std::string>& error,
                      std::chrono::steady_clock::time_point received_at);
  void RegisterOperationalRoutes();

  HttpApplicationOptions options_;
  BearerAuthenticator authenticator_;
  MetricsRegistry& registry_;
  DrcdMetrics metrics_;
  RequestLogger logger_;
  Router router_;
};

/// Returns `candidate` when it is a sane client request id (1..64 of
/// A-Z a-z 0-9 . _ ~ -, so that it is a valid URI reference for the
/// problem's `instance` and safe in a log line), else nullopt.
std::optional<std::string> SaneRequestId(std::string_view candidate);

/// A fresh random request id ("r-" + 16 hex digits).
std::string NewRequestId();

/// True for the paths of the operational routes HttpApplication registers
/// itself (/healthz, /readyz, /metrics): cheap, without auth, and answered
/// by the transport even to a client over its connection limit.
bool IsOperationalPath(std::string_view path);

/// True when a Content-Type value denotes application/json (parameters such
/// as charset are allowed; the comparison ignores case).
bool IsJsonContentType(std::string_view content_type);

}  // namespace drc::http
