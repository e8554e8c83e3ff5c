#include "clients/http/server_client.h"

#include <cstdlib>
#include <map>

#include <httplib.h>

#include "common/json_parse.h"

namespace drc::http_client {

Status StatusFromProblem(int http_status, const std::string& body) {
  StatusOr<nlohmann::json> problem = drc::ParseJson(body, body.size() + 1);
  if (!problem.ok() || !problem->is_object() || !problem->contains("type")) {
    return Status(StatusCode::kInternal, "drcd answered HTTP " + std::to_string(http_status) + " without a problem");
  }
  static const std::map<std::string, StatusCode> kCodes = {
      {"urn:drc:problem:invalid-argument", StatusCode::kInvalidArgument},
      {"urn:drc:problem:malformed-json", StatusCode::kInvalidArgument},
      {"urn:drc:problem:resource-limit", StatusCode::kResourceExhausted},
      {"urn:drc:problem:payload-too-large", StatusCode::kResourceExhausted},
      {"urn:drc:problem:not-found", StatusCode::kNotFound},
      {"urn:drc:problem:overloaded", StatusCode::kUnavailable},
      {"urn:drc:problem:unavailable", StatusCode::kUnavailable},
      {"urn:drc:problem:deadline-exceeded", StatusCode::kDeadlineExceeded},
  };
  const std::string type = (*problem)["type"].is_string() ? (*problem)["type"].get<std::string>() : "";
  auto code = kCodes.find(type);
  const std::string detail = problem->value("detail", "HTTP " + std::to_string(http_status));
  const std::string field = (*problem)["field"].is_string() ? (*problem)["field"].get<std::string>() : "";
  return Status(code == kCodes.end() ? StatusCode::kInternal : code->second, detail, field);
}

StatusOr<nlohmann::json> PostToServer(const std::string& base_url, const std::string& operation,
                                      const nlohmann::json& request, int timeout_s) {
  if (base_url.rfind("http://", 0) != 0 || base_url.find('/', 7) != std::string::npos || base_url.size() <= 7) {
    return Status::Invalid("--server", "must be http://HOST[:PORT], got '" + base_url + "'");
  }
  httplib::Client client(base_url);
  client.set_tcp_nodelay(true);  // else every request stalls on delayed ACKs
  client.set_connection_timeout(10);
  client.set_read_timeout(timeout_s);
  httplib::Headers headers;
  if (const char* token = std::getenv("DRC_TOKEN"); token != nullptr && *token != '\0') {
    headers.emplace("Authorization", std::string("Bearer ") + token);
  }
  httplib::Result result = client.Post(("/v1/" + operation).c_str(), headers, request.dump(), "application/json");
  if (!result) {
    return Status(StatusCode::kUnavailable,
                  "cannot reach drcd at " + base_url + ": " + httplib::to_string(result.error()));
  }
  if (result->status / 100 != 2) return StatusFromProblem(result->status, result->body);
  StatusOr<nlohmann::json> response = drc::ParseJson(result->body, result->body.size() + 1);
  if (!response.ok()) return Status(StatusCode::kInternal, "drcd answered malformed JSON: " + response.status().message());
  return response;
}

}  // namespace drc::http_client
