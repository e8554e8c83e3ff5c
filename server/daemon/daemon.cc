#include "server/daemon/daemon.h"

#include <atomic>
#include <csignal>
#include <string.h>  // strerrordesc_np (GNU)
#include <memory>

#include "api/json_codec.h"
#include "server/daemon/controller_events.h"
#include "server/daemon/controller_registry.h"
#include "server/daemon/dds_binding.h"
#include "server/dds/dds_adapter.h"
#include "server/daemon/drcd_routes.h"
#include "server/daemon/experiment_runner.h"
#include "server/daemon/job_runner.h"
#include "server/daemon/memory_releaser.h"
#include "server/daemon/service_notifier.h"
#include "server/http/bearer_auth.h"
#include "server/http/http_application.h"
#include "server/http/http_server.h"
#include "server/http/metrics.h"
#include "server/pool/worker_pool.h"
#include "server/store/store.h"
#include "server/web/web_assets.h"

namespace drc::daemon {
namespace {

constexpr const char* kVersion = "0.1.0";

// The DDS endpoint's counters on /metrics.
server_dds::DdsObserver DdsMetrics(http::MetricsRegistry& registry) {
  http::CounterFamily& received =
      registry.AddCounter("drcd_dds_messages_received_total", "DDS samples received, by topic.", {"topic"});
  http::CounterFamily& dropped = registry.AddCounter(
      "drcd_dds_dropped_total", "DDS samples dropped unsolved, by reason (stale, replaced, overload, invalid, unpublished, other_replica, store_unavailable).",
      {"reason"});
  http::HistogramFamily& answered = registry.AddHistogram(
      "drcd_dds_answer_duration_seconds", "From a DDS sample's arrival to its answer's publication, by answer topic.",
      {"topic"}, {0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1, 2, 5, 10});
  server_dds::DdsObserver observer;
  observer.received = [&received](const std::string& topic) { received.Increment({topic}); };
  observer.dropped = [&dropped](const std::string& reason) { dropped.Increment({reason}); };
  observer.answered = [&answered](const std::string& topic, double seconds) { answered.Observe({topic}, seconds); };
  return observer;
}

nlohmann::json DescribeDds(const DaemonOptions& options, server_dds::DdsAdapter* adapter) {
  if (adapter == nullptr) return {{"enabled", false}};
  const server_dds::DdsStatus status = adapter->Describe();
  return {{"enabled", true},
          {"domain", status.domain_id},
          {"participant", status.participant_alive ? "alive" : "down"},
          {"config", options.dds_config.empty() ? "loopback" : "custom"},
          {"control_subscribers", status.control_subscribers},
          {"state_publishers", status.state_publishers},
          {"waiting_measurements", status.waiting_measurements}};
}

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
  pool_options.worker_memory_bytes = static_cast<std::uint64_t>(options.worker_memory_mb) << 20;
  pool_options.log_event = [&log](const std::string& event) { log("drcd: pool: " + event); };
  StatusOr<std::unique_ptr<pool::WorkerPool>> pool = pool::WorkerPool::Start(pool_options);
  if (!pool.ok()) return fail("cannot start the solver workers", pool.status());

  store::StoreOptions store_options;
  store_options.durability = options.durability;
  StatusOr<std::unique_ptr<store::Store>> store =
      store::OpenStore(options.store.empty() ? options.data_dir : options.store, store_options);
  if (!store.ok()) return fail("cannot open the store", store.status());

  http::MetricsRegistry registry;
  http::HttpApplicationOptions application_options;
  application_options.max_body_bytes = static_cast<size_t>(options.max_body_bytes);
  application_options.version = kVersion;
  application_options.openapi_yaml = EmbeddedOpenApiDocument();
  // Bodies are parsed against what the request model can hold, counting as
  // they stream; what the arenas keep of large ones goes back every second.
  application_options.parse_json = [](std::string_view body) {
    drc::JsonLimits limits = api::kRequestJsonLimits;
    limits.max_bytes = body.size() + 1;  // the body limit (413) applied first
    return drc::ParseJson(body, limits);
  };
  constexpr std::size_t kKeepFreeHeapBytes = std::size_t{32} << 20;
  constexpr std::size_t kLargeBlockBytes = std::size_t{1} << 20;
  if (!BoundHeapRetention(kLargeBlockBytes)) log("drcd: glibc refused the heap trim threshold; freed memory may stay");
  MemoryReleaser memory_releaser(std::chrono::seconds(1), kKeepFreeHeapBytes);
  pool::WorkerPool& workers = **pool;
  // Set once the DDS endpoint runs (it is made after the services it calls).
  std::atomic<server_dds::DdsAdapter*> dds_endpoint{nullptr};
  application_options.readiness = [&workers, &options, &dds_endpoint]() -> StatusOr<nlohmann::json> {
    if (!workers.Healthy()) return Status(StatusCode::kUnavailable, "no solver worker is alive");
    server_dds::DdsAdapter* dds = dds_endpoint.load();
    nlohmann::json dds_state = DescribeDds(options, dds);
    if (options.dds_enabled && (dds == nullptr || dds_state["participant"] != "alive")) {
      return Status(StatusCode::kUnavailable, "the DDS participant is down");
    }
    const pool::PoolStats stats = workers.Stats();
    return nlohmann::json{{"status", "ready"},
                          {"workers", options.workers},
                          {"workers_alive", stats.workers_alive},
                          {"queue_depth", stats.queued_interactive + stats.queued_batch},
                          {"queue_capacity", options.queue_capacity},
                          {"dds", std::move(dds_state)}};
  };
  http::HttpApplication application(application_options, std::move(authenticator), registry);

  JobRunner runner(**pool, application.metrics());
  http::CounterFamily& quota_rejections = registry.AddCounter(
      "drcd_quota_rejections_total", "Requests refused for a per-token quota, by quota.", {"quota"});
  ControllerRegistry controllers(
      **store, runner, {options.max_controllers, [&quota_rejections] { quota_rejections.Increment({"controllers"}); }});
  if (Status loaded = controllers.Load(); !loaded.ok()) return fail("cannot read the controllers", loaded);
  ExperimentRunner experiments(**store, runner, {options.max_experiment_runs, [&quota_rejections] {
                                                   quota_rejections.Increment({"experiment_runs"});
                                                 }});

  http::DrcdMetrics& metrics = application.metrics();
  metrics.queue_depth.SetCallback({"interactive"}, [&runner] { return double(runner.Stats().queued_interactive); });
  metrics.queue_depth.SetCallback({"batch"}, [&runner] { return double(runner.Stats().queued_batch); });
  metrics.workers_alive.SetCallback({}, [&runner] { return double(runner.Stats().workers_alive); });
  metrics.controllers.SetCallback({}, [&controllers] { return double(controllers.count()); });
  store::Store& state_store = **store;
  metrics.store_state_writes_total.SetCallback({}, [&state_store] { return double(state_store.commit_counts().writes); });
  metrics.store_state_commits_total.SetCallback({},
                                                [&state_store] { return double(state_store.commit_counts().commits); });

  if (Status routes = RegisterDrcdRoutes(application, runner, controllers, experiments,
                                         DeadlinePolicy{options.default_deadline, options.max_deadline});
      !routes.ok()) {
    return fail("cannot register the routes", routes);
  }
  ControllerEventHubOptions event_options;
  event_options.max_streams = options.max_event_streams;
  ControllerEventHub events(event_options);
  controllers.SetEventHub(&events);
  metrics.event_streams.SetCallback({}, [&events] { return double(events.open_streams()); });
  if (Status routes = RegisterEventRoutes(application, controllers, events); !routes.ok()) {
    return fail("cannot register the event routes", routes);
  }
  if (Status routes = web::RegisterWebRoutes(application.router()); !routes.ok()) {
    return fail("cannot register the web view's routes", routes);
  }
  if (Status started = experiments.Start(); !started.ok()) return fail("cannot resume the experiments", started);

  // Declared after everything its threads call, so that it stops first.
  DaemonDdsService dds_service(controllers, runner);
  std::unique_ptr<server_dds::DdsAdapter> dds;
  if (options.dds_enabled) {
    server_dds::DdsAdapterOptions dds_options;
    dds_options.domain_id = static_cast<std::uint32_t>(options.dds_domain);
    dds_options.config = options.dds_config;
    dds_options.naming = options.dds_naming;
    dds_options.deadline = options.default_deadline;
    StatusOr<std::unique_ptr<server_dds::DdsAdapter>> started =
        server_dds::DdsAdapter::Start(dds_options, dds_service, DdsMetrics(registry));
    if (!started.ok()) return fail("cannot start the DDS endpoint (--dds off to run without it)", started.status());
    dds = std::move(*started);
    dds_endpoint = dds.get();
    // An HTTP reset restarts a controller: its plant may start its seq again.
    controllers.SetResetObserver([endpoint = dds.get()](const std::string& id) { endpoint->ForgetSeqHistory(id); });
    if (!options.dds_config.empty()) {
      log("drcd: DDS with --dds-config: any participant of the domain may step any controller whose id it "
          "knows; govern the domain with DDS Security when it is not loopback");
    }
    const api::dds::DrcTopicNames topics = api::dds::TopicNamesOf(options.dds_naming);
    log("drcd: DDS domain " + std::to_string(options.dds_domain) + " (" +
        (options.dds_config.empty() ? std::string("loopback only") : std::string("--dds-config")) + "): topics " +
        topics.state + ", " + topics.control + ", " + topics.tighten_request + ", " + topics.tighten_reply +
        " (--dds-naming " + api::dds::DdsNamingName(options.dds_naming) + ")");
  }

  http::HttpServerOptions server_options;
  server_options.threads = static_cast<size_t>(options.http_threads);
  server_options.max_connections = static_cast<size_t>(options.max_connections);
  server_options.max_connections_per_client = static_cast<size_t>(options.max_connections_per_client);
  http::HttpServer server(application, server_options);
  StatusOr<int> port = server.Start(options.listen_host, options.listen_port);
  if (!port.ok()) return fail("cannot serve HTTP", port.status());
  const std::string listening = "listening on " + options.listen_host + ":" + std::to_string(*port);
  const std::string where = options.store.empty() ? "data dir " + options.data_dir
                                                  : "store " + (*store)->location();
  log("drcd " + std::string(kVersion) + ": " + listening + ", " + where + " (durability " +
      (options.durability == store::Durability::kPower ? "power" : "process") + "), " +
      std::to_string(options.workers) + " workers");
  // Only now is drcd started for systemd (Type=notify): the port answers.
  NotifyServiceManagerOrLog(ReadyNotification(listening + ", " + std::to_string(options.workers) + " workers"), log);

  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  int received = 0;
  // sigwait fails only for an invalid set (EINVAL), which this one is not;
  // should it fail anyway, drcd shuts down as on SIGTERM rather than serve
  // on with no way to stop it.
  if (const int error = sigwait(&signals, &received); error != 0) {
    // strerrordesc_np: a constant table entry, unlike strerror's shared buffer
    // (the HTTP threads run).
    const char* text = strerrordesc_np(error);
    log("drcd: sigwait failed (" + std::string(text != nullptr ? text : "unknown error") + "): shutting down");
    received = SIGTERM;
  }
  const std::string stopping = std::string(received == SIGTERM ? "SIGTERM" : "SIGINT") + ": shutting down";
  log("drcd: " + stopping);
  NotifyServiceManagerOrLog(StoppingNotification(stopping), log);
  server.Stop();
  if (dds) dds->Stop();
  experiments.Stop();
  (*pool)->Shutdown(options.shutdown_grace);
  log("drcd: stopped");
  return 0;
}

}  // namespace drc::daemon
