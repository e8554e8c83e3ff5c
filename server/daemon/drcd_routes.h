#pragma once

// drcd's routes on the HTTP application: each handler is one call into a
// plain class (ControllerRegistry, ExperimentRunner, the stateless
// operations through JobRunner), so the logic is tested without a socket.

#include <chrono>

#include "server/daemon/controller_registry.h"
#include "server/daemon/experiment_runner.h"
#include "server/daemon/job_runner.h"
#include "server/http/http_application.h"

namespace drc::daemon {

/// The request's deadline: now (arrival) + its `Drc-Deadline-Ms` header, or
/// + `default_deadline` without one. Fails with kInvalidArgument at
/// "/headers/drc-deadline-ms" unless the header is an integer 1..3600000.
StatusOr<std::chrono::steady_clock::time_point> RequestDeadline(const http::HttpRequest& request,
                                                               const http::RequestContext& context,
                                                               std::chrono::milliseconds default_deadline);

/// Registers /v1/tighten, /v1/solve, /v1/scenario-count, /v1/mmd, /v1/radius,
/// the /v1/controllers and /v1/experiments routes on `application`. The
/// objects must outlive the application.
Status RegisterDrcdRoutes(http::HttpApplication& application, JobRunner& runner, ControllerRegistry& controllers,
                          ExperimentRunner& experiments, std::chrono::milliseconds default_deadline);

}  // namespace drc::daemon
