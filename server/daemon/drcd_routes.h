#pragma once

// drcd's routes on the HTTP application: each handler is one call into a
// plain class (ControllerRegistry, ExperimentRunner, the stateless
// operations through JobRunner), so the logic is tested without a socket.

#include <chrono>
#include <string>

#include <nlohmann/json.hpp>

#include "server/daemon/controller_registry.h"
#include "server/daemon/experiment_runner.h"
#include "server/daemon/job_runner.h"
#include "server/http/http_application.h"

namespace drc::daemon {

/// The deadlines a request may have: `default_deadline` without a
/// `Drc-Deadline-Ms` header, at most `max_deadline` with one.
struct DeadlinePolicy {
  std::chrono::milliseconds default_deadline{10000};  ///< --deadline-ms
  std::chrono::milliseconds max_deadline{60000};      ///< --max-deadline-ms
};

/// The request's deadline: now (arrival) + its `Drc-Deadline-Ms` header, or
/// + `policy.default_deadline` without one. Fails with kInvalidArgument at
/// "/headers/drc-deadline-ms" unless the header is an integer from 1 to
/// `policy.max_deadline` (milliseconds).
StatusOr<std::chrono::steady_clock::time_point> RequestDeadline(const http::HttpRequest& request,
                                                               const http::RequestContext& context,
                                                               const DeadlinePolicy& policy);

/// Decodes `body` of the JSON route `route` (its template, e.g.
/// "/v1/controllers/{id}/step") with the request model's decoder. The
/// decoder's failure (kInvalidArgument or kResourceExhausted naming the
/// field), or kInternal for a route without a decoder (a daemon bug).
Status ValidateRequestBody(const std::string& route, const nlohmann::json& body);

/// Registers /v1/tighten, /v1/solve, /v1/scenario-count, /v1/mmd, /v1/radius,
/// the /v1/controllers and /v1/experiments routes on `application`. Every
/// JSON body is decoded (ValidateRequestBody) before anything runs. The
/// objects must outlive the application.
Status RegisterDrcdRoutes(http::HttpApplication& application, JobRunner& runner, ControllerRegistry& controllers,
                          ExperimentRunner& experiments, const DeadlinePolicy& policy);

/// Registers GET /v1/controllers/{id}/events: the controller's server-sent
/// events from `hub` (see controller_events.h), after the owner check of
/// GET /v1/controllers/{id}; 503 + Retry-After when the hub has its most
/// streams open. Both objects must outlive the application.
Status RegisterEventRoutes(http::HttpApplication& application, ControllerRegistry& controllers,
                           ControllerEventHub& hub);

}  // namespace drc::daemon
