// BM_Throughput: several clients against one drcd (see http_benchmark.cc).
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <latch>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench/http_bench_fixture.h"
#include "common/percentile.h"

namespace drc::bench {
namespace {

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

}  // namespace

void RegisterThroughputBenchmarks() {
  struct Case {
    Workload workload;
    const char* problem;  // for steps
    int clients;
    Store store;
  };
  for (const Case& c : {Case{Workload::kStep, "pbox", 4, Store::kPower}, Case{Workload::kStep, "pbox", 4, Store::kProcess},
                        Case{Workload::kStep, "pbox", 2, Store::kPower}, Case{Workload::kStep, "pexp", 4, Store::kPower},
                        Case{Workload::kStep, "pexp", 4, Store::kProcess},
                        Case{Workload::kStep, "pexp-kernel", 4, Store::kProcess},
                        Case{Workload::kTighten, "", 4, Store::kPower}}) {
    for (int workers : {1, 2}) {
      const std::string what =
          (c.workload == Workload::kStep ? std::string("step_") + c.problem : std::string("tighten")) + "/clients:" +
          std::to_string(c.clients) + "/workers:" + std::to_string(workers) +
          (c.workload == Workload::kStep ? std::string("/") + StoreName(c.store) : "");
      benchmark::RegisterBenchmark(("BM_Throughput/" + what).c_str(), BM_Throughput, c.workload,
                                   std::string(c.problem), c.clients, workers, c.store)
          ->Unit(benchmark::kMillisecond)
          ->UseRealTime()
          ->Iterations(std::string(c.problem) == "pbox" || c.workload == Workload::kTighten ? 5 : 2);
    }
  }
}

}  // namespace drc::bench
