#include "server/daemon/daemon.h"

#include <csignal>
#include <memory>

#include "api/json_codec.h"
#include "server/daemon/controller_registry.h"
#include "server/daemon/drcd_routes.h"
#include "server/daemon/experiment_runner.h"
#include "server/daemon/job_runner.h"
#include "server/http/bearer_auth.h"
#include "server/http/http_application.h"
#include "server/http/http_server.h"
#include "server/http/metrics.h"
#include "server/pool/worker_pool.h"
#include "server/store/store.h"

namespace drc::daemon {
namespace {

constexpr const char* kVersion = "0.1.0";

}  // namespace

int RunDaemon(const DaemonOptions& options, const std::function<void(const std::string&)>& log) {
  auto fail = [&log](const std::string& what, const Status& status) {
    log("drcd: " + what + ": " + status.ToString());
    return 1;
  };
  http::BearerAuthenticator authenticator;
  if (!options.tokens_file.empty()) {
    StatusOr<http::BearerAuthenticator> loaded = http::BearerAuthenticator::FromTokensFile(options.tokens_file);
    if (!loaded.ok()) return fail("cannot read the tokens", loaded.status());
    authenticator = std::move(*loaded);
  }
  const Status listen_allowed = http::CheckListenAddressAllowed(options.listen_host, authenticator.have_tokens());
  if (!listen_allowed.ok()) return fail("refusing to listen on " + options.listen_host, listen_allowed);
  if (!authenticator.have_tokens()) {
    log("drcd: no --tokens file: serving " + options.listen_host + " (loopback only) without authentication");
  }

  pool::WorkerPoolOptions pool_options;
  pool_options.workers = options.workers;
  pool_options.queue_capacity = options.queue_capacity;
  pool_options.worker_argv = {"/proc/self/exe", "--worker"};
  pool_options.log_event = [&log](const std::string& event) { log("drcd: pool: " + event); };
  StatusOr<std::unique_ptr<pool::WorkerPool>> pool = pool::WorkerPool::Start(pool_options);
  if (!pool.ok()) return fail("cannot start the solver workers", pool.status());

  StatusOr<std::unique_ptr<store::Store>> store = store::Store::Open(options.data_dir);
  if (!store.ok()) return fail("cannot open the store", store.status());

  http::MetricsRegistry registry;
  http::HttpApplicationOptions application_options;
  application_options.max_body_bytes = static_cast<size_t>(options.max_body_bytes);
  application_options.version = kVersion;
  application_options.openapi_yaml = EmbeddedOpenApiDocument();
  pool::WorkerPool& workers = **pool;
  application_options.readiness = [&workers, &options]() -> StatusOr<nlohmann::json> {
    if (!workers.Healthy()) return Status(StatusCode::kUnavailable, "no solver worker is alive");
    const pool::PoolStats stats = workers.Stats();
    return nlohmann::json{{"status", "ready"},
                          {"workers", options.workers},
                          {"workers_alive", stats.workers_alive},
                          {"queue_depth", stats.queued_interactive + stats.queued_batch},
                          {"queue_capacity", options.queue_capacity}};
  };
  http::HttpApplication application(application_options, std::move(authenticator), registry);

  JobRunner runner(**pool, application.metrics());
  ControllerRegistry controllers(**store, runner);
  if (Status loaded = controllers.Load(); !loaded.ok()) return fail("cannot read the controllers", loaded);
  ExperimentRunner experiments(**store, runner);

  http::DrcdMetrics& metrics = application.metrics();
  metrics.queue_depth.SetCallback({"interactive"}, [&runner] { return double(runner.Stats().queued_interactive); });
  metrics.queue_depth.SetCallback({"batch"}, [&runner] { return double(runner.Stats().queued_batch); });
  metrics.workers_alive.SetCallback({}, [&runner] { return double(runner.Stats().workers_alive); });
  metrics.controllers.SetCallback({}, [&controllers] { return double(controllers.count()); });

  if (Status routes = RegisterDrcdRoutes(application, runner, controllers, experiments, options.default_deadline);
      !routes.ok()) {
    return fail("cannot register the routes", routes);
  }
  if (Status started = experiments.Start(); !started.ok()) return fail("cannot resume the experiments", started);

  http::HttpServerOptions server_options;
  server_options.threads = static_cast<size_t>(options.http_threads);
  http::HttpServer server(application, server_options);
  StatusOr<int> port = server.Start(options.listen_host, options.listen_port);
  if (!port.ok()) return fail("cannot listen on " + options.listen_host, port.status());
  log("drcd " + std::string(kVersion) + ": listening on " + options.listen_host + ":" + std::to_string(*port) +
      ", data dir " + options.data_dir + ", " + std::to_string(options.workers) + " workers");

  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  int received = 0;
  sigwait(&signals, &received);
  log(std::string("drcd: ") + (received == SIGTERM ? "SIGTERM" : "SIGINT") + ": shutting down");
  server.Stop();
  experiments.Stop();
  (*pool)->Shutdown(options.shutdown_grace);
  log("drcd: stopped");
  return 0;
}

}  // namespace drc::daemon
