#include "server/daemon/daemon_options.h"


#include <cerrno>
#include <cstdlib>
#include <limits>
#include <map>
#include <memory>

#include "common/command_line.h"
#include "server/store/store.h"

namespace drc::daemon {
namespace {

// One setting: its flag, its variable, what --help shows, and how its text
// (from the flag or the variable) is applied.
struct Setting {
  const char* flag;
  const char* variable;
  const char* value_name;  // as --help shows the value: "HOST:PORT"
  const char* help;        // what it is and its default
  // Applies `text` to `options`; kInvalidArgument with the problem (the
  // caller names the flag or variable) when `text` is not a value of it.
  std::function<Status(const std::string& text, DaemonOptions* options)> apply;
};

Status Problem(const std::string& message) { return Status(StatusCode::kInvalidArgument, message); }

bool ParseInteger(const std::string& text, long long low, long long high, long long* value) {
  if (text.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const long long parsed = std::strtoll(text.c_str(), &end, 10);
  if (errno != 0 || *end != '\0' || parsed < low || parsed > high) return false;
  *value = parsed;
  return true;
}

Status ApplyListen(const std::string& text, DaemonOptions* options) {
  const size_t colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0) return Problem("must be HOST:PORT, got '" + text + "'");
  std::string host = text.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  long long port = 0;
  if (!ParseInteger(text.substr(colon + 1), 0, 65535, &port)) return Problem("port must be 0..65535, got '" + text + "'");
  options->listen_host = host;
  options->listen_port = static_cast<int>(port);
  return Status();
}

// An integer setting in [low, high] stored through `store`.
Setting IntegerSetting(const char* flag, const char* variable, const char* value_name, const char* help, long long low,
                       long long high, std::function<void(long long, DaemonOptions*)> store) {
  return {flag, variable, value_name, help, [=](const std::string& text, DaemonOptions* options) -> Status {
            long long value = 0;
            if (!ParseInteger(text, low, high, &value)) {
              return Problem("must be an integer from " + std::to_string(low) + " to " + std::to_string(high) +
                             ", got '" + text + "'");
            }
            store(value, options);
            return Status();
          }};
}

const std::vector<Setting>& Settings() {
  static const std::vector<Setting> settings = {
      {"--listen", "DRCD_LISTEN", "HOST:PORT", "default 127.0.0.1:8080 (port 0: any free port, printed at start)",
       ApplyListen},
      {"--data-dir", "DRCD_DATA_DIR", "DIR", "default ./drcd-data (the SQLite store, WAL)",
       [](const std::string& text, DaemonOptions* options) -> Status {
         if (text.empty()) return Problem("must not be empty");
         options->data_dir = text;
         return Status();
       }},
      {"--store", "DRCD_STORE", "URL",
       "default: the SQLite store in --data-dir; postgresql://USER@HOST:PORT/DB: a PostgreSQL store that "
       "several drcd replicas share",
       [](const std::string& text, DaemonOptions* options) -> Status {
         if (!text.empty() && !store::IsPostgresLocation(text)) {
           return Problem("must be a postgresql:// (or postgres://) URL, or empty for the SQLite store in --data-dir");
         }
         options->store = text;
         return Status();
       }},
      {"--durability", "DRCD_DURABILITY", "power|process",
       "default power: an acknowledged step survives power loss (an fsync each); process: kill -9 only, faster",
       [](const std::string& text, DaemonOptions* options) -> Status {
         if (text != "power" && text != "process") return Problem("must be power or process, got '" + text + "'");
         options->durability = text == "power" ? store::Durability::kPower : store::Durability::kProcess;
         return Status();
       }},
      IntegerSetting("--workers", "DRCD_WORKERS", "1|2", "default 2 solver worker processes", 1, 2,
                     [](long long v, DaemonOptions* o) { o->workers = int(v); }),
      IntegerSetting("--queue", "DRCD_QUEUE", "N", "default 64 waiting jobs; beyond: 503 + Retry-After", 1, 100000,
                     [](long long v, DaemonOptions* o) { o->queue_capacity = int(v); }),
      {"--tokens", "DRCD_TOKENS", "FILE",
       "bearer tokens, one per line; without it drcd serves loopback only, without authentication",
       [](const std::string& text, DaemonOptions* options) -> Status {
         options->tokens_file = text;
         return Status();
       }},
      IntegerSetting("--deadline-ms", "DRCD_DEADLINE_MS", "MS",
                     "default 10000; a request may send its own Drc-Deadline-Ms", 1, 3600000,
                     [](long long v, DaemonOptions* o) { o->default_deadline = std::chrono::milliseconds(v); }),
      IntegerSetting("--max-deadline-ms", "DRCD_MAX_DEADLINE_MS", "MS", "default 60000: the largest Drc-Deadline-Ms",
                     1, 3600000,
                     [](long long v, DaemonOptions* o) { o->max_deadline = std::chrono::milliseconds(v); }),
      IntegerSetting("--worker-memory-mb", "DRCD_WORKER_MEMORY_MB", "MB",
                     "default 4096: each worker's address space (RLIMIT_AS); 0: no limit (sanitizer builds)", 0,
                     1ll << 20, [](long long v, DaemonOptions* o) { o->worker_memory_mb = v; }),
      IntegerSetting("--max-body-bytes", "DRCD_MAX_BODY_BYTES", "B", "default 8388608; larger bodies get 413", 1024,
                     1ll << 30, [](long long v, DaemonOptions* o) { o->max_body_bytes = v; }),
      IntegerSetting("--shutdown-grace-ms", "DRCD_SHUTDOWN_GRACE_MS", "MS",
                     "default 10000: SIGTERM waits this long for running work", 0, 600000,
                     [](long long v, DaemonOptions* o) { o->shutdown_grace = std::chrono::milliseconds(v); }),
      IntegerSetting("--http-threads", "DRCD_HTTP_THREADS", "N", "default 8 (they never solve)", 1, 256,
                     [](long long v, DaemonOptions* o) { o->http_threads = int(v); }),
      IntegerSetting("--max-connections", "DRCD_MAX_CONNECTIONS", "N", "default 256 HTTP connections at once", 1,
                     65536, [](long long v, DaemonOptions* o) { o->max_connections = int(v); }),
      IntegerSetting("--max-connections-per-client", "DRCD_MAX_CONNECTIONS_PER_CLIENT", "N",
                     "default 32 per client address; beyond: 503 (health and metrics answer)", 1, 65536,
                     [](long long v, DaemonOptions* o) { o->max_connections_per_client = int(v); }),
      {"--dds", "DRCD_DDS", "on|off", "default on: drc_state/drc_control and the tightening topics (api/drc.idl)",
       [](const std::string& text, DaemonOptions* options) -> Status {
         if (text != "on" && text != "off") return Problem("must be on or off, got '" + text + "'");
         options->dds_enabled = text == "on";
         return Status();
       }},
      IntegerSetting("--dds-domain", "DRCD_DDS_DOMAIN", "N", "default 0 (0..230)", 0, 230,
                     [](long long v, DaemonOptions* o) { o->dds_domain = int(v); }),
      {"--dds-config", "DRCD_DDS_CONFIG", "CONFIG",
       "Cyclone XML or file:// URIs; default: loopback only, no multicast, peer 127.0.0.1",
       [](const std::string& text, DaemonOptions* options) -> Status {
         options->dds_config = text;
         return Status();
       }},
      {"--dds-naming", "DRCD_DDS_NAMING", "dds|ros2",
       "default dds: api/drc.idl's names; ros2: ROS 2's (rt/drc_state, drc::msg::dds_::StateMeasurement_ ...)",
       [](const std::string& text, DaemonOptions* options) -> Status {
         StatusOr<api::dds::DdsNaming> naming = api::dds::ParseDdsNaming(text, "--dds-naming");
         if (!naming.ok()) return Problem("must be dds or ros2, got '" + text + "'");
         options->dds_naming = *naming;
         return Status();
       }},
      // Store quotas per token.
      IntegerSetting("--max-controllers", "DRCD_MAX_CONTROLLERS", "N",
                     "default 1000 per token; beyond: 429 (0: no limit)", 0, 1ll << 40,
                     [](long long v, DaemonOptions* o) { o->max_controllers = v; }),
      IntegerSetting("--max-experiment-runs", "DRCD_MAX_EXPERIMENT_RUNS", "N",
                     "default 100000 unfinished runs per token; beyond: 429 (0: no limit)", 0, 1ll << 40,
                     [](long long v, DaemonOptions* o) { o->max_experiment_runs = v; }),
      IntegerSetting("--max-event-streams", "DRCD_MAX_EVENT_STREAMS", "N",
                     "default 16 controller event streams open at once; beyond: 503", 1, 4096,
                     [](long long v, DaemonOptions* o) { o->max_event_streams = static_cast<int>(v); }),
  };
  return settings;
}

// drcd's command line: every setting's flag bound to its text in `texts`,
// and the mode flags to `options`.
std::unique_ptr<CLI::App> MakeDaemonCommandLine(std::map<std::string, std::string>* texts, DaemonOptions* options) {
  std::unique_ptr<CLI::App> app =
      MakeCommandLine("drcd", "drcd: distributionally robust tightening, solves and tube MPC over HTTP/JSON and DDS.");
  // drcd reports --help in its options (main decides what to print) rather
  // than as CLI11's early exit, so a parse with --help is still checked.
  app->set_help_flag();
  for (const Setting& setting : Settings()) {
    app->add_option(setting.flag, (*texts)[setting.flag],
                    std::string(setting.help) + " [" + setting.variable + "]")
        ->type_name(setting.value_name);
  }
  app->add_flag("--worker", options->worker_mode, "internal: run as a solver worker on fd 3");
  app->add_flag("--version", options->show_version, "print the version and exit");
  app->add_flag("-h,--help", options->show_help, "print this help and exit");
  app->footer("Each flag overrides its environment variable, shown in [brackets].");
  return app;
}

}  // namespace

Status DaemonOptions::Validate() const {
  if (listen_host.empty()) return Status::Invalid("--listen", "--listen: the host must not be empty");
  if (listen_port < 0 || listen_port > 65535) return Status::Invalid("--listen", "--listen: the port must be 0..65535");
  if (data_dir.empty()) return Status::Invalid("--data-dir", "--data-dir must not be empty");
  // Two processes are what the two cores of the machine drcd is sized for.
  if (workers < 1 || workers > 2) return Status::Invalid("--workers", "--workers must be 1 or 2 (at most two solver processes)");
  if (queue_capacity < 1) return Status::Invalid("--queue", "--queue must be at least 1");
  if (default_deadline.count() < 1) return Status::Invalid("--deadline-ms", "--deadline-ms must be at least 1");
  if (max_deadline < default_deadline) {
    return Status::Invalid("--max-deadline-ms", "--max-deadline-ms must be at least --deadline-ms");
  }
  if (worker_memory_mb != 0 && worker_memory_mb < 64) {
    return Status::Invalid("--worker-memory-mb", "--worker-memory-mb must be 0 (no limit) or at least 64");
  }
  if (max_body_bytes < 1024) return Status::Invalid("--max-body-bytes", "--max-body-bytes must be at least 1024");
  if (shutdown_grace.count() < 0) return Status::Invalid("--shutdown-grace-ms", "--shutdown-grace-ms must not be negative");
  if (http_threads < 1) return Status::Invalid("--http-threads", "--http-threads must be at least 1");
  if (dds_domain < 0 || dds_domain > 230) return Status::Invalid("--dds-domain", "--dds-domain must be 0..230");
  if (max_controllers < 0) return Status::Invalid("--max-controllers", "--max-controllers must not be negative");
  if (max_experiment_runs < 0) {
    return Status::Invalid("--max-experiment-runs", "--max-experiment-runs must not be negative");
  }
  return Status();
}

EnvironmentLookup ProcessEnvironment() {
  return [](const std::string& name) -> std::optional<std::string> {
    const char* value = std::getenv(name.c_str());
    if (value == nullptr) return std::nullopt;
    return std::string(value);
  };
}

StatusOr<DaemonOptions> ParseDaemonOptions(const std::vector<std::string>& arguments,
                                           const EnvironmentLookup& environment) {
  DaemonOptions options;
  std::map<std::string, std::string> texts;
  std::unique_ptr<CLI::App> app = MakeDaemonCommandLine(&texts, &options);
  StatusOr<CommandLineOutcome> parsed = ParseCommandLine(*app, arguments);
  if (!parsed.ok()) return parsed.status();
  // The environment over the defaults, then the flags over the environment.
  for (const Setting& setting : Settings()) {
    const std::optional<std::string> value = environment ? environment(setting.variable) : std::nullopt;
    if (!value.has_value()) continue;
    const Status applied = setting.apply(*value, &options);
    if (!applied.ok()) return Status::Invalid(setting.flag, std::string(setting.variable) + " " + applied.message());
  }
  for (const Setting& setting : Settings()) {
    if (app->count(setting.flag) == 0) continue;
    const Status applied = setting.apply(texts[setting.flag], &options);
    if (!applied.ok()) return Status::Invalid(setting.flag, std::string(setting.flag) + " " + applied.message());
  }
  DRC_RETURN_IF_ERROR(options.Validate());
  return options;
}

std::string DaemonUsage() {
  DaemonOptions options;
  std::map<std::string, std::string> texts;
  return MakeDaemonCommandLine(&texts, &options)->help();
}

}  // namespace drc::daemon
