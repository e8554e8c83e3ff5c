#include "fuzz/http_contract.h"

#include <cctype>
#include <cstdlib>
#include <functional>
#include <memory>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/controller_codec.h"
#include "api/json_codec.h"
#include "fuzz/json_codecs.h"
#include "server/http/http_application.h"
#include "server/http/problem.h"

namespace drc::fuzz {
namespace {

using nlohmann::json;
using http::HttpRequest;
using http::HttpResponse;
using http::RequestContext;

constexpr std::string_view kSeparator = "\n--next--\n";
constexpr int kMaxRequests = 4;

// drcd's JSON routes: the request codecs, each with its route.
const std::vector<const JsonCodec*>& JsonRoutes() {
  static const std::vector<const JsonCodec*> routes = [] {
    std::vector<const JsonCodec*> requests;
    for (const JsonCodec& codec : JsonCodecs()) {
      if (!codec.route.empty()) requests.push_back(&codec);
    }
    return requests;
  }();
  return routes;
}

// The application with drcd's routes, decode-only; `log` receives the log
// lines. Built per input so that no input depends on the ones before.
struct Application {
  http::MetricsRegistry registry;
  std::string log;
  std::unique_ptr<http::HttpApplication> application;

  Application() {
    http::HttpApplicationOptions options;
    options.max_body_bytes = kFuzzMaxBodyBytes;
    options.openapi_yaml = "openapi: 3.1.0\n";
    options.readiness = [] { return StatusOr<json>(json{{"status", "ready"}}); };
    options.log_sink = [this](std::string_view line) { log.append(line).append("\n"); };
    StatusOr<http::BearerAuthenticator> authenticator =
        http::BearerAuthenticator::FromTokenLines(std::string(kFuzzToken), "fuzz tokens");
    if (!authenticator.ok()) std::abort();
    application = std::make_unique<http::HttpApplication>(std::move(options), std::move(*authenticator), registry);
    http::Router& routes = application->router();
    bool added = true;
    for (const JsonCodec* route : JsonRoutes()) {
      added &=
          routes
              .Add("POST", std::string(route->route),
                   [route](const HttpRequest&, const RequestContext& context) {
                     return http::JsonOrProblem(route->decode_then_encode(*context.json_body), route->success_status);
                   },
                   {.requires_auth = true, .json_body = true})
              .ok();
    }
    for (const char* collection : {"/v1/controllers", "/v1/experiments"}) {
      const json empty = std::string(collection) == "/v1/controllers" ? api::Encode(api::ControllerList{})
                                                                      : api::Encode(api::ExperimentList{});
      added &= routes.Add("GET", collection, [empty](const HttpRequest&, const RequestContext&) {
                        return http::JsonResponse(200, empty);
                      }).ok();
      for (const char* method : {"GET", "DELETE"}) {
        added &= routes.Add(method, std::string(collection) + "/{id}",
                            [](const HttpRequest& request, const RequestContext&) {
                              return http::NotFoundProblem("no object " + request.path_params.at("id"));
                            })
                     .ok();
      }
    }
    if (!added) std::abort();
  }
};

std::string Lower(std::string_view text) {
  std::string lower(text);
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return lower;
}

std::string_view TrimLeft(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  return text;
}

// Takes one line (without its "\n" and a trailing "\r") off the front.
std::string_view TakeLine(std::string_view& text) {
  const size_t end = text.find('\n');
  std::string_view line = text.substr(0, end);
  text = end == std::string_view::npos ? std::string_view() : text.substr(end + 1);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  return line;
}

HttpRequest ParseRequest(std::string_view text) {
  HttpRequest request;
  const std::string_view request_line = TakeLine(text);
  const size_t space = request_line.find(' ');
  request.method = std::string(request_line.substr(0, space));
  if (space != std::string_view::npos) request.path = std::string(request_line.substr(space + 1));
  while (!text.empty()) {
    const std::string_view line = TakeLine(text);
    if (line.empty()) break;
    const size_t colon = line.find(':');
    request.headers.emplace(Lower(line.substr(0, colon)),
                            colon == std::string_view::npos ? "" : std::string(TrimLeft(line.substr(colon + 1))));
  }
  request.body = std::string(text);
  request.remote_address = "127.0.0.1:40000";
  return request;
}

std::optional<std::string> First(const HttpRequest& request, const char* name) {
  std::optional<std::string_view> value = http::FindHeader(request, name);
  return value ? std::optional<std::string>(*value) : std::nullopt;
}

// The JSON route `request` addresses (POST, the path's segments matching
// the template's), or null; written independently of the Router.
const JsonCodec* AddressedJsonRoute(const HttpRequest& request) {
  if (request.method != "POST") return nullptr;
  for (const JsonCodec* route : JsonRoutes()) {
    const std::string pattern(route->route);
    const size_t parameter = pattern.find("{id}");
    if (parameter == std::string::npos) {
      if (request.path == pattern) return route;
      continue;
    }
    const std::string prefix = pattern.substr(0, parameter);
    const std::string suffix = pattern.substr(parameter + 4);
    const std::string& path = request.path;
    if (path.size() > prefix.size() + suffix.size() && path.compare(0, prefix.size(), prefix) == 0 &&
        path.compare(path.size() - suffix.size(), suffix.size(), suffix) == 0 &&
        path.substr(prefix.size(), path.size() - prefix.size() - suffix.size()).find('/') == std::string::npos) {
      return route;
    }
  }
  return nullptr;
}

// The answer the contract fixes for `request`, when it fixes one: a JSON
// route reached with a valid token, a JSON Content-Type and a body within
// the limit that parses and decodes.
std::optional<HttpResponse> FixedAnswer(const HttpRequest& request) {
  const JsonCodec* route = AddressedJsonRoute(request);
  if (route == nullptr || request.body.size() > kFuzzMaxBodyBytes) return std::nullopt;
  if (First(request, "authorization") != "Bearer " + std::string(kFuzzToken)) return std::nullopt;
  const std::optional<std::string> content_type = First(request, "content-type");
  if (!content_type || !http::IsJsonContentType(*content_type)) return std::nullopt;
  StatusOr<json> body = drc::ParseJson(request.body, request.body.size() + 1);
  if (!body.ok()) return std::nullopt;
  StatusOr<json> decoded = route->decode_then_encode(*body);
  if (!decoded.ok()) return std::nullopt;
  return http::JsonResponse(route->success_status, *decoded);
}

bool HasLineBreakOrNul(std::string_view text) { return text.find_first_of(std::string_view("\r\n\0", 3)) != std::string_view::npos; }

// Prometheus text format 0.0.4: "# HELP|TYPE ..." or
// name[{label="escaped value",...}] value.
Status CheckPrometheusText(std::string_view text) {
  auto is_name_char = [](char c, bool first) {
    return std::isalpha(static_cast<unsigned char>(c)) || c == '_' || c == ':' ||
           (!first && std::isdigit(static_cast<unsigned char>(c)));
  };
  while (!text.empty()) {
    const std::string line(TakeLine(text));
    if (line.empty()) continue;
    if (line[0] == '#') {
      if (line.rfind("# HELP ", 0) != 0 && line.rfind("# TYPE ", 0) != 0) {
        return ContractBroken("/metrics comment line: " + line);
      }
      continue;
    }
    size_t i = 0;
    while (i < line.size() && is_name_char(line[i], i == 0)) ++i;
    if (i == 0) return ContractBroken("/metrics line without a metric name: " + line.substr(0, 200));
    if (i < line.size() && line[i] == '{') {
      ++i;
      while (i < line.size() && line[i] != '}') {
        const size_t name_start = i;
        while (i < line.size() && is_name_char(line[i], i == name_start) && line[i] != ':') ++i;
        if (i == name_start || i + 1 >= line.size() || line[i] != '=' || line[i + 1] != '"') {
          return ContractBroken("/metrics label is not name=\"value\": " + line.substr(0, 200));
        }
        i += 2;
        while (i < line.size() && line[i] != '"') {
          if (line[i] == '\\') {
            if (i + 1 >= line.size() || (line[i + 1] != '\\' && line[i + 1] != '"' && line[i + 1] != 'n')) {
              return ContractBroken("/metrics label value has a bad escape: " + line.substr(0, 200));
            }
            ++i;
          }
          ++i;
        }
        if (i >= line.size()) return ContractBroken("/metrics label value is not closed: " + line.substr(0, 200));
        ++i;
        if (i < line.size() && line[i] == ',') ++i;
      }
      if (i >= line.size()) return ContractBroken("/metrics labels are not closed: " + line.substr(0, 200));
      ++i;
    }
    if (i >= line.size() || line[i] != ' ') {
      return ContractBroken("/metrics sample without a value: " + line.substr(0, 200));
    }
    const std::string value = line.substr(i + 1);
    char* end = nullptr;
    std::strtod(value.c_str(), &end);
    if (value.empty() || *end != '\0') return ContractBroken("/metrics sample value '" + value + "' is not a number");
  }
  return Status();
}

Status CheckResponse(const HttpRequest& request, const HttpResponse& response, bool token_elsewhere) {
  const std::string what = "answer " + std::to_string(response.status) + " to " + request.method.substr(0, 40) + " " +
                           request.path.substr(0, 80);
  if (response.status < 200 || response.status > 499) {
    return ContractBroken(what + ": a 5xx (or no status) for a client's request");
  }

  int request_ids = 0;
  for (const auto& [name, value] : response.headers) {
    if (HasLineBreakOrNul(name) || HasLineBreakOrNul(value)) {
      return ContractBroken(what + ": header " + name + " has CR, LF or NUL");
    }
    if (Lower(name) != "x-request-id") continue;
    ++request_ids;
    if (!http::SaneRequestId(value)) return ContractBroken(what + ": X-Request-Id '" + value + "' is not sane");
    const std::optional<std::string> sent = First(request, "x-request-id");
    if (sent && http::SaneRequestId(*sent) && value != *sent) {
      return ContractBroken(what + ": the client's X-Request-Id was not kept");
    }
  }
  if (request_ids != 1) return ContractBroken(what + ": " + std::to_string(request_ids) + " X-Request-Id headers");
  const std::string request_id(*http::FindHeader(response, "X-Request-Id"));

  if (!token_elsewhere) {
    if (response.body.find(kFuzzToken) != std::string::npos) {
      return ContractBroken(what + ": the body shows the bearer token");
    }
    for (const auto& header : response.headers) {
      if (header.second.find(kFuzzToken) != std::string::npos) {
        return ContractBroken(what + ": a header shows the bearer token");
      }
    }
  }

  if (response.status >= 400) {
    if (response.content_type != http::kProblemContentType) {
      return ContractBroken(what + ": a 4xx that is not problem+json");
    }
    const json problem = json::parse(response.body, nullptr, /*allow_exceptions=*/false);
    if (!problem.is_object()) return ContractBroken(what + ": the problem body is not a JSON object");
    if (!problem.contains("type") || !problem["type"].is_string() ||
        problem["type"].get<std::string>().rfind("urn:drc:problem:", 0) != 0) {
      return ContractBroken(what + ": the problem has no urn:drc:problem: type");
    }
    if (!problem.contains("title") || !problem["title"].is_string()) {
      return ContractBroken(what + ": the problem has no title");
    }
    if (problem.value("status", 0) != response.status) return ContractBroken(what + ": the problem's status differs");
    if (problem.value("instance", std::string()) != request_id) {
      return ContractBroken(what + ": the problem's instance is not the id");
    }
    if (problem.contains("field") &&
        (!problem["field"].is_string() || !http::IsJsonPointer(problem["field"].get<std::string>()))) {
      return ContractBroken(what + ": the problem's field is not a JSON pointer");
    }
    // An empty Allow is a valid answer: the resource allows no method (TRACE
    // on an unknown path); a 405 with no Allow field at all is not.
    if (response.status == 405 && !http::FindHeader(response, "Allow")) {
      return ContractBroken(what + ": a 405 without Allow");
    }
    if (response.status == 401 && !http::FindHeader(response, "WWW-Authenticate")) {
      return ContractBroken(what + ": a 401 without WWW-Authenticate");
    }
  } else if (response.content_type == http::kJsonContentType) {
    if (json::parse(response.body, nullptr, false).is_discarded()) {
      return ContractBroken(what + ": the JSON body does not parse");
    }
  }

  if (const std::optional<HttpResponse> fixed = FixedAnswer(request)) {
    if (response.status != fixed->status || response.body != fixed->body) {
      return ContractBroken(what +
                            ": a valid request to a decode-only route was not answered with the decoded request (" +
                            response.body.substr(0, 200) + ")");
    }
  }
  if (response.status == 200 && request.path == "/metrics" && (request.method == "GET" || request.method == "HEAD")) {
    DRC_RETURN_IF_ERROR(CheckPrometheusText(response.body));
  }
  return Status();
}

// Whether `text` shows the token as sent, or once JSON-escaped: a
// problem's detail quotes a method, path or Content-Type in JSON, where a
// form feed before "uzz-token" reads "\fuzz-token" and the control
// character 0x0f reads "\u000fuzz-token"; both spell the token without
// showing it.
bool SpellsToken(std::string_view text) {
  return text.find(kFuzzToken) != std::string_view::npos ||
         http::DumpJson(json(std::string(text))).find(kFuzzToken) != std::string::npos;
}

}  // namespace

Status CheckHttpContract(std::string_view input) {
  Application application;
  // Once a request put the token elsewhere, later answers (/metrics) may echo it.
  bool token_elsewhere = false;
  for (int count = 0; count < kMaxRequests && !input.empty(); ++count) {
    const size_t separator = input.find(kSeparator);
    const HttpRequest request = ParseRequest(input.substr(0, separator));
    input = separator == std::string_view::npos ? std::string_view() : input.substr(separator + kSeparator.size());

    // The body may spell the token with JSON escapes that an echo undoes.
    const json body = json::parse(request.body, nullptr, /*allow_exceptions=*/false);
    token_elsewhere = token_elsewhere || SpellsToken(request.method) || SpellsToken(request.path) ||
                      SpellsToken(request.body) ||
                      (!body.is_discarded() && http::DumpJson(body).find(kFuzzToken) != std::string::npos);
    for (const auto& [name, value] : request.headers) {
      if (SpellsToken(name) || (name != "authorization" && SpellsToken(value))) token_elsewhere = true;
    }
    application.log.clear();
    const HttpResponse response = application.application->Handle(request);
    DRC_RETURN_IF_ERROR(CheckResponse(request, response, token_elsewhere));
    if (!token_elsewhere && application.log.find(kFuzzToken) != std::string::npos) {
      return ContractBroken("the log line shows the bearer token: " + application.log);
    }
  }
  return Status();
}

std::string HttpJsonInput(std::string_view method, std::string_view path, std::string_view body) {
  std::string input;
  input.append(method).append(" ").append(path).append("\n");
  input.append("authorization: Bearer ").append(kFuzzToken).append("\n");
  input.append("content-type: application/json\n\n");
  input.append(body);
  return input;
}

}  // namespace drc::fuzz
