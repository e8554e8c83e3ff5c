#include "bench/http_bench_fixture.h"

#include <linux/magic.h>
#include <sys/vfs.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

#include "api/controller_codec.h"
#include "api/json_codec.h"
#include "operations/controller_operations.h"

namespace drc::bench {
namespace {

int& DdsDomainSlot() {
  static int domain = 1 + static_cast<int>(getpid() % 200);
  return domain;
}

}  // namespace

int DdsDomain() { return DdsDomainSlot(); }

void SetDdsDomain(int domain) { DdsDomainSlot() = domain; }

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

StatusOr<std::string> ReadFile(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) return Status(StatusCode::kNotFound, "cannot open " + path);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

std::string ExamplePath(const std::string& name) { return std::string(DRC_EXAMPLES_DIR) + "/" + name; }

const char* StoreName(Store store) {
  switch (store) {
    case Store::kPower: return "power";
    case Store::kProcess: return "process";
    case Store::kShm: return "shm";
    case Store::kPostgresPower: return "postgresql";
    case Store::kPostgresProcess: return "postgresql_process";
  }
  return "unknown";
}

// One drcd at a time, started on first use of a (workers, store) pair and
// kept while consecutive benchmarks want the same one.
namespace {
struct DaemonSlot {
  int workers = 0;
  Store store = Store::kPower;
  std::unique_ptr<DrcdProcess> process;
};
DaemonSlot& Slot() {
  static DaemonSlot slot;
  return slot;
}
}  // namespace

std::string BenchPostgresUrl() {
  const char* url = std::getenv("DRC_BENCH_POSTGRES_URL");
  return url != nullptr ? url : "";
}

bool IsPostgres(Store store) { return store == Store::kPostgresPower || store == Store::kPostgresProcess; }

StatusOr<DrcdProcess*> Daemon(int workers, Store store) {
  DaemonSlot& slot = Slot();
  if (slot.process && slot.workers == workers && slot.store == store && slot.process->Running()) {
    return slot.process.get();
  }
  if (slot.process) {
    Status stopped = slot.process->Stop();
    slot.process.reset();
    if (!stopped.ok()) return stopped;
  }
  DrcdProcessOptions options;
  options.executable = DRC_DRCD_PATH;
  options.workers = workers;
  options.extra_arguments = {"--dds-domain", std::to_string(DdsDomain())};
  if (store == Store::kShm) options.scratch_parent = "/dev/shm";
  options.extra_arguments.push_back("--durability");
  options.extra_arguments.push_back(store == Store::kProcess || store == Store::kPostgresProcess ? "process"
                                                                                                : "power");
  if (IsPostgres(store)) {
    if (BenchPostgresUrl().empty()) {
      return Status(StatusCode::kInvalidArgument,
                    "set DRC_BENCH_POSTGRES_URL (bench/replicas_benchmark.sh starts a server and sets it)");
    }
    options.extra_arguments.push_back("--store");
    options.extra_arguments.push_back(BenchPostgresUrl());
  }
  StatusOr<std::unique_ptr<DrcdProcess>> started = DrcdProcess::Start(options);
  if (!started.ok()) return started.status();
  struct statfs filesystem {};
  if (store != Store::kShm && !IsPostgres(store) && statfs((*started)->scratch_dir().c_str(), &filesystem) == 0 &&
      filesystem.f_type == TMPFS_MAGIC) {
    return Status(StatusCode::kInvalidArgument, (*started)->scratch_dir() +
                                                    " is on a tmpfs, so a disk variant would not be one: "
                                                    "point TMPDIR at a disk");
  }
  slot.process = std::move(*started);
  slot.workers = workers;
  slot.store = store;
  return slot.process.get();
}

Status StopDaemon() {
  DaemonSlot& slot = Slot();
  if (!slot.process) return Status();
  Status stopped = slot.process->Stop();
  slot.process.reset();
  return stopped;
}

// ---- the problems ------------------------------------------------------------

Eigen::MatrixXd ToMatrix(const json& rows) {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(rows.at(0).size()));
  for (Eigen::Index r = 0; r < out.rows(); ++r) {
    for (Eigen::Index c = 0; c < out.cols(); ++c) out(r, c) = rows.at(r).at(c).get<double>();
  }
  return out;
}

Eigen::VectorXd ToVector(const json& values) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(values.size()));
  for (Eigen::Index i = 0; i < out.size(); ++i) out(i) = values.at(i).get<double>();
  return out;
}

std::string StepBody(const Eigen::VectorXd& x) {
  return json{{"x", std::vector<double>(x.data(), x.data() + x.size())}}.dump();
}

StatusOr<Problem> LoadProblem(const std::string& name) {
  // "<example>-kernel": the example's constraint with Kernel DRC (eps 0.1),
  // a step whose solve, not drcd, is most of its cost.
  const std::string suffix = "-kernel";
  const bool kernel = name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
  const std::string example = kernel ? name.substr(0, name.size() - suffix.size()) : name;
  StatusOr<std::string> body = ReadFile(ExamplePath("controller-" + example + ".json"));
  if (!body.ok()) return body.status();
  json parsed = json::parse(*body, nullptr, /*allow_exceptions=*/false);
  if (parsed.is_discarded() || !parsed.contains("system") || !parsed.contains("initial_state") ||
      !parsed.contains("constraints")) {
    return Status::Invalid("", "controller-" + example + ".json is not a controller body");
  }
  if (kernel) {
    for (json& constraint : parsed["constraints"]) constraint["method"] = {{"name", "kernel"}, {"epsilon", 0.1}};
  }
  // The examples ask for {"level": 0.85, "beta": 0.15}, which is 35
  // scenarios (34.54 rounded up); the paper, the P-exp / P-box benchmark data and
  // step_benchmark use 34.
  parsed["scenarios"] = json{{"count", kScenarioCount}};
  Problem problem;
  problem.body = parsed.dump();
  const Eigen::MatrixXd a = ToMatrix(parsed["system"]["A"]);
  problem.plant = a + 0.1 * Eigen::MatrixXd::Identity(a.rows(), a.cols());
  problem.B = ToMatrix(parsed["system"]["B"]);
  problem.x0 = ToVector(parsed["initial_state"]);
  problem.reset_body = json{{"initial_state", parsed["initial_state"]}}.dump();
  return problem;
}

// The controller drcd's worker builds from `body`, built here.
StatusOr<std::unique_ptr<TubeController>> InProcessController(const std::string& body) {
  StatusOr<json> parsed = drc::ParseJson(body);
  if (!parsed.ok()) return parsed.status();
  StatusOr<api::ControllerCreateRequest> request = api::DecodeControllerCreateRequest(*parsed);
  if (!request.ok()) return request.status();
  StatusOr<operations::BuiltController> built = operations::BuildController(*request);
  if (!built.ok()) return built.status();
  return std::move(built->controller);
}

}  // namespace drc::bench
