#pragma once

// drcd's settings: every one has a flag and an environment variable (the
// flag wins), and an embedded default that is safe on a fresh machine:
// loopback only, the store under ./drcd-data, two workers.

#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "api/dds/dds_entities.h"
#include "common/status.h"
#include "server/store/durability.h"

namespace drc::daemon {

/// What drcd runs with. Plain value; Ceres-style inline defaults.
struct DaemonOptions {
  std::string listen_host = "127.0.0.1";  ///< --listen HOST:PORT, DRCD_LISTEN
  int listen_port = 8080;                 ///< 0 picks a free port (printed at start)
  std::string data_dir = "./drcd-data";   ///< --data-dir, DRCD_DATA_DIR: the SQLite store
  /// --store URL, DRCD_STORE: empty for the SQLite store in data_dir; a
  /// "postgresql://..." URL for a PostgreSQL database, which any number of
  /// drcd replicas may share (store::OpenStore).
  std::string store;
  /// --durability power|process, DRCD_DURABILITY: what an acknowledged step
  /// survives (store::Durability): power loss (an fsync per step, the
  /// default) or kill -9 of any process only (no fsync).
  store::Durability durability = store::Durability::kPower;
  int workers = 2;                        ///< --workers 1|2, DRCD_WORKERS: solver processes
  int queue_capacity = 64;                ///< --queue, DRCD_QUEUE: jobs waiting, beyond running ones
  std::string tokens_file;                ///< --tokens FILE, DRCD_TOKENS; empty: no auth, loopback only
  /// --deadline-ms, DRCD_DEADLINE_MS: a request's deadline unless it sends
  /// its own Drc-Deadline-Ms header.
  std::chrono::milliseconds default_deadline{10000};
  /// --max-deadline-ms, DRCD_MAX_DEADLINE_MS: the largest Drc-Deadline-Ms a
  /// request may send (larger: 422); at least --deadline-ms.
  std::chrono::milliseconds max_deadline{60000};
  /// --worker-memory-mb, DRCD_WORKER_MEMORY_MB: each worker's address space
  /// (RLIMIT_AS) in MiB; a worker that exhausts it is answered as crashed.
  /// 0: no limit (sanitizer builds, which reserve terabytes of it).
  long long worker_memory_mb = 4096;
  /// --max-body-bytes, DRCD_MAX_BODY_BYTES: larger bodies get 413.
  long long max_body_bytes = 8ll << 20;
  /// --shutdown-grace-ms, DRCD_SHUTDOWN_GRACE_MS: how long SIGTERM waits for
  /// running work before cancelling it.
  std::chrono::milliseconds shutdown_grace{10000};
  int http_threads = 8;                   ///< --http-threads, DRCD_HTTP_THREADS
  /// --max-connections, DRCD_MAX_CONNECTIONS: HTTP connections served at once.
  int max_connections = 256;
  /// --max-connections-per-client, DRCD_MAX_CONNECTIONS_PER_CLIENT: the same
  /// per client IP address; over it only /healthz, /readyz, /metrics answer.
  int max_connections_per_client = 32;
  bool dds_enabled = true;                ///< --dds on|off, DRCD_DDS: the DDS endpoint
  int dds_domain = 0;                     ///< --dds-domain, DRCD_DDS_DOMAIN: 0..230
  /// --dds-config, DRCD_DDS_CONFIG: Cyclone XML or file:// URIs; empty pins
  /// DDS to loopback (no multicast, peer 127.0.0.1).
  std::string dds_config;
  /// --dds-naming dds|ros2, DRCD_DDS_NAMING: the topics' names and types:
  /// api/drc.idl's (drc_state, drc::StateMeasurement; the default) or ROS
  /// 2's (rt/drc_state, drc::msg::dds_::StateMeasurement_, for ROS 2 nodes
  /// with rmw_cyclonedds; api/dds/ros2/drc_ros2.idl).
  api::dds::DdsNaming dds_naming = api::dds::DdsNaming::kDds;
  // ---- Store quotas per token (0: no limit) ----
  /// --max-controllers, DRCD_MAX_CONTROLLERS: controllers a token may own;
  /// past it POST /v1/controllers is 429 quota-exceeded.
  long long max_controllers = 1000;
  /// --max-experiment-runs, DRCD_MAX_EXPERIMENT_RUNS: runs a token's live
  /// experiments may have unfinished; past it POST /v1/experiments is 429
  /// quota-exceeded at /runs (422 at /runs for one experiment larger).
  long long max_experiment_runs = 100000;
  /// --max-event-streams, DRCD_MAX_EVENT_STREAMS: GET
  /// /v1/controllers/{id}/events streams open at once (each holds an HTTP
  /// connection thread while it is open); past it 503 + Retry-After.
  int max_event_streams = 16;
  bool worker_mode = false;               ///< --worker: internal, run as a solver worker on fd 3
  bool show_version = false;              ///< --version
  bool show_help = false;                 ///< --help

  /// Ok when every value is in range; otherwise kInvalidArgument whose
  /// field is the flag ("--workers") and whose message says what is wrong.
  Status Validate() const;
};

/// Looks up an environment variable; nullopt when unset. Injected so that
/// tests need not touch the real environment.
using EnvironmentLookup = std::function<std::optional<std::string>(const std::string& name)>;

/// The process environment (getenv).
EnvironmentLookup ProcessEnvironment();

/// Parses `arguments` (without the program name) over the environment over
/// the defaults, then validates. Fails with kInvalidArgument whose field is
/// the flag ("--workers") and whose message says what was wrong.
StatusOr<DaemonOptions> ParseDaemonOptions(const std::vector<std::string>& arguments,
                                           const EnvironmentLookup& environment);

/// The --help text: every flag with its variable and default (the help of
/// the same command line ParseDaemonOptions reads).
std::string DaemonUsage();

}  // namespace drc::daemon
