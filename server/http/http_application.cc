#include "server/http/http_application.h"

#include <strings.h>

#include <chrono>
#include <exception>
#include <random>
#include <utility>
#include <vector>

#include "server/http/problem.h"

namespace drc::http {
namespace {

using json = nlohmann::json;

// RFC 6901 escaping of one reference token.
std::string PointerToken(std::string_view key) {
  std::string out;
  for (char c : key) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

// Builds the document from SAX events so that duplicate keys and depth can
// be checked where they occur (the DOM parser silently keeps the last
// duplicate).
class StrictDocumentBuilder {
 public:
  using string_t = json::string_t;

  bool null() { return Add(nullptr); }
  bool boolean(bool value) { return Add(value); }
  bool number_integer(json::number_integer_t value) { return Add(value); }
  bool number_unsigned(json::number_unsigned_t value) { return Add(value); }
  bool number_float(json::number_float_t value, const string_t&) { return Add(value); }
  bool string(string_t& value) { return Add(std::move(value)); }
  bool binary(json::binary_t& value) { return Add(std::move(value)); }
  bool start_object(size_t) { return Open(json::value_t::object); }
  bool start_array(size_t) { return Open(json::value_t::array); }
  bool end_object() { return Close(); }
  bool end_array() { return Close(); }
  bool key(string_t& name) {
    Frame& top = frames_.back();
    top.key = std::move(name);
    if (top.container->contains(top.key)) {
      failure_ = Status::Invalid(CurrentPointer(), "duplicate field");
      return false;
    }
    return true;
  }
  bool parse_error(size_t position, const std::string&, const json::exception& error) {
    constexpr int kNumberOverflow = 406;  // nlohmann's out_of_range.406
    if (error.id == kNumberOverflow) {
      failure_ = Status::Invalid(CurrentPointer(), "must be a finite number");
      return false;
    }
    std::string reason = error.what();
    size_t colon = reason.find(": ");  // drop "[json.exception...] parse error at line L, column C"
    if (colon != std::string::npos) reason.erase(0, colon + 2);
    constexpr size_t kMaxReasonLength = 200;
    if (reason.size() > kMaxReasonLength) reason = reason.substr(0, kMaxReasonLength) + "...";
    failure_ = Status::Invalid("", "malformed JSON at byte " + std::to_string(position) + ": " + reason);
    return false;
  }

  json& root() { return root_; }
  const Status& failure() const { return failure_; }

 private:
  struct Frame {
    json* container;
    std::string key;
  };

  template <typename Value>
  bool Add(Value&& value) {
    Insert(json(std::forward<Value>(value)));
    return true;
  }
  json* Insert(json value) {
    if (frames_.empty()) {
      root_ = std::move(value);
      return &root_;
    }
    Frame& top = frames_.back();
    if (top.container->is_array()) {
      top.container->push_back(std::move(value));
      return &top.container->back();
    }
    json& slot = (*top.container)[top.key];
    slot = std::move(value);
    return &slot;
  }
  bool Open(json::value_t type) {
    if (frames_.size() >= static_cast<size_t>(kMaxJsonNestingDepth)) {
      failure_ = Status::Invalid(CurrentPointer(), "nesting is deeper than " +
                                                       std::to_string(kMaxJsonNestingDepth) + " levels");
      return false;
    }
    frames_.push_back(Frame{Insert(json(type)), ""});
    return true;
  }
  bool Close() {
    frames_.pop_back();
    return true;
  }
  // Pointer of the value about to be added (an open array child has already
  // been appended, so its index is size - 1).
  std::string CurrentPointer() const {
    std::string pointer;
    for (size_t i = 0; i < frames_.size(); ++i) {
      const Frame& frame = frames_[i];
      pointer += '/';
      if (frame.container->is_array()) {
        pointer += std::to_string(frame.container->size() - (i + 1 < frames_.size() ? 1 : 0));
      } else {
        pointer += PointerToken(frame.key);
      }
    }
    return pointer;
  }

  json root_;
  std::vector<Frame> frames_;
  Status failure_;
};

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
  try {
    StrictDocumentBuilder builder;
    bool parsed = json::sax_parse(body.begin(), body.end(), &builder, json::input_format_t::json,
                                  /*strict=*/true, /*ignore_comments=*/false);
    if (!builder.failure().ok()) return builder.failure();
    if (!parsed) return Status::Invalid("", "malformed JSON");
    return std::move(builder.root());
  } catch (const std::exception& error) {
    return Status::Invalid("", std::string("malformed JSON: ") + error.what());
  }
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
      outcome.response = MalformedJsonProblem(parsed.status().message(), parsed.status().field());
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
