#pragma once

// drcd's life: wires the store, the worker pool, the controllers, the
// experiments and the HTTP server together, serves until SIGTERM or SIGINT,
// and shuts down in order (stop accepting, finish or cancel running work
// within the grace period, close the store).

#include <functional>
#include <string>

#include "server/daemon/daemon_options.h"

namespace drc::daemon {

/// The OpenAPI document compiled into drcd (api/openapi.yaml), served at
/// GET /v1/openapi.yaml.
const std::string& EmbeddedOpenApiDocument();

/// Runs drcd with `options` until a SIGTERM or SIGINT arrives (they must be
/// blocked in every thread before the call; RunDaemon waits for them with
/// sigwait). Once the server listens it tells a service manager READY=1
/// (sd_notify; nothing without NOTIFY_SOCKET), and STOPPING=1 on the
/// signal. `log` receives the start and shutdown lines. Returns the process exit
/// code: 0 after a clean shutdown, 1 when something could not start (the
/// reason is logged).
int RunDaemon(const DaemonOptions& options, const std::function<void(const std::string&)>& log);

}  // namespace drc::daemon
