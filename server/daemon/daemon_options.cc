#include "server/daemon/daemon_options.h"

#include <cerrno>
#include <cstdlib>
#include <limits>

namespace drc::daemon {
namespace {

struct Setting {
  const char* flag;
  const char* variable;
  // Applies `text` to `options`; an error message, empty on success.
  std::function<std::string(const std::string& text, DaemonOptions* options)> apply;
};

bool ParseInteger(const std::string& text, long long low, long long high, long long* value) {
  if (text.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const long long parsed = std::strtoll(text.c_str(), &end, 10);
  if (errno != 0 || *end != '\0' || parsed < low || parsed > high) return false;
  *value = parsed;
  return true;
}

std::string ApplyListen(const std::string& text, DaemonOptions* options) {
  const size_t colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0) return "must be HOST:PORT, got '" + text + "'";
  std::string host = text.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  long long port = 0;
  if (!ParseInteger(text.substr(colon + 1), 0, 65535, &port)) return "port must be 0..65535, got '" + text + "'";
  options->listen_host = host;
  options->listen_port = static_cast<int>(port);
  return "";
}

// An integer setting in [low, high] stored through `store`.
Setting IntegerSetting(const char* flag, const char* variable, long long low, long long high,
                       std::function<void(long long, DaemonOptions*)> store) {
  return {flag, variable, [=](const std::string& text, DaemonOptions* options) -> std::string {
            long long value = 0;
            if (!ParseInteger(text, low, high, &value)) {
              return "must be an integer from " + std::to_string(low) + " to " + std::to_string(high) + ", got '" +
                     text + "'";
            }
            store(value, options);
            return "";
          }};
}

const std::vector<Setting>& Settings() {
  static const std::vector<Setting> settings = {
      {"--listen", "DRCD_LISTEN", ApplyListen},
      {"--data-dir", "DRCD_DATA_DIR",
       [](const std::string& text, DaemonOptions* options) -> std::string {
         if (text.empty()) return "must not be empty";
         options->data_dir = text;
         return "";
       }},
      IntegerSetting("--workers", "DRCD_WORKERS", 1, 2, [](long long v, DaemonOptions* o) { o->workers = int(v); }),
      IntegerSetting("--queue", "DRCD_QUEUE", 1, 100000,
                     [](long long v, DaemonOptions* o) { o->queue_capacity = int(v); }),
      {"--tokens", "DRCD_TOKENS",
       [](const std::string& text, DaemonOptions* options) -> std::string {
         options->tokens_file = text;
         return "";
       }},
      IntegerSetting("--deadline-ms", "DRCD_DEADLINE_MS", 1, 3600000,
                     [](long long v, DaemonOptions* o) { o->default_deadline = std::chrono::milliseconds(v); }),
      IntegerSetting("--max-deadline-ms", "DRCD_MAX_DEADLINE_MS", 1, 3600000,
                     [](long long v, DaemonOptions* o) { o->max_deadline = std::chrono::milliseconds(v); }),
      IntegerSetting("--worker-memory-mb", "DRCD_WORKER_MEMORY_MB", 0, 1ll << 20,
                     [](long long v, DaemonOptions* o) { o->worker_memory_mb = v; }),
      IntegerSetting("--max-body-bytes", "DRCD_MAX_BODY_BYTES", 1024, 1ll << 30,
                     [](long long v, DaemonOptions* o) { o->max_body_bytes = v; }),
      IntegerSetting("--shutdown-grace-ms", "DRCD_SHUTDOWN_GRACE_MS", 0, 600000,
                     [](long long v, DaemonOptions* o) { o->shutdown_grace = std::chrono::milliseconds(v); }),
      IntegerSetting("--http-threads", "DRCD_HTTP_THREADS", 1, 256,
                     [](long long v, DaemonOptions* o) { o->http_threads = int(v); }),
      IntegerSetting("--max-connections", "DRCD_MAX_CONNECTIONS", 1, 65536,
                     [](long long v, DaemonOptions* o) { o->max_connections = int(v); }),
      IntegerSetting("--max-connections-per-client", "DRCD_MAX_CONNECTIONS_PER_CLIENT", 1, 65536,
                     [](long long v, DaemonOptions* o) { o->max_connections_per_client = int(v); }),
      {"--dds", "DRCD_DDS",
       [](const std::string& text, DaemonOptions* options) -> std::string {
         if (text != "on" && text != "off") return "must be on or off, got '" + text + "'";
         options->dds_enabled = text == "on";
         return "";
       }},
      IntegerSetting("--dds-domain", "DRCD_DDS_DOMAIN", 0, 230,
                     [](long long v, DaemonOptions* o) { o->dds_domain = int(v); }),
      {"--dds-config", "DRCD_DDS_CONFIG",
       [](const std::string& text, DaemonOptions* options) -> std::string {
         options->dds_config = text;
         return "";
       }},
      // Store quotas per token.
      IntegerSetting("--max-controllers", "DRCD_MAX_CONTROLLERS", 0, 1ll << 40,
                     [](long long v, DaemonOptions* o) { o->max_controllers = v; }),
      IntegerSetting("--max-experiment-runs", "DRCD_MAX_EXPERIMENT_RUNS", 0, 1ll << 40,
                     [](long long v, DaemonOptions* o) { o->max_experiment_runs = v; }),
  };
  return settings;
}

}  // namespace

bool DaemonOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& reason) {
    if (why != nullptr) *why = reason;
    return false;
  };
  if (listen_host.empty()) return fail("--listen: the host must not be empty");
  if (listen_port < 0 || listen_port > 65535) return fail("--listen: the port must be 0..65535");
  if (data_dir.empty()) return fail("--data-dir must not be empty");
  if (workers < 1 || workers > 2) return fail("--workers must be 1 or 2 (SPEC: at most two solver processes)");
  if (queue_capacity < 1) return fail("--queue must be at least 1");
  if (default_deadline.count() < 1) return fail("--deadline-ms must be at least 1");
  if (max_deadline < default_deadline) return fail("--max-deadline-ms must be at least --deadline-ms");
  if (worker_memory_mb != 0 && worker_memory_mb < 64) return fail("--worker-memory-mb must be 0 (no limit) or at least 64");
  if (max_body_bytes < 1024) return fail("--max-body-bytes must be at least 1024");
  if (shutdown_grace.count() < 0) return fail("--shutdown-grace-ms must not be negative");
  if (http_threads < 1) return fail("--http-threads must be at least 1");
  if (dds_domain < 0 || dds_domain > 230) return fail("--dds-domain must be 0..230");
  if (max_controllers < 0) return fail("--max-controllers must not be negative");
  if (max_experiment_runs < 0) return fail("--max-experiment-runs must not be negative");
  return true;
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
  for (const Setting& setting : Settings()) {
    const std::optional<std::string> value = environment ? environment(setting.variable) : std::nullopt;
    if (!value.has_value()) continue;
    const std::string problem = setting.apply(*value, &options);
    if (!problem.empty()) return Status::Invalid(setting.flag, std::string(setting.variable) + " " + problem);
  }
  for (size_t i = 0; i < arguments.size(); ++i) {
    std::string flag = arguments[i];
    if (flag == "--version") {
      options.show_version = true;
      continue;
    }
    if (flag == "--help" || flag == "-h") {
      options.show_help = true;
      continue;
    }
    if (flag == "--worker") {
      options.worker_mode = true;
      continue;
    }
    std::string value;
    bool has_value = false;
    if (const size_t equals = flag.find('='); flag.rfind("--", 0) == 0 && equals != std::string::npos) {
      value = flag.substr(equals + 1);
      flag = flag.substr(0, equals);
      has_value = true;
    }
    const Setting* match = nullptr;
    for (const Setting& setting : Settings()) {
      if (flag == setting.flag) match = &setting;
    }
    if (match == nullptr) return Status::Invalid(flag, "unknown option " + flag + " (see --help)");
    if (!has_value) {
      if (i + 1 >= arguments.size()) return Status::Invalid(flag, flag + " needs a value");
      value = arguments[++i];
    }
    const std::string problem = match->apply(value, &options);
    if (!problem.empty()) return Status::Invalid(flag, flag + " " + problem);
  }
  std::string why;
  if (!options.IsValid(&why)) return Status::Invalid(why.substr(0, why.find_first_of(" :")), why);
  return options;
}

std::string DaemonUsage() {
  return "usage: drcd [--listen HOST:PORT] [--data-dir DIR] [--workers 1|2] [--queue N] [--tokens FILE]\n"
         "            [--deadline-ms MS] [--max-body-bytes B] [--shutdown-grace-ms MS] [--http-threads N]\n"
         "            [--max-connections N] [--max-connections-per-client N]\n"
         "            [--max-deadline-ms MS] [--worker-memory-mb MB]\n"
         "            [--dds on|off] [--dds-domain N] [--dds-config XML|file://PATH]\n"
         "            [--max-controllers N] [--max-experiment-runs N] [--version] [--help]\n"
         "  --listen HOST:PORT      DRCD_LISTEN            default 127.0.0.1:8080 (port 0: any free port)\n"
         "  --data-dir DIR          DRCD_DATA_DIR          default ./drcd-data (SQLite store, WAL)\n"
         "  --workers 1|2           DRCD_WORKERS           default 2 solver worker processes\n"
         "  --queue N               DRCD_QUEUE             default 64 waiting jobs; beyond: 503 + Retry-After\n"
         "  --tokens FILE           DRCD_TOKENS            bearer tokens, one per line; without it drcd\n"
         "                                                 serves loopback only, without authentication\n"
         "  --deadline-ms MS        DRCD_DEADLINE_MS       default 10000; a request may send Drc-Deadline-Ms\n"
         "  --max-deadline-ms MS    DRCD_MAX_DEADLINE_MS   default 60000: the largest Drc-Deadline-Ms\n"
         "  --worker-memory-mb MB   DRCD_WORKER_MEMORY_MB  default 4096: each worker's address space\n"
         "                                                 (RLIMIT_AS); 0: no limit (sanitizer builds)\n"
         "  --max-body-bytes B      DRCD_MAX_BODY_BYTES    default 8388608; larger bodies get 413\n"
         "  --shutdown-grace-ms MS  DRCD_SHUTDOWN_GRACE_MS default 10000: SIGTERM waits this long for work\n"
         "  --http-threads N        DRCD_HTTP_THREADS      default 8 (they never solve)\n"
         "  --max-connections N     DRCD_MAX_CONNECTIONS   default 256 HTTP connections at once\n"
         "  --max-connections-per-client N  DRCD_MAX_CONNECTIONS_PER_CLIENT  default 32 per client\n"
         "                                                 address; beyond: 503 (health and metrics answer)\n"
         "  --dds on|off            DRCD_DDS               default on: drc_state/drc_control and the\n"
         "                                                 tightening topics (api/drc.idl)\n"
         "  --dds-domain N          DRCD_DDS_DOMAIN        default 0 (0..230)\n"
         "  --dds-config CONFIG     DRCD_DDS_CONFIG        Cyclone XML or file:// URIs; default: loopback\n"
         "                                                 only, no multicast, peer 127.0.0.1\n"
         "  --max-controllers N     DRCD_MAX_CONTROLLERS   default 1000 per token; beyond: 429 (0: no limit)\n"
         "  --max-experiment-runs N DRCD_MAX_EXPERIMENT_RUNS default 100000 unfinished runs per token;\n"
         "                                                 beyond: 429 (0: no limit)\n"
         "Flags override the environment.\n";
}

}  // namespace drc::daemon
