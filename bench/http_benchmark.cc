// drcd over HTTP and over DDS against the in-process solve (issues 4 and 5).
//
// BM_HttpStep/<problem>/<store>: a drcd child (bench/drcd_process.h,
// --workers 2) on loopback; one keep-alive client creates the controller of
// examples/controller-<problem>.json (with "scenarios": {"count": 34} as in
// step_benchmark, instead of the example's level/beta, which gives 35) and
// then runs exactly step_benchmark's loop: x0 = (10, 0), plant
// x+ = (A + 0.1 I) x + B u (no noise), 20 steps, then a reset to x0
// (POST .../reset, untimed like step_benchmark's Reset).
// The timed part of a step is one client round trip: the body's JSON, the
// POST /v1/controllers/{id}/step and the parse of the answer. Inside drcd
// that is: HTTP, the store's read of the controller, the job to a solver
// worker and back over a pipe, the solve, and the durable write of the new
// state (SQLite WAL, synchronous=FULL: an fsync per step) before the answer.
// <store> is "disk" (the data dir under $TMPDIR or /tmp) or "shm" (/dev/shm,
// a tmpfs whose fsync costs nothing), so that disk minus shm is the fsync.
//
// BM_DdsStep/<problem>/<store>: the same loop against the same drcd, each
// step one DDS round trip (publish drc_state, wait for the drc_control
// with its seq: clients/dds/dds_control_client.h) instead of an HTTP POST;
// resets go over HTTP. Same counters (no server_/transport_ split).
//
// BM_InProcessStep/<problem>: the same controller built in this process from
// the same JSON by the daemon's own code (operations::BuildController), stepped
// with the same loop; the HTTP steps are checked against it (u_mismatch).
// step_benchmark's PExp_gradient / PBox_gradient build the controller from
// the solver API instead and sample the error scenarios to t = 40 rather
// than drcd's 2N = 20 (controller_operations.h), which changes the last
// stages' tightenings from step 11 of each 20-step loop on.
//
// BM_Throughput/<workload>/clients:<C>/workers:<W>[/<store>]: C client
// threads (4, or 2 for one P-box case), each with its own connection,
// against drcd --workers W; "step_<problem>": each
// thread steps its own controller 40 times (the loop above, the reset after
// step 20 counted as a request too); "tighten": each posts
// examples/tighten-kernel.json (kernel DRC on C_exp, no store write) 50
// times. Reports requests per second of wall time (req_per_s) and the
// per-request latency seen by the clients, queueing included, and
// machine_busy, the fraction of all cores busy meanwhile (anyone's work: on
// a shared machine near 1 means a second worker had no core to run on), and
// the CPU time per request of drcd itself and of its workers (/proc).
//
// Counters are over the individual requests, like step_benchmark's: p50_ms,
// p99_ms, p95_warm_ms (steps k > 0 only). BM_HttpStep adds the split of a
// round trip: server_solve_p50_ms (the answer's solve_time_ms),
// overhead_p50/p99_ms (round trip minus solve), server_p50/p99_ms (drcd's
// duration_ms from its request log), transport_p50_ms (round trip minus
// duration_ms: loopback HTTP and the client's JSON) and daemon_p50/p99_ms
// (duration_ms minus solve: store, worker pipe, JSON, fsync); not_optimal
// counts answers whose status is not "optimal", u_mismatch is the largest
// |u_http - u_in_process| (0: bit-identical).
//
//   build-h2/bench/http_benchmark --benchmark_counters_tabular=true
//   build-h2/bench/http_benchmark --benchmark_filter='HttpStep/pbox'
#include <linux/magic.h>
#include <sys/vfs.h>
#include <unistd.h>

#include <Eigen/Dense>  // before httplib.h, which defines `_res`

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <latch>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/controller_codec.h"
#include "api/json_codec.h"
#include "bench/drcd_process.h"
#include "clients/dds/dds_control_client.h"
#include "operations/controller_operations.h"
#include "common/percentile.h"

#include <httplib.h>

namespace drc::bench {
namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr int kLoopSteps = 20;      // step_benchmark's closed loop length
constexpr int kScenarioCount = 34;  // step_benchmark's N_s
// Every step benchmark here runs exactly 20 whole loops, so that the mix of
// expensive early steps (P-exp's k = 0..3 take 10-20 Ipopt iterations, the
// rest 1) is the same in every run; run step_benchmark with a
// --benchmark_min_time that gives it a few hundred iterations to compare.
constexpr int kStepIterations = 20 * 20;
// The benchmark's drcd and its DDS client meet on a domain of their own.
constexpr int kDdsDomain = 230;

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

// ---- the daemon --------------------------------------------------------------

enum class Store { kDisk, kShm };

const char* StoreName(Store store) { return store == Store::kDisk ? "disk" : "shm"; }

// One drcd at a time, started on first use of a (workers, store) pair and
// kept while consecutive benchmarks want the same one.
struct DaemonSlot {
  int workers = 0;
  Store store = Store::kDisk;
  std::unique_ptr<DrcdProcess> process;
};
DaemonSlot& Slot() {
  static DaemonSlot slot;
  return slot;
}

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
  options.extra_arguments = {"--dds-domain", std::to_string(kDdsDomain)};
  if (store == Store::kShm) options.scratch_parent = "/dev/shm";
  StatusOr<std::unique_ptr<DrcdProcess>> started = DrcdProcess::Start(options);
  if (!started.ok()) return started.status();
  struct statfs filesystem {};
  if (store == Store::kDisk && statfs((*started)->scratch_dir().c_str(), &filesystem) == 0 &&
      filesystem.f_type == TMPFS_MAGIC) {
    return Status(StatusCode::kInvalidArgument, (*started)->scratch_dir() +
                                                    " is on a tmpfs, so the disk variant would not fsync: "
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

// ---- a client ----------------------------------------------------------------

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

// ---- the problems ------------------------------------------------------------

// A controller body and what the loop needs of it.
struct Problem {
  std::string body;         // examples/controller-<name>.json as sent
  Eigen::MatrixXd plant;    // A + 0.1 I: step_benchmark's mismatched plant
  Eigen::MatrixXd B;
  Eigen::VectorXd x0;       // initial_state
  std::string reset_body;   // {"initial_state": x0}
};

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
  StatusOr<std::string> body = ReadFile(ExamplePath("controller-" + name + ".json"));
  if (!body.ok()) return body.status();
  json parsed = json::parse(*body, nullptr, /*allow_exceptions=*/false);
  if (parsed.is_discarded() || !parsed.contains("system") || !parsed.contains("initial_state")) {
    return Status::Invalid("", "controller-" + name + ".json is not a controller body");
  }
  // The examples ask for {"level": 0.85, "beta": 0.15}, which is 35
  // scenarios (34.54 rounded up); the paper, SPEC section 5 and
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

// ---- BM_InProcessStep --------------------------------------------------------

void BM_InProcessStep(benchmark::State& state, const std::string& name) {
  StatusOr<Problem> problem = LoadProblem(name);
  if (!problem.ok()) return state.SkipWithError(problem.status().ToString().c_str());
  StatusOr<std::unique_ptr<TubeController>> controller = InProcessController(problem->body);
  if (!controller.ok()) return state.SkipWithError(controller.status().ToString().c_str());
  Eigen::VectorXd x = problem->x0;
  int k = 0;
  std::vector<double> times_ms, warm_times_ms;
  for (auto _ : state) {
    if (k == kLoopSteps) {
      state.PauseTiming();
      (void)(*controller)->Reset(problem->x0);
      x = problem->x0;
      k = 0;
      state.ResumeTiming();
    }
    const auto start = Clock::now();
    StatusOr<ControlStep> step = (*controller)->Step(x);
    const double elapsed_ms = MillisecondsSince(start);
    if (!step.ok()) return state.SkipWithError(step.status().ToString().c_str());
    times_ms.push_back(elapsed_ms);
    if (k > 0) warm_times_ms.push_back(elapsed_ms);
    x = problem->plant * x + problem->B * step->u;
    ++k;
  }
  state.counters["p50_ms"] = Percentile(times_ms, 0.50);
  state.counters["p99_ms"] = Percentile(times_ms, 0.99);
  state.counters["p95_warm_ms"] = Percentile(warm_times_ms, 0.95);
}

// ---- the step loop over a transport -------------------------------------------

// What a transport answered to one step.
struct RemoteStep {
  Eigen::VectorXd u;
  std::string status;
  double solve_ms = 0;  // the answer's solve_time_ms
  int attempts = 1;     // DDS: publications of the measurement
};

// The figures of one transport's step loop.
struct LoopFigures {
  std::vector<double> times_ms, warm_times_ms, solve_ms, overhead_ms;
  int not_optimal = 0;
  int republished = 0;
  double u_mismatch = 0;  // largest |u - u_in_process|: 0 is bit-identical
};

// step_benchmark's loop through `step` (timed: one round trip) and `reset`
// (untimed), each answer checked against `twin`, the same controller in
// this process.
template <typename Step, typename Reset>
Status StepLoop(benchmark::State& state, const Problem& problem, TubeController& twin, Step step, Reset reset,
                LoopFigures* figures) {
  Eigen::VectorXd x = problem.x0;
  int k = 0;
  for (auto _ : state) {
    if (k == kLoopSteps) {
      state.PauseTiming();
      DRC_RETURN_IF_ERROR(reset());
      (void)twin.Reset(problem.x0);
      x = problem.x0;
      k = 0;
      state.ResumeTiming();
    }
    const auto start = Clock::now();
    StatusOr<RemoteStep> answer = step(x);
    const double elapsed_ms = MillisecondsSince(start);
    if (!answer.ok()) return answer.status();

    state.PauseTiming();
    StatusOr<ControlStep> expected = twin.Step(x);
    if (!expected.ok()) return expected.status();
    figures->u_mismatch = std::max(figures->u_mismatch, (answer->u - expected->u).cwiseAbs().maxCoeff());
    if (answer->status != "optimal") ++figures->not_optimal;
    if (answer->attempts > 1) ++figures->republished;
    figures->times_ms.push_back(elapsed_ms);
    if (k > 0) figures->warm_times_ms.push_back(elapsed_ms);
    figures->solve_ms.push_back(answer->solve_ms);
    figures->overhead_ms.push_back(elapsed_ms - answer->solve_ms);
    x = problem.plant * x + problem.B * answer->u;
    ++k;
    state.ResumeTiming();
  }
  return Status();
}

void ReportLoop(benchmark::State& state, const LoopFigures& figures) {
  state.counters["p50_ms"] = Percentile(figures.times_ms, 0.50);
  state.counters["p99_ms"] = Percentile(figures.times_ms, 0.99);
  state.counters["p95_warm_ms"] = Percentile(figures.warm_times_ms, 0.95);
  state.counters["server_solve_p50_ms"] = Percentile(figures.solve_ms, 0.50);
  state.counters["overhead_p50_ms"] = Percentile(figures.overhead_ms, 0.50);
  state.counters["overhead_p99_ms"] = Percentile(figures.overhead_ms, 0.99);
  state.counters["not_optimal"] = figures.not_optimal;
  state.counters["u_mismatch"] = figures.u_mismatch;
}

// What a step benchmark of one transport starts from: the problem, its
// in-process twin, the daemon (2 workers) and a controller created on it.
struct StepBench {
  Problem problem;
  std::unique_ptr<TubeController> twin;
  DrcdProcess* drcd = nullptr;
  std::unique_ptr<Client> client;
  std::string path;  // /v1/controllers/{id}
};

StatusOr<std::unique_ptr<StepBench>> PrepareStepBench(const std::string& name, Store store) {
  auto bench = std::make_unique<StepBench>();
  StatusOr<Problem> problem = LoadProblem(name);
  if (!problem.ok()) return problem.status();
  bench->problem = std::move(*problem);
  StatusOr<std::unique_ptr<TubeController>> twin = InProcessController(bench->problem.body);
  if (!twin.ok()) return twin.status();
  bench->twin = std::move(*twin);
  StatusOr<DrcdProcess*> drcd = Daemon(/*workers=*/2, store);
  if (!drcd.ok()) return drcd.status();
  bench->drcd = *drcd;
  bench->client = std::make_unique<Client>(*bench->drcd);
  StatusOr<json> created = bench->client->Post("/v1/controllers", bench->problem.body, 201);
  if (!created.ok()) return created.status();
  bench->path = "/v1/controllers/" + created->at("id").get<std::string>();
  return bench;
}

// ---- BM_HttpStep -------------------------------------------------------------

void BM_HttpStep(benchmark::State& state, const std::string& name, Store store) {
  StatusOr<std::unique_ptr<StepBench>> bench = PrepareStepBench(name, store);
  if (!bench.ok()) return state.SkipWithError(bench.status().ToString().c_str());
  const Problem& problem = (*bench)->problem;
  DrcdProcess& drcd = *(*bench)->drcd;
  Client& client = *(*bench)->client;
  const std::string& path = (*bench)->path;

  const size_t log_start = drcd.LogSize();
  LoopFigures figures;
  const Status looped = StepLoop(
      state, problem, *(*bench)->twin,
      [&](const Eigen::VectorXd& x) -> StatusOr<RemoteStep> {
        StatusOr<json> step = client.Post(path + "/step", StepBody(x), 200);
        if (!step.ok()) return step.status();
        return RemoteStep{ToVector(step->at("u")), step->value("status", ""), step->value("solve_time_ms", 0.0), 1};
      },
      [&] { return client.Post(path + "/reset", problem.reset_body, 200).status(); }, &figures);
  if (!looped.ok()) return state.SkipWithError(looped.ToString().c_str());
  if (Status deleted = client.Delete(path); !deleted.ok()) return state.SkipWithError(deleted.ToString().c_str());
  ReportLoop(state, figures);
  // drcd's own duration of each step (request read to answer ready), from
  // its request log: round trip minus it is the HTTP transport; it minus
  // the solve is the daemon (store read, job to the worker and back, the
  // durable write).
  std::vector<double> server_ms;
  std::istringstream log(drcd.ReadLogFrom(log_start));
  for (std::string line; std::getline(log, line);) {
    const json entry = json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (entry.is_object() && entry.value("route", "") == "/v1/controllers/{id}/step" && entry.value("status", 0) == 200) {
      server_ms.push_back(entry.value("duration_ms", 0.0));
    }
  }
  state.counters["server_p50_ms"] = Percentile(server_ms, 0.50);
  state.counters["server_p99_ms"] = Percentile(server_ms, 0.99);
  // One client, one step at a time: the log's step lines are this run's
  // steps in order, so the split can be made step by step.
  if (server_ms.size() == figures.times_ms.size()) {
    std::vector<double> transport_ms, daemon_ms;
    for (size_t i = 0; i < figures.times_ms.size(); ++i) {
      transport_ms.push_back(figures.times_ms[i] - server_ms[i]);
      daemon_ms.push_back(server_ms[i] - figures.solve_ms[i]);
    }
    state.counters["transport_p50_ms"] = Percentile(transport_ms, 0.50);
    state.counters["daemon_p50_ms"] = Percentile(daemon_ms, 0.50);
    state.counters["daemon_p99_ms"] = Percentile(daemon_ms, 0.99);
  } else {
    state.counters["log_lines_missing"] =
        static_cast<double>(figures.times_ms.size()) - static_cast<double>(server_ms.size());
  }
}

// ---- BM_DdsStep --------------------------------------------------------------

// The same loop with each step a DDS round trip (drc_state -> drc_control)
// to the same drcd; resets go over HTTP, untimed.
void BM_DdsStep(benchmark::State& state, const std::string& name, Store store) {
  StatusOr<std::unique_ptr<StepBench>> bench = PrepareStepBench(name, store);
  if (!bench.ok()) return state.SkipWithError(bench.status().ToString().c_str());
  const Problem& problem = (*bench)->problem;
  Client& client = *(*bench)->client;
  const std::string& path = (*bench)->path;
  const std::string id = path.substr(path.rfind('/') + 1);
  StatusOr<std::unique_ptr<dds_client::DdsControlClient>> dds = dds_client::DdsControlClient::Connect(kDdsDomain, "");
  if (!dds.ok()) return state.SkipWithError(dds.status().ToString().c_str());
  if (Status found = (*dds)->WaitForServer(std::chrono::seconds(30)); !found.ok()) {
    return state.SkipWithError(found.ToString().c_str());
  }
  std::uint64_t seq = 0;
  LoopFigures figures;
  const Status looped = StepLoop(
      state, problem, *(*bench)->twin,
      [&](const Eigen::VectorXd& x) -> StatusOr<RemoteStep> {
        StatusOr<dds_client::ControlExchange> exchange = (*dds)->Exchange(
            id, ++seq, api::Vector(x.data(), x.data() + x.size()), std::chrono::seconds(2), std::chrono::seconds(60));
        if (!exchange.ok()) return exchange.status();
        const api::dds::ControlActionValues& action = exchange->action;
        if (action.u.empty()) return Status(StatusCode::kInternal, "drcd answered " + action.status + ": " + action.error_message);
        return RemoteStep{ToVector(json(action.u)), action.status, action.solve_time_ms, exchange->attempts};
      },
      [&] { return client.Post(path + "/reset", problem.reset_body, 200).status(); }, &figures);
  if (!looped.ok()) return state.SkipWithError(looped.ToString().c_str());
  if (Status deleted = client.Delete(path); !deleted.ok()) return state.SkipWithError(deleted.ToString().c_str());
  ReportLoop(state, figures);
  state.counters["republished"] = figures.republished;
}

// ---- BM_Throughput -----------------------------------------------------------

constexpr int kStepsPerClient = 2 * kLoopSteps;
constexpr int kTightensPerClient = 50;

enum class Workload { kStep, kTighten };

// What one client thread did; read by the main thread after join.
struct ClientResult {
  Status status;
  std::vector<double> times_ms;
  int requests = 0;
};

void StepClient(const DrcdProcess& drcd, const Problem& problem, const std::string& path, std::latch& go,
                ClientResult* result) {
  Client client(drcd);
  Eigen::VectorXd x = problem.x0;
  go.arrive_and_wait();
  for (int s = 0; s < kStepsPerClient; ++s) {
    if (s > 0 && s % kLoopSteps == 0) {
      const auto start = Clock::now();
      StatusOr<json> reset = client.Post(path + "/reset", problem.reset_body, 200);
      if (!reset.ok()) {
        result->status = reset.status();
        return;
      }
      result->times_ms.push_back(MillisecondsSince(start));
      ++result->requests;
      x = problem.x0;
    }
    const auto start = Clock::now();
    StatusOr<json> step = client.Post(path + "/step", StepBody(x), 200);
    if (!step.ok()) {
      result->status = step.status();
      return;
    }
    result->times_ms.push_back(MillisecondsSince(start));
    ++result->requests;
    x = problem.plant * x + problem.B * ToVector(step->at("u"));
  }
}

void TightenClient(const DrcdProcess& drcd, const std::string& body, std::latch& go, ClientResult* result) {
  Client client(drcd);
  go.arrive_and_wait();
  for (int r = 0; r < kTightensPerClient; ++r) {
    const auto start = Clock::now();
    StatusOr<json> answer = client.Post("/v1/tighten", body, 200);
    if (!answer.ok()) {
      result->status = answer.status();
      return;
    }
    result->times_ms.push_back(MillisecondsSince(start));
    ++result->requests;
  }
}

// Busy and total jiffies of all CPUs so far (/proc/stat's "cpu" line); {0, 0}
// when unreadable.
std::pair<double, double> CpuJiffies() {
  std::ifstream stat("/proc/stat");
  std::string label;
  stat >> label;
  if (label != "cpu") return {0, 0};
  double total = 0, idle = 0, value = 0;
  for (int field = 0; field < 8 && stat >> value; ++field) {
    total += value;
    if (field == 3 || field == 4) idle += value;  // idle, iowait
  }
  return {total - idle, total};
}

// CPU seconds (user + system) of process `pid` so far; 0 when unreadable.
double ProcessCpuSeconds(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const size_t close = text.rfind(')');  // the command name may hold spaces
  if (close == std::string::npos) return 0;
  std::istringstream fields(text.substr(close + 2));
  std::string field;
  double utime = 0, stime = 0;
  for (int index = 3; fields >> field; ++index) {  // field 3 is the state
    if (index == 14) utime = std::atof(field.c_str());
    if (index == 15) {
      stime = std::atof(field.c_str());
      break;
    }
  }
  return (utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

// drcd's own CPU seconds and its live children's (the solver workers).
std::pair<double, double> DrcdCpuSeconds(pid_t pid) {
  double children = 0;
  std::error_code error;
  for (const auto& task : std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/task", error)) {
    std::ifstream list(task.path() / "children");
    for (pid_t child = 0; list >> child;) children += ProcessCpuSeconds(child);
  }
  return {ProcessCpuSeconds(pid), children};
}

void BM_Throughput(benchmark::State& state, Workload workload, const std::string& name, int clients, int workers,
                   Store store) {
  StatusOr<Problem> problem = workload == Workload::kStep ? LoadProblem(name) : Problem();
  if (!problem.ok()) return state.SkipWithError(problem.status().ToString().c_str());
  StatusOr<std::string> tighten = ReadFile(ExamplePath("tighten-kernel.json"));
  if (!tighten.ok()) return state.SkipWithError(tighten.status().ToString().c_str());
  StatusOr<DrcdProcess*> drcd = Daemon(workers, store);
  if (!drcd.ok()) return state.SkipWithError(drcd.status().ToString().c_str());

  int requests = 0;
  double seconds = 0, busy_jiffies = 0, total_jiffies = 0, daemon_cpu_s = 0, workers_cpu_s = 0;
  std::vector<double> times_ms;
  for (auto _ : state) {
    // Untimed set-up: one controller per client.
    state.PauseTiming();
    Client setup(**drcd);
    std::vector<std::string> paths;
    if (workload == Workload::kStep) {
      for (int c = 0; c < clients; ++c) {
        StatusOr<json> created = setup.Post("/v1/controllers", problem->body, 201);
        if (!created.ok()) return state.SkipWithError(created.status().ToString().c_str());
        paths.push_back("/v1/controllers/" + created->at("id").get<std::string>());
      }
    }
    std::vector<ClientResult> results(static_cast<size_t>(clients));
    std::latch go(clients + 1);
    std::vector<std::thread> threads;
    for (int c = 0; c < clients; ++c) {
      if (workload == Workload::kStep) {
        threads.emplace_back(StepClient, std::cref(**drcd), std::cref(*problem), paths[c], std::ref(go), &results[c]);
      } else {
        threads.emplace_back(TightenClient, std::cref(**drcd), std::cref(*tighten), std::ref(go), &results[c]);
      }
    }
    state.ResumeTiming();
    const auto start = Clock::now();
    const std::pair<double, double> cpu_start = CpuJiffies();
    const std::pair<double, double> drcd_start = DrcdCpuSeconds((*drcd)->pid());
    go.arrive_and_wait();
    for (std::thread& thread : threads) thread.join();
    seconds += MillisecondsSince(start) / 1000;
    const std::pair<double, double> cpu_end = CpuJiffies();
    const std::pair<double, double> drcd_end = DrcdCpuSeconds((*drcd)->pid());
    daemon_cpu_s += drcd_end.first - drcd_start.first;
    workers_cpu_s += drcd_end.second - drcd_start.second;
    busy_jiffies += cpu_end.first - cpu_start.first;
    total_jiffies += cpu_end.second - cpu_start.second;
    state.PauseTiming();
    for (const ClientResult& result : results) {
      if (!result.status.ok()) return state.SkipWithError(result.status.ToString().c_str());
      requests += result.requests;
      times_ms.insert(times_ms.end(), result.times_ms.begin(), result.times_ms.end());
    }
    for (const std::string& path : paths) {
      if (Status deleted = setup.Delete(path); !deleted.ok()) return state.SkipWithError(deleted.ToString().c_str());
    }
    state.ResumeTiming();
  }
  state.counters["req_per_s"] = seconds > 0 ? requests / seconds : 0;
  // How much of the machine was busy meanwhile (everyone's processes, this
  // benchmark and drcd included): near 1 means the cores, not drcd, were
  // the limit.
  state.counters["machine_busy"] = total_jiffies > 0 ? busy_jiffies / total_jiffies : 0;
  // CPU per request: drcd's HTTP/store threads, and its solver workers
  // (clock-tick resolution, 10 ms, summed over the whole run).
  state.counters["drcd_cpu_ms_per_req"] = requests > 0 ? 1000 * daemon_cpu_s / requests : 0;
  state.counters["workers_cpu_ms_per_req"] = requests > 0 ? 1000 * workers_cpu_s / requests : 0;
  state.counters["requests"] = requests;
  state.counters["p50_ms"] = Percentile(times_ms, 0.50);
  state.counters["p99_ms"] = Percentile(times_ms, 0.99);
}

void RegisterAll() {
  for (const char* name : {"pexp", "pbox"}) {
    benchmark::RegisterBenchmark((std::string("BM_InProcessStep/") + name).c_str(), BM_InProcessStep,
                                 std::string(name))
        ->Unit(benchmark::kMillisecond)
        ->Iterations(kStepIterations);
  }
  for (Store store : {Store::kDisk, Store::kShm}) {
    for (const char* name : {"pexp", "pbox"}) {
      benchmark::RegisterBenchmark((std::string("BM_HttpStep/") + name + "/" + StoreName(store)).c_str(),
                                   BM_HttpStep, std::string(name), store)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime()
          ->Iterations(kStepIterations);
      benchmark::RegisterBenchmark((std::string("BM_DdsStep/") + name + "/" + StoreName(store)).c_str(),
                                   BM_DdsStep, std::string(name), store)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime()
          ->Iterations(kStepIterations);
    }
  }
  struct Case {
    Workload workload;
    const char* problem;  // for steps
    int clients;
    Store store;
  };
  for (const Case& c : {Case{Workload::kStep, "pbox", 4, Store::kDisk}, Case{Workload::kStep, "pbox", 4, Store::kShm},
                        Case{Workload::kStep, "pbox", 2, Store::kDisk}, Case{Workload::kStep, "pexp", 4, Store::kDisk},
                        Case{Workload::kTighten, "", 4, Store::kDisk}}) {
    for (int workers : {1, 2}) {
      const std::string what =
          (c.workload == Workload::kStep ? std::string("step_") + c.problem : std::string("tighten")) + "/clients:" +
          std::to_string(c.clients) + "/workers:" + std::to_string(workers) +
          (c.workload == Workload::kStep ? std::string("/") + StoreName(c.store) : "");
      benchmark::RegisterBenchmark(("BM_Throughput/" + what).c_str(), BM_Throughput, c.workload,
                                   std::string(c.problem), c.clients, workers, c.store)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime()
          ->Iterations(std::string(c.problem) == "pexp" ? 2 : 5);  // P-exp: ~10 s a round
    }
  }
}

}  // namespace
}  // namespace drc::bench

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  drc::bench::RegisterAll();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  const drc::Status stopped = drc::bench::StopDaemon();
  if (!stopped.ok()) {
    std::fprintf(stderr, "http_benchmark: stopping drcd: %s\n", stopped.ToString().c_str());
    return 1;
  }
  return 0;
}
