#pragma once

// What every drcd benchmark of http_benchmark uses: the daemon child (one at
// a time, kept while consecutive benchmarks want the same one), a
// keep-alive HTTP client, and the two example controllers with the closed
// loop step_benchmark runs on them. See http_benchmark.cc for what is
// measured.

#include <Eigen/Dense>  // before httplib.h, which defines `_res`

#include <chrono>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "bench/drcd_process.h"
#include "common/status.h"
#include "solvers/mpc/tube_controller.h"

#include <httplib.h>

namespace drc::bench {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

inline constexpr int kLoopSteps = 20;      ///< step_benchmark's closed loop length
inline constexpr int kScenarioCount = 34;  ///< step_benchmark's N_s
/// Every step benchmark here runs exactly 20 whole loops, so that the mix
/// of expensive early steps (P-exp's k = 0..3 take 10-20 Ipopt iterations,
/// the rest 1) is the same in every run, as step_benchmark's whole loops.
inline constexpr int kStepIterations = 20 * kLoopSteps;

/// The DDS domain the benchmark's drcd and its DDS client meet on: set by
/// `--dds-domain N` (SetDdsDomain), else derived from the process id into
/// 1..200, so that neither a drcd on the default domain 0 nor a second
/// benchmark on the same machine answers this one's samples.
int DdsDomain();
/// Sets DdsDomain(); `domain` in 0..232 (checked by the caller).
void SetDdsDomain(int domain);

/// Milliseconds from `start` to now on Clock.
double MillisecondsSince(Clock::time_point start);

/// The whole file; kNotFound when it cannot be opened.
StatusOr<std::string> ReadFile(const std::string& path);

/// examples/<name> in the source tree.
std::string ExamplePath(const std::string& name);

/// Where drcd's store lives and what its commits survive:
enum class Store {
  kPower,    ///< "power": on a disk, --durability power (an fsync per commit, shared by concurrent steps)
  kProcess,  ///< "process": on a disk, --durability process (no fsync; survives kill -9, not power loss)
  kShm,      ///< "shm": --durability power on /dev/shm, a tmpfs whose fsync costs nothing (what fsync costs)
  /// "postgresql": --store $DRC_BENCH_POSTGRES_URL, --durability power (the
  /// server's synchronous_commit: its WAL flushed at each commit)
  kPostgresPower,
  /// "postgresql_process": the same with --durability process
  /// (synchronous_commit off for drcd's sessions)
  kPostgresProcess,
};

/// The PostgreSQL database of the kPostgres* variants: the environment's
/// DRC_BENCH_POSTGRES_URL (bench/replicas_benchmark.sh starts a server and
/// sets it); empty when unset, and those variants are then skipped.
std::string BenchPostgresUrl();

/// True for the kPostgres* variants.
bool IsPostgres(Store store);

/// "power", "process", "shm", "postgresql" or "postgresql_process", as in
/// the benchmark names.
const char* StoreName(Store store);

/// The drcd with `workers` workers and `store`, started (on DdsDomain())
/// when the running one differs; valid until the next call or StopDaemon.
/// Fails when it cannot start, when a disk variant's directory is on a
/// tmpfs (point TMPDIR at a disk), or for a PostgreSQL variant without
/// DRC_BENCH_POSTGRES_URL.
StatusOr<DrcdProcess*> Daemon(int workers, Store store);

/// Stops the running drcd, if any; how it ended.
Status StopDaemon();

// One keep-alive connection; one thread at a time.
class Client {
 public:
  explicit Client(const DrcdProcess& drcd) : client_(drcd.host(), drcd.port()) {
    client_.set_keep_alive(true);
    client_.set_tcp_nodelay(true);  // without it a small POST waits ~40-90 ms for the delayed ACK
    client_.set_connection_timeout(std::chrono::seconds(5));
    client_.set_read_timeout(std::chrono::seconds(60));
    client_.set_write_timeout(std::chrono::seconds(60));
  }

  // Sends `body` to `path` and parses the answer, which must have `expected`
  // status.
  StatusOr<json> Post(const std::string& path, const std::string& body, int expected) {
    return Check(client_.Post(path.c_str(), body, "application/json"), "POST " + path, expected);
  }
  Status Delete(const std::string& path) {
    StatusOr<json> answer = Check(client_.Delete(path.c_str()), "DELETE " + path, 204);
    return answer.status();
  }

 private:
  static StatusOr<json> Check(const httplib::Result& result, const std::string& what, int expected) {
    if (!result) return Status(StatusCode::kUnavailable, what + ": " + httplib::to_string(result.error()));
    if (result->status != expected) {
      return Status(StatusCode::kInternal,
                    what + " answered " + std::to_string(result->status) + " (not " + std::to_string(expected) +
                        "): " + result->body.substr(0, 2000));
    }
    if (result->body.empty()) return json();
    json parsed = json::parse(result->body, nullptr, /*allow_exceptions=*/false);
    if (parsed.is_discarded()) return Status(StatusCode::kInternal, what + " answered malformed JSON");
    return parsed;
  }

  httplib::Client client_;
};

/// A controller body and what the loop needs of it.
struct Problem {
  std::string body;         ///< examples/controller-<name>.json as sent
  Eigen::MatrixXd plant;    ///< A + 0.1 I: step_benchmark's mismatched plant
  Eigen::MatrixXd B;
  Eigen::VectorXd x0;       ///< initial_state
  std::string reset_body;   ///< {"initial_state": x0}
};

/// A JSON array of rows as a matrix, of numbers as a vector (well-formed input).
Eigen::MatrixXd ToMatrix(const json& rows);
Eigen::VectorXd ToVector(const json& values);

/// The body of POST .../step for state `x`.
std::string StepBody(const Eigen::VectorXd& x);

/// examples/controller-<name>.json ("pexp" or "pbox") with 34 scenarios.
StatusOr<Problem> LoadProblem(const std::string& name);

/// The controller drcd's worker builds from `body`, built in this process
/// by the daemon's own code.
StatusOr<std::unique_ptr<TubeController>> InProcessController(const std::string& body);

/// Registers BM_InProcessStep, BM_HttpStep and BM_DdsStep (http_step_benchmarks.cc).
void RegisterStepBenchmarks();
/// Registers BM_Throughput (http_throughput_benchmark.cc).
void RegisterThroughputBenchmarks();

}  // namespace drc::bench
