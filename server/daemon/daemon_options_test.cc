#include "server/daemon/daemon_options.h"

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <map>

#include <gtest/gtest.h>

namespace drc::daemon {
namespace {

EnvironmentLookup Environment(std::map<std::string, std::string> values) {
  return [values](const std::string& name) -> std::optional<std::string> {
    auto found = values.find(name);
    if (found == values.end()) return std::nullopt;
    return found->second;
  };
}

TEST(DaemonOptions, DefaultsAreLoopbackAndTwoWorkers) {
  StatusOr<DaemonOptions> options = ParseDaemonOptions({}, Environment({}));
  ASSERT_TRUE(options.ok()) << options.status().ToString();
  EXPECT_EQ(options->listen_host, "127.0.0.1");
  EXPECT_EQ(options->listen_port, 8080);
  EXPECT_EQ(options->data_dir, "./drcd-data");
  EXPECT_EQ(options->workers, 2);
  EXPECT_EQ(options->queue_capacity, 64);
  EXPECT_EQ(options->tokens_file, "");
  EXPECT_EQ(options->default_deadline.count(), 10000);
  EXPECT_TRUE(options->dds_enabled);
  EXPECT_EQ(options->dds_domain, 0);
  EXPECT_EQ(options->dds_config, "") << "empty: the embedded loopback configuration";
  EXPECT_EQ(options->durability, store::Durability::kPower);
}

TEST(DaemonOptions, DurabilityIsPowerOrProcess) {
  StatusOr<DaemonOptions> flag = ParseDaemonOptions({"--durability", "process"}, Environment({}));
  ASSERT_TRUE(flag.ok()) << flag.status().ToString();
  EXPECT_EQ(flag->durability, store::Durability::kProcess);
  StatusOr<DaemonOptions> variable = ParseDaemonOptions({}, Environment({{"DRCD_DURABILITY", "process"}}));
  ASSERT_TRUE(variable.ok());
  EXPECT_EQ(variable->durability, store::Durability::kProcess);
  StatusOr<DaemonOptions> overridden =
      ParseDaemonOptions({"--durability=power"}, Environment({{"DRCD_DURABILITY", "process"}}));
  ASSERT_TRUE(overridden.ok());
  EXPECT_EQ(overridden->durability, store::Durability::kPower);
  EXPECT_NE(DaemonUsage().find("DRCD_DURABILITY"), std::string::npos);
}

TEST(DaemonOptions, DdsSettingsComeFromFlagsAndEnvironment) {
  StatusOr<DaemonOptions> options = ParseDaemonOptions(
      {"--dds-domain", "17"}, Environment({{"DRCD_DDS", "off"}, {"DRCD_DDS_CONFIG", "file:///etc/dds.xml"}}));
  ASSERT_TRUE(options.ok()) << options.status().ToString();
  EXPECT_FALSE(options->dds_enabled);
  EXPECT_EQ(options->dds_domain, 17);
  EXPECT_EQ(options->dds_config, "file:///etc/dds.xml");
}

TEST(DaemonOptions, DdsNamingIsDdsOrRos2) {
  StatusOr<DaemonOptions> defaults = ParseDaemonOptions({}, Environment({}));
  ASSERT_TRUE(defaults.ok());
  EXPECT_EQ(defaults->dds_naming, api::dds::DdsNaming::kDds);
  StatusOr<DaemonOptions> variable = ParseDaemonOptions({}, Environment({{"DRCD_DDS_NAMING", "ros2"}}));
  ASSERT_TRUE(variable.ok()) << variable.status().ToString();
  EXPECT_EQ(variable->dds_naming, api::dds::DdsNaming::kRos2);
  StatusOr<DaemonOptions> flag = ParseDaemonOptions({"--dds-naming", "dds"}, Environment({{"DRCD_DDS_NAMING", "ros2"}}));
  ASSERT_TRUE(flag.ok()) << flag.status().ToString();
  EXPECT_EQ(flag->dds_naming, api::dds::DdsNaming::kDds) << "the flag wins";
  StatusOr<DaemonOptions> bad = ParseDaemonOptions({"--dds-naming", "ros"}, Environment({}));
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().field(), "--dds-naming");
  EXPECT_NE(DaemonUsage().find("--dds-naming dds|ros2"), std::string::npos);
  EXPECT_NE(DaemonUsage().find("DRCD_DDS_NAMING"), std::string::npos);
}

TEST(DaemonOptions, FlagsOverrideTheEnvironment) {
  StatusOr<DaemonOptions> options =
      ParseDaemonOptions({"--workers", "1", "--listen=[::1]:0", "--deadline-ms", "250"},
                         Environment({{"DRCD_WORKERS", "2"}, {"DRCD_QUEUE", "7"}, {"DRCD_DATA_DIR", "/tmp/x"}}));
  ASSERT_TRUE(options.ok()) << options.status().ToString();
  EXPECT_EQ(options->workers, 1);
  EXPECT_EQ(options->queue_capacity, 7);
  EXPECT_EQ(options->data_dir, "/tmp/x");
  EXPECT_EQ(options->listen_host, "::1");
  EXPECT_EQ(options->listen_port, 0);
  EXPECT_EQ(options->default_deadline.count(), 250);
}

TEST(DaemonOptions, ResourceLimitsHaveSafeDefaultsAndFlags) {
  StatusOr<DaemonOptions> defaults = ParseDaemonOptions({}, Environment({}));
  ASSERT_TRUE(defaults.ok()) << defaults.status().ToString();
  EXPECT_EQ(defaults->max_deadline.count(), 60000);
  EXPECT_EQ(defaults->worker_memory_mb, 4096);
  StatusOr<DaemonOptions> options = ParseDaemonOptions(
      {"--max-deadline-ms", "120000", "--deadline-ms", "90000"}, Environment({{"DRCD_WORKER_MEMORY_MB", "0"}}));
  ASSERT_TRUE(options.ok()) << options.status().ToString();
  EXPECT_EQ(options->max_deadline.count(), 120000);
  EXPECT_EQ(options->default_deadline.count(), 90000);
  EXPECT_EQ(options->worker_memory_mb, 0) << "0: no limit";
}

TEST(DaemonOptions, ModesAreFlags) {
  StatusOr<DaemonOptions> options = ParseDaemonOptions({"--version", "--worker", "--help"}, Environment({}));
  ASSERT_TRUE(options.ok());
  EXPECT_TRUE(options->show_version);
  EXPECT_TRUE(options->worker_mode);
  EXPECT_TRUE(options->show_help);
}

TEST(DaemonOptions, BadValuesNameTheFlag) {
  struct Case {
    std::vector<std::string> arguments;
    std::map<std::string, std::string> environment;
    std::string field;
  };
  for (const Case& c : std::vector<Case>{{{"--workers", "3"}, {}, "--workers"},
                                         {{"--workers"}, {}, "--workers"},
                                         {{"--listen", "8080"}, {}, "--listen"},
                                         {{"--listen", "host:99999"}, {}, "--listen"},
                                         {{"--queue", "x"}, {}, "--queue"},
                                         {{"--frobnicate"}, {}, "--frobnicate"},
                                         {{}, {{"DRCD_WORKERS", "0"}}, "--workers"},
                                         {{"--data-dir", ""}, {}, "--data-dir"},
                                         {{"--deadline-ms", "0"}, {}, "--deadline-ms"},
                                         {{"--dds", "maybe"}, {}, "--dds"},
                                         {{"--durability", "fsync"}, {}, "--durability"},
                                         {{}, {{"DRCD_DURABILITY", "POWER"}}, "--durability"},
                                         {{"--dds-domain", "231"}, {}, "--dds-domain"},
                                         {{"--max-deadline-ms", "3600001"}, {}, "--max-deadline-ms"},
                                         {{"--deadline-ms", "70000"}, {}, "--max-deadline-ms"},
                                         {{"--worker-memory-mb", "-1"}, {}, "--worker-memory-mb"},
                                         {{"--worker-memory-mb", "10"}, {}, "--worker-memory-mb"}}) {
    StatusOr<DaemonOptions> options = ParseDaemonOptions(c.arguments, Environment(c.environment));
    ASSERT_FALSE(options.ok()) << c.field;
    EXPECT_EQ(options.status().field(), c.field);
    EXPECT_EQ(options.status().code(), StatusCode::kInvalidArgument);
  }
}

TEST(DaemonOptions, ConnectionLimitsComeFromFlagsAndEnvironment) {
  StatusOr<DaemonOptions> defaults = ParseDaemonOptions({}, Environment({}));
  ASSERT_TRUE(defaults.ok());
  EXPECT_EQ(defaults->max_connections, 256);
  EXPECT_EQ(defaults->max_connections_per_client, 32);
  StatusOr<DaemonOptions> options = ParseDaemonOptions(
      {"--max-connections", "40"}, Environment({{"DRCD_MAX_CONNECTIONS_PER_CLIENT", "4"}}));
  ASSERT_TRUE(options.ok()) << options.status().ToString();
  EXPECT_EQ(options->max_connections, 40);
  EXPECT_EQ(options->max_connections_per_client, 4);
  StatusOr<DaemonOptions> zero = ParseDaemonOptions({"--max-connections-per-client", "0"}, Environment({}));
  ASSERT_FALSE(zero.ok());
  EXPECT_EQ(zero.status().field(), "--max-connections-per-client");
  EXPECT_NE(DaemonUsage().find("DRCD_MAX_CONNECTIONS_PER_CLIENT"), std::string::npos);
}

TEST(DaemonOptions, UsageNamesEveryVariable) {
  const std::string usage = DaemonUsage();
  for (const char* name : {"DRCD_LISTEN", "DRCD_DATA_DIR", "DRCD_WORKERS", "DRCD_QUEUE", "DRCD_TOKENS",
                           "DRCD_DEADLINE_MS", "DRCD_MAX_BODY_BYTES", "DRCD_SHUTDOWN_GRACE_MS", "DRCD_HTTP_THREADS",
                           "DRCD_DDS", "DRCD_DDS_DOMAIN", "DRCD_DDS_CONFIG", "DRCD_MAX_DEADLINE_MS",
                           "DRCD_WORKER_MEMORY_MB"}) {
    EXPECT_NE(usage.find(name), std::string::npos) << name;
  }
}

// Store quotas per token: the defaults above, flag over environment,
// 0 is "no limit", a negative value names the flag.
TEST(DaemonOptions, StoreQuotasHaveDefaultsFlagsAndVariables) {
  StatusOr<DaemonOptions> defaults = ParseDaemonOptions({}, Environment({}));
  ASSERT_TRUE(defaults.ok());
  EXPECT_EQ(defaults->max_controllers, 1000);
  EXPECT_EQ(defaults->max_experiment_runs, 100000);
  StatusOr<DaemonOptions> set = ParseDaemonOptions(
      {"--max-controllers", "3"}, Environment({{"DRCD_MAX_CONTROLLERS", "9"}, {"DRCD_MAX_EXPERIMENT_RUNS", "0"}}));
  ASSERT_TRUE(set.ok()) << set.status().ToString();
  EXPECT_EQ(set->max_controllers, 3);
  EXPECT_EQ(set->max_experiment_runs, 0);
  StatusOr<DaemonOptions> negative = ParseDaemonOptions({"--max-experiment-runs=-1"}, Environment({}));
  ASSERT_FALSE(negative.ok());
  EXPECT_EQ(negative.status().field(), "--max-experiment-runs");
  const std::string usage = DaemonUsage();
  EXPECT_NE(usage.find("DRCD_MAX_CONTROLLERS"), std::string::npos);
  EXPECT_NE(usage.find("DRCD_MAX_EXPERIMENT_RUNS"), std::string::npos);
}

TEST(DaemonOptions, ValidateNamesTheFlag) {
  EXPECT_TRUE(DaemonOptions{}.Validate().ok());
  DaemonOptions options;
  options.workers = 3;
  EXPECT_EQ(options.Validate().field(), "--workers");
  EXPECT_EQ(options.Validate().code(), StatusCode::kInvalidArgument);
  options = DaemonOptions{};
  options.max_deadline = std::chrono::milliseconds(5);
  EXPECT_EQ(options.Validate().field(), "--max-deadline-ms");
}

TEST(DaemonOptions, UsageListsEveryFlag) {
  const std::string usage = DaemonUsage();
  EXPECT_NE(usage.find("usage: drcd [OPTIONS]"), std::string::npos) << usage;
  for (const char* flag : {"--listen HOST:PORT", "--data-dir DIR", "--workers 1|2", "--queue N", "--tokens FILE",
                           "--deadline-ms MS", "--max-deadline-ms MS", "--worker-memory-mb MB", "--max-body-bytes B",
                           "--shutdown-grace-ms MS", "--http-threads N", "--max-connections N",
                           "--max-connections-per-client N", "--dds on|off", "--dds-domain N", "--dds-config CONFIG",
                           "--max-controllers N", "--max-experiment-runs N", "--version", "-h,--help"}) {
    EXPECT_NE(usage.find(flag), std::string::npos) << flag;
  }
}

// The program itself: drcd --help prints the usage on stdout and exits 0; a
// bad flag exits 2.
TEST(DaemonOptions, DrcdHelpExitsZeroWithTheUsageOnStdout) {
  FILE* pipe = popen(DRC_DRCD " --help 2>/dev/null", "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  char buffer[4096];
  while (size_t n = fread(buffer, 1, sizeof buffer, pipe)) out.append(buffer, n);
  const int status = pclose(pipe);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_EQ(out, DaemonUsage());
  const int bad = std::system(DRC_DRCD " --workers 3 >/dev/null 2>&1");
  ASSERT_TRUE(WIFEXITED(bad));
  EXPECT_EQ(WEXITSTATUS(bad), 2);
}

}  // namespace
}  // namespace drc::daemon
