#pragma once

// Transport-neutral request and response values of drcd's HTTP adapter. The
// socket binding (http_server.cc) converts cpp-httplib's types to these, so
// everything above it (routing, auth, limits, problems, handlers) is plain
// code that tests drive without a socket.

#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/status.h"

namespace drc::http {

/// One HTTP request as the application sees it. A plain value: cheap enough
/// to copy, owned by whoever holds it, no synchronization inside.
struct HttpRequest {
  /// Upper-case method as sent ("GET", "POST", ...).
  std::string method;
  /// The decoded path without the query string ("/v1/controllers/c-1/step").
  std::string path;
  /// Values of the route template's `{name}` segments; filled by the Router.
  std::map<std::string, std::string> path_params;
  /// Header fields with lower-case names (HTTP names are case-insensitive;
  /// one spelling makes lookups exact). Repeated fields stay repeated.
  std::multimap<std::string, std::string> headers;
  /// The raw body bytes (at most the application's body limit).
  std::string body;
  /// This request's id; assigned by HttpApplication::Handle (a sane client
  /// X-Request-Id is kept), empty before.
  std::string request_id;
  /// Peer address for the log ("127.0.0.1:53122"); empty when unknown.
  std::string remote_address;
};

/// A response body produced while it is sent (server-sent events): the
/// transport pulls pieces from a connection thread until the stream ends,
/// the peer goes away or the server stops. Whoever produces the pieces
/// never waits for the peer: a slow reader only blocks the connection
/// thread that writes to it.
class ResponseStream {
 public:
  virtual ~ResponseStream() = default;
  /// Waits at most `wait` for the next bytes to send. Returns them (empty:
  /// nothing yet, ask again), or nullopt when the stream has ended. Called
  /// from one connection thread at a time; must not throw.
  virtual std::optional<std::string> Next(std::chrono::milliseconds wait) = 0;
  /// The transport is done with the stream (ended, peer gone or server
  /// stopping); called once, after the last Next. Must not throw.
  virtual void Close() = 0;
};

/// One HTTP response. `headers` holds extra fields (Allow, Retry-After,
/// WWW-Authenticate, Location, ...); Content-Type travels in `content_type`
/// and Content-Length is the transport's business.
struct HttpResponse {
  /// The status code (100..599).
  int status = 200;
  /// The Content-Type value; empty for a response without a body (204).
  std::string content_type;
  /// The body bytes.
  std::string body;
  /// When set, the body is this stream instead of `body` (sent chunked,
  /// with `content_type`); shared because the response value is copied.
  std::shared_ptr<ResponseStream> stream;
  /// Extra header fields in the order they are sent.
  std::vector<std::pair<std::string, std::string>> headers;
};

/// Media type of JSON request and response bodies.
inline constexpr std::string_view kJsonContentType = "application/json";

/// Returns the first value of header `lower_case_name` in `request`, or
/// nullopt when absent. The name must already be lower case.
std::optional<std::string_view> FindHeader(const HttpRequest& request,
                                           std::string_view lower_case_name);

/// Returns the first value of extra header `name` (compared
/// case-insensitively) in `response`, or nullopt when absent.
std::optional<std::string_view> FindHeader(const HttpResponse& response, std::string_view name);

/// Serializes JSON for the wire. Invalid UTF-8 in strings (which a Status
/// message echoing user input might carry) is replaced with U+FFFD instead
/// of throwing, and non-finite numbers become null, so this never throws
/// for any json value.
std::string DumpJson(const nlohmann::json& value);

/// A response with `body` serialized as application/json.
HttpResponse JsonResponse(int status, const nlohmann::json& body);

/// A 204 No Content response (no body, no Content-Type).
HttpResponse NoContentResponse();

/// The usual handler tail: the value as a `success_status` JSON response, or
/// the failure as a problem+json response (ProblemFromStatus with its
/// defaults: kResourceExhausted is read as a content limit, 422). Handlers
/// that may see a full queue should map that Status with OverloadedProblem.
HttpResponse JsonOrProblem(const StatusOr<nlohmann::json>& result, int success_status = 200);

}  // namespace drc::http
