#include "clients/http/server_client.h"

#include <cstdlib>
#include <map>
#include <memory>

#include <httplib.h>

#include "common/json_parse.h"

namespace drc::http_client {

Status StatusFromProblem(int http_status, const std::string& body) {
  if (http_status == 401) {
    // drcd's own detail ("a valid bearer token is required") does not say
    // where a client's token comes from; this message does.
    return Status(StatusCode::kUnauthenticated, "set DRC_TOKEN to a token of the daemon's --tokens file");
  }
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

namespace {

// A client of the drcd at `base_url` (checked: http://HOST[:PORT]) and the
// headers every request sends: the bearer token of DRC_TOKEN, if set.
Status Connect(const std::string& base_url, int timeout_s, std::unique_ptr<httplib::Client>* client,
               httplib::Headers* headers) {
  if (base_url.rfind("http://", 0) != 0 || base_url.find('/', 7) != std::string::npos || base_url.size() <= 7) {
    return Status::Invalid("--server", "must be http://HOST[:PORT], got '" + base_url + "'");
  }
  *client = std::make_unique<httplib::Client>(base_url);
  (*client)->set_tcp_nodelay(true);  // else every request stalls on delayed ACKs
  (*client)->set_connection_timeout(10);
  (*client)->set_read_timeout(timeout_s);
  if (const char* token = std::getenv("DRC_TOKEN"); token != nullptr && *token != '\0') {
    headers->emplace("Authorization", std::string("Bearer ") + token);
  }
  return Status();
}

Status Unreachable(const std::string& base_url, const httplib::Result& result) {
  return Status(StatusCode::kUnavailable, "cannot reach drcd at " + base_url + ": " + httplib::to_string(result.error()));
}

}  // namespace

StatusOr<nlohmann::json> PostToServer(const std::string& base_url, const std::string& operation,
                                      const nlohmann::json& request, int timeout_s) {
  std::unique_ptr<httplib::Client> client;
  httplib::Headers headers;
  DRC_RETURN_IF_ERROR(Connect(base_url, timeout_s, &client, &headers));
  httplib::Result result = client->Post(("/v1/" + operation).c_str(), headers, request.dump(), "application/json");
  if (!result) return Unreachable(base_url, result);
  if (result->status / 100 != 2) return StatusFromProblem(result->status, result->body);
  StatusOr<nlohmann::json> response = drc::ParseJson(result->body, result->body.size() + 1);
  if (!response.ok()) return Status(StatusCode::kInternal, "drcd answered malformed JSON: " + response.status().message());
  return response;
}

Status DeleteOnServer(const std::string& base_url, const std::string& resource, int timeout_s) {
  std::unique_ptr<httplib::Client> client;
  httplib::Headers headers;
  DRC_RETURN_IF_ERROR(Connect(base_url, timeout_s, &client, &headers));
  httplib::Result result = client->Delete(("/v1/" + resource).c_str(), headers);
  if (!result) return Unreachable(base_url, result);
  if (result->status / 100 != 2) return StatusFromProblem(result->status, result->body);
  return Status();
}

}  // namespace drc::http_client
