// BM_InProcessStep, BM_HttpStep and BM_DdsStep: one controller's closed
// loop in this process, over HTTP and over DDS (see http_benchmark.cc).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <sstream>
#include <string>
#include <vector>

#include "api/model.h"
#include "bench/http_bench_fixture.h"
#include "clients/dds/dds_control_client.h"
#include "common/percentile.h"

namespace drc::bench {
namespace {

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
  StatusOr<std::unique_ptr<dds_client::DdsControlClient>> dds = dds_client::DdsControlClient::Connect(static_cast<std::uint32_t>(DdsDomain()), "");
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

}  // namespace

void RegisterStepBenchmarks() {
  for (const char* name : {"pexp", "pbox"}) {
    benchmark::RegisterBenchmark((std::string("BM_InProcessStep/") + name).c_str(), BM_InProcessStep,
                                 std::string(name))
        ->Unit(benchmark::kMillisecond)
        ->Iterations(kStepIterations);
  }
  for (Store store : {Store::kPower, Store::kProcess, Store::kShm, Store::kPostgresPower, Store::kPostgresProcess}) {
    // Without a server to talk to, the PostgreSQL variants are not listed.
    if (IsPostgres(store) && BenchPostgresUrl().empty()) continue;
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
}

}  // namespace drc::bench
