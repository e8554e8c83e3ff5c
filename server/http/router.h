#pragma once

// Method + path-template routing ("/v1/controllers/{id}/step"). The Router
// only matches; HttpApplication decides what a miss means (404, or 405 with
// Allow) and runs the per-route auth and body checks before the handler.

#include <chrono>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "server/http/bearer_auth.h"
#include "server/http/http_types.h"
#include "common/status.h"

namespace drc::http {

/// What HttpApplication established about a request before its handler
/// runs. Valid only during the handler call (it refers to Handle's locals).
struct RequestContext {
  /// The authenticated caller (the anonymous principal on routes that do
  /// not require auth or when the daemon runs without tokens). Its
  /// owner_key is what objects are stored under.
  const Principal& principal;
  /// The parsed body for routes registered with `json_body`; null otherwise.
  const nlohmann::json* json_body;
  /// The route template that matched ("/v1/controllers/{id}").
  const std::string& route;
  /// This request's id (also in HttpRequest::request_id and the log line).
  const std::string& request_id;
  /// When Handle started on the request, for deadlines counted from arrival.
  std::chrono::steady_clock::time_point received_at;
};

/// A route's handler. It may throw (HttpApplication turns any exception into
/// a 500 problem), but should answer errors with problem responses.
using RouteHandler = std::function<HttpResponse(const HttpRequest&, const RequestContext&)>;

/// Per-route checks HttpApplication applies before calling the handler.
struct RouteOptions {
  /// A valid bearer token is needed (when the daemon has tokens): 401
  /// otherwise. False only for /healthz, /readyz and /metrics.
  bool requires_auth = true;
  /// The body must be application/json (415) and strict JSON (400); the
  /// parsed document is passed as RequestContext::json_body.
  bool json_body = false;
};

/// One registered route.
struct Route {
  /// Upper-case method ("POST").
  std::string method;
  /// The template as registered; also the route label of metrics and logs.
  std::string path_template;
  /// Called for matching requests that passed the checks of `options`.
  RouteHandler handler;
  /// The checks HttpApplication applies first.
  RouteOptions options;
};

/// The outcome of Router::Match.
struct RouteMatch {
  /// The matched route; null when the path is unknown or only the method
  /// differs. Points into the Router, valid while it is not modified.
  const Route* route = nullptr;
  /// The `{name}` values of the matched (or path-matched) template.
  std::map<std::string, std::string> path_params;
  /// When `route` is null but some template matches the path: its methods,
  /// sorted (for 405 and its Allow header). Empty for an unknown path.
  std::vector<std::string> allowed_methods;
};

/// The route table. Register every route before serving: Add is not
/// synchronized with Match, while concurrent Match calls are safe (const).
class Router {
 public:
  /// Registers `handler` for `method` on `path_template`: segments separated
  /// by "/", each a literal or `{name}` (one whole non-empty segment).
  /// Fails (kInvalidArgument) on a malformed template, a repeated parameter
  /// name, or a method + template pair that is already registered.
  Status Add(std::string method, std::string path_template, RouteHandler handler,
             RouteOptions options = {});

  /// Matches `method` and `path`. Literal segments beat parameters (so
  /// "/v1/x/list" wins over "/v1/x/{id}"), then registration order breaks
  /// ties. HEAD is served by GET routes. A trailing slash or an empty
  /// segment does not match a parameter.
  RouteMatch Match(std::string_view method, std::string_view path) const;

  /// Every registered route, in registration order.
  const std::vector<Route>& routes() const { return routes_; }

 private:
  struct CompiledRoute {
    std::vector<std::string> segments;  // literal text, or the name for a parameter
    std::vector<bool> is_parameter;
    int literal_count = 0;
  };
  static bool MatchSegments(const CompiledRoute& compiled, const std::vector<std::string_view>& parts,
                            std::map<std::string, std::string>* params);

  std::vector<Route> routes_;
  std::vector<CompiledRoute> compiled_;
};

}  // namespace drc::http
