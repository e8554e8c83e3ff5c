#include "server/http/http_application.h"

#include <strings.h>

#include <chrono>
#include <exception>
#include <random>
#include <utility>
#include <vector>

#include "common/json_parse.h"
#include "server/http/problem.h"

namespace drc::http {
namespace {

using json = nlohmann::json;

std::string_view TrimSpaces(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  return text;
}

// Adds the request id as the problem's `instance` unless the handler set one.
void AddProblemInstance(HttpResponse& response, const std::string& request_id) {
  if (response.content_type != kProblemContentType) return;
  json body = json::parse(response.body, nullptr, /*allow_exceptions=*/false);
  if (!body.is_object() || body.contains("instance")) return;
  body["instance"] = request_id;
  response.body = DumpJson(body);
}

}  // namespace

StatusOr<json> ParseStrictJson(std::string_view body) {
  // The request model's parser: one set of rules for drc and drcd.
  return drc::ParseJson(body, body.size() + 1);
}

std::optional<std::string> SaneRequestId(std::string_view candidate) {
  constexpr size_t kMaxLength = 64;
  if (candidate.empty() || candidate.size() > kMaxLength) return std::nullopt;
  for (char c : candidate) {
    bool allowed = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                   c == '.' || c == '_' || c == '~' || c == '-';
    if (!allowed) return std::nullopt;
  }
  return std::string(candidate);
}

std::string NewRequestId() {
  thread_local std::mt19937_64 generator{std::random_device{}()};
  static constexpr char kDigits[] = "0123456789abcdef";
  uint64_t bits = generator();
  std::string id = "r-";
  for (int shift = 60; shift >= 0; shift -= 4) id += kDigits[(bits >> shift) & 0xF];
  return id;
}

bool IsOperationalPath(std::string_view path) {
  return path == "/healthz" || path == "/readyz" || path == "/metrics";
}

bool IsJsonContentType(std::string_view content_type) {
  std::string_view media_type = TrimSpaces(content_type.substr(0, content_type.find(';')));
  return media_type.size() == kJsonContentType.size() &&
         strncasecmp(media_type.data(), kJsonContentType.data(), kJsonContentType.size()) == 0;
}

HttpApplication::HttpApplication(HttpApplicationOptions options, BearerAuthenticator authenticator,
                                 MetricsRegistry& registry)
    : options_(std::move(options)),
      authenticator_(std::move(authenticator)),
      registry_(registry),
      metrics_(registry),
      logger_(options_.log_sink) {
  if (!options_.parse_json) options_.parse_json = ParseStrictJson;
  RegisterOperationalRoutes();
}

void HttpApplication::RegisterOperationalRoutes() {
  const RouteOptions open{.requires_auth = false, .json_body = false};
  // The four registrations below cannot collide or be malformed; a failure
  // would be a bug caught by the tests, so the Status is only asserted.
  Status status = router_.Add(
      "GET", "/healthz",
      [this](const HttpRequest&, const RequestContext&) {
        return JsonResponse(200, {{"status", "ok"}, {"version", options_.version}});
      },
      open);
  if (status.ok()) {
    status = router_.Add(
        "GET", "/readyz",
        [this](const HttpRequest&, const RequestContext&) {
          if (!options_.readiness) {
            return NotReadyProblem("readiness is not configured", options_.not_ready_retry_after_seconds);
          }
          StatusOr<json> readiness = options_.readiness();
          if (!readiness.ok()) {
            return NotReadyProblem(readiness.status().message(), options_.not_ready_retry_after_seconds);
          }
          return JsonResponse(200, *readiness);
        },
        open);
  }
  if (status.ok()) {
    status = router_.Add(
        "GET", "/metrics",
        [this](const HttpRequest&, const RequestContext&) {
          HttpResponse response;
          response.content_type = std::string(kPrometheusContentType);
          response.body = registry_.RenderPrometheusText();
          return response;
        },
        open);
  }
  if (status.ok()) {
    // Authenticated: the contract gives this path no `security: []` and
    // declares its 401.
    status = router_.Add(
        "GET", "/v1/openapi.yaml",
        [this](const HttpRequest&, const RequestContext&) {
          HttpResponse response;
          response.content_type = "application/yaml";
          response.body = options_.openapi_yaml;
          return response;
        },
        RouteOptions{.requires_auth = true, .json_body = false});
  }
  if (!status.ok()) std::terminate();
}

HttpApplication::Outcome HttpApplication::Dispatch(HttpRequest& request,
                                                   std::chrono::steady_clock::time_point received_at) {
  Outcome outcome;
  if (request.body.size() > options_.max_body_bytes) {
    outcome.response = PayloadTooLargeProblem(request.body.size(), options_.max_body_bytes);
    return outcome;
  }
  RouteMatch match = router_.Match(request.method, request.path);
  // TRACE would echo the request (credentials included) and CONNECT would
  // make drcd a tunnel: neither is served on any path, whatever routes say.
  if (request.method == "TRACE" || request.method == "CONNECT") {
    outcome.response = MethodNotAllowedProblem(request.method, match.allowed_methods);
    return outcome;
  }
  if (match.route == nullptr) {
    if (match.allowed_methods.empty()) {
      constexpr size_t kMaxEchoedPath = 200;
      outcome.response = NotFoundProblem("no route " + request.method + " " +
                                         request.path.substr(0, kMaxEchoedPath));
    } else {
      outcome.response = MethodNotAllowedProblem(request.method, match.allowed_methods);
    }
    return outcome;
  }
  const Route& route = *match.route;
  outcome.route = route.path_template;
  request.path_params = std::move(match.path_params);

  if (route.options.requires_auth) {
    std::optional<std::string_view> authorization = FindHeader(request, "authorization");
    outcome.principal = authenticator_.Authenticate(authorization);
    if (!outcome.principal) {
      outcome.response = UnauthorizedProblem(authorization.has_value());
      return outcome;
    }
  }
  const Principal principal =
      outcome.principal.value_or(Principal{std::string(kAnonymousOwnerKey), /*anonymous=*/true});

  std::optional<json> body;
  if (route.options.json_body) {
    std::optional<std::string_view> content_type = FindHeader(request, "content-type");
    if (!content_type || !IsJsonContentType(*content_type)) {
      outcome.response = UnsupportedMediaTypeProblem(content_type.value_or(""));
      return outcome;
    }
    StatusOr<json> parsed = options_.parse_json(request.body);
    if (!parsed.ok()) {
      // A count the parser stopped at (entries, nodes) is the content's
      // size, not its syntax: 422 resource-limit naming the field.
      outcome.response = parsed.status().code() == StatusCode::kResourceExhausted
                             ? ProblemFromStatus(parsed.status())
                             : MalformedJsonProblem(parsed.status().message(), parsed.status().field());
      return outcome;
    }
    body = std::move(*parsed);
  }
  RequestContext context{principal, body ? &*body : nullptr, route.path_template, request.request_id,
                         received_at};
  outcome.response = route.handler(request, context);
  return outcome;
}

void HttpApplication::AssignRequestId(HttpRequest& request) {
  std::optional<std::string> client_id;
  if (std::optional<std::string_view> header = FindHeader(request, "x-request-id")) {
    client_id = SaneRequestId(*header);
  }
  request.request_id = client_id ? *client_id : NewRequestId();
}

HttpResponse HttpApplication::Handle(HttpRequest request) {
  const auto received_at = std::chrono::steady_clock::now();
  AssignRequestId(request);
  Outcome outcome;
  std::optional<std::string> error;
  try {
    outcome = Dispatch(request, received_at);
  } catch (const std::exception& exception) {
    error = exception.what();
  } catch (...) {
    error = "an exception that is not a std::exception";
  }
  if (error) {
    // The exception's text may hold internals; it goes to the log only.
    outcome.response = InternalProblem("an internal error occurred; the server log has request id " +
                                       request.request_id);
  }
  return Finish(request, std::move(outcome), error, received_at);
}

HttpResponse HttpApplication::Reject(HttpRequest request, HttpResponse response) {
  const auto received_at = std::chrono::steady_clock::now();
  AssignRequestId(request);
  Outcome outcome;
  outcome.response = std::move(response);
  return Finish(request, std::move(outcome), std::nullopt, received_at);
}

HttpResponse HttpApplication::Finish(const HttpRequest& request, Outcome outcome,
                                     const std::optional<std::string>& error,
                                     std::chrono::steady_clock::time_point received_at) {
  HttpResponse& response = outcome.response;
  try {
    AddProblemInstance(response, request.request_id);
  } catch (...) {
    // The problem is still valid without `instance`.
  }
  response.headers.emplace_back("X-Request-Id", request.request_id);

  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - received_at).count();
  try {
    metrics_.http_requests_total.Increment(
        {outcome.route, request.method, std::to_string(response.status)});
    metrics_.http_request_duration_seconds.Observe({outcome.route}, seconds);

    RequestLogEntry entry;
    entry.request_id = request.request_id;
    entry.method = request.method;
    entry.route = outcome.route;
    entry.status = response.status;
    entry.duration_ms = seconds * 1000.0;
    if (outcome.principal) {
      constexpr size_t kFingerprintLength = 12;
      entry.owner_fingerprint = outcome.principal->owner_key.substr(0, kFingerprintLength);
    }
    entry.remote_address = request.remote_address;
    entry.request_bytes = request.body.size();
    entry.response_bytes = response.body.size();
    entry.error = error;
    logger_.Log(entry);
  } catch (...) {
    // Observability must never fail the request (bad_alloc at worst).
  }
  return std::move(response);
}

}  // namespace drc::http
