// The hostile-request suite: a real drcd on 127.0.0.1:0 (a child
// process, bench/drcd_process.h) gets every case of tests/hostile/hostile_cases.h,
// one at a time, each on a fresh connection with a deadline; then eight
// 8 MB bodies at once while /healthz is probed. Required: every case obeys
// its rule (4xx problem+json naming the field for a mistake, 2xx for valid
// input, never a 5xx, never a hang), drcd alive at the end, no request
// costing memory out of proportion to its size, and drcd's resident memory
// back near its baseline.
//
// Memory tolerances (VmRSS of drcd itself, /proc/PID/status; the solves run
// in the worker processes, which have their own limit, --worker-memory-mb):
//   - after everything, RSS <= baseline + 64 MiB: one body-sized buffer
//     (8 MiB, --max-body-bytes) per HTTP thread (8) may stay cached in
//     malloc's arenas; more than that is memory kept from finished requests
//     (an earlier drcd kept 2.6 GB after eight 8 MB bodies);
//   - while one case runs, RSS <= RSS before it + max(64 MiB, 32 x its size): a
//     parsed JSON document is several times its text, 32x is a generous
//     "small multiple" (an earlier drcd took about 50x for 8 MB of
//     one-column scenario rows);
//   - during the eight concurrent 8 MB bodies, RSS <= baseline + 1 GiB
//     (16 x the 64 MB in flight; an earlier drcd peaked at 2.9 GB).
//
//   ./build/tests/hostile_requests_test            (about a minute)
//   HOSTILE_FILTER=wrong-type ./build/tests/hostile_requests_test   (one group)
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "bench/drcd_process.h"
#include "tests/hostile/hostile_cases.h"
#include "tests/hostile/hostile_checks.h"
#include "tests/hostile/hostile_mutations.h"

namespace drc::hostile {
namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr long long kMiB = 1 << 20;
constexpr long long kFinalRssToleranceBytes = 64 * kMiB;
constexpr long long kCaseRssFloorBytes = 64 * kMiB;
constexpr long long kCaseRssPerRequestByte = 32;
constexpr long long kConcurrentRssToleranceBytes = 1024 * kMiB;
constexpr int kConcurrentBodies = 8;

// VmRSS of `pid` in bytes, 0 when it cannot be read.
long long ResidentBytes(pid_t pid) {
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::atoll(line.c_str() + 6) * 1024;
  }
  return 0;
}

// Polls drcd's RSS every 5 ms on its own thread; the peak since the last Reset.
class RssSampler {
 public:
  explicit RssSampler(pid_t pid) : pid_(pid), thread_([this] { Run(); }) {}
  ~RssSampler() {
    stop_ = true;
    thread_.join();
  }
  void Reset() { peak_ = ResidentBytes(pid_); }
  long long Peak() const { return peak_; }

 private:
  void Run() {
    while (!stop_) {
      const long long now = ResidentBytes(pid_);
      long long seen = peak_.load();
      while (now > seen && !peak_.compare_exchange_weak(seen, now)) {
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  pid_t pid_;
  std::atomic<bool> stop_{false};
  std::atomic<long long> peak_{0};
  std::thread thread_;
};

std::string Mib(long long bytes) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.1f MiB", static_cast<double>(bytes) / static_cast<double>(kMiB));
  return text;
}

// Deletes what a 201/202 created (controllers, experiments: an experiment's
// DELETE cancels it), so that the run neither fills the store nor keeps the
// workers busy with accepted experiments.
void DeleteCreated(int port, const RawResponse& response) {
  if (response.status != 201 && response.status != 202) return;
  const std::optional<std::string> location = response.Header("Location");
  if (!location || location->rfind("/v1/", 0) != 0) return;
  (void)SendRaw(port, BuildRequest("DELETE", *location, {}, ""), std::chrono::seconds(10));
}

TEST(HostileRequests, EveryCaseObeysItsRuleAndDrcdKeepsItsMemory) {
  const Clock::time_point started = Clock::now();
  bench::DrcdProcessOptions options;
  options.executable = DRC_DRCD_PATH;
  options.workers = 2;
  options.extra_arguments = {"--dds", "off"};
  StatusOr<std::unique_ptr<bench::DrcdProcess>> started_drcd = bench::DrcdProcess::Start(options);
  ASSERT_TRUE(started_drcd.ok()) << started_drcd.status().message();
  bench::DrcdProcess& drcd = **started_drcd;
  const int port = drcd.port();
  const auto deadline = std::chrono::seconds(15);

  // The controller the step and reset cases act on.
  CaseContext context;
  context.examples_dir = DRC_EXAMPLES_DIR;
  std::ifstream pexp_file(context.examples_dir + "/controller-pexp.json");
  const std::string pexp((std::istreambuf_iterator<char>(pexp_file)), std::istreambuf_iterator<char>());
  RawResponse created = SendRaw(port, JsonPost("/v1/controllers", pexp), deadline);
  ASSERT_EQ(created.status, 201) << created.transport.ToString() << created.body;
  context.controller_id = ParseBody(created).value("id", "");
  ASSERT_FALSE(context.controller_id.empty()) << created.body;

  // Warm-up: every example is valid and answered 2xx (twice, so that the
  // allocator, SQLite's cache and the workers reach their steady state
  // before the baseline is taken).
  const StatusOr<std::vector<ExampleRequest>> examples = LoadExampleRequests(context);
  ASSERT_TRUE(examples.ok()) << examples.status().ToString();
  for (int round = 0; round < 2; ++round) {
    for (const ExampleRequest& example : *examples) {
      RawResponse response = SendRaw(port, JsonPost(example.route, example.body.dump()), deadline);
      const Status success = CheckSuccess(response);
      ASSERT_TRUE(success.ok()) << "the valid example " << example.name << ": " << success.ToString();
      DeleteCreated(port, response);
    }
  }
  const long long baseline = ResidentBytes(drcd.pid());
  ASSERT_GT(baseline, 0) << "cannot read /proc/" << drcd.pid() << "/status";

  StatusOr<std::vector<HostileCase>> built = BuildHostileCases(context);
  ASSERT_TRUE(built.ok()) << built.status().ToString();
  std::vector<HostileCase> cases = std::move(*built);
  ASSERT_FALSE(cases.empty());
  const char* filter = std::getenv("HOSTILE_FILTER");
  if (filter != nullptr && *filter != '\0') {
    std::erase_if(cases, [filter](const HostileCase& c) {
      return c.group != filter && c.name.find(filter) == std::string::npos;
    });
  }

  RssSampler sampler(drcd.pid());
  std::map<std::string, int> per_group;
  std::map<std::string, double> seconds_per_group;
  int answered_2xx = 0, answered_4xx = 0, answered_5xx = 0, unanswered = 0, failed = 0;
  long long peak = baseline;
  std::string peak_case;
  for (const HostileCase& hostile : cases) {
    const long long before_case = ResidentBytes(drcd.pid());
    sampler.Reset();
    RawResponse response = SendRaw(port, hostile.request, hostile.deadline);
    const long long case_peak = sampler.Peak();
    if (case_peak > peak) {
      peak = case_peak;
      peak_case = hostile.name;
    }
    per_group[hostile.group]++;
    seconds_per_group[hostile.group] += response.seconds;
    if (!response.transport.ok()) {
      ++unanswered;
    } else if (response.status >= 500) {
      ++answered_5xx;
    } else if (response.status >= 400) {
      ++answered_4xx;
    } else if (response.status >= 200 && response.status < 300) {
      ++answered_2xx;
    }
    Status failure = hostile.check(response);
    const long long allowed_growth =
        std::max(kCaseRssFloorBytes, kCaseRssPerRequestByte * static_cast<long long>(hostile.request.size()));
    if (failure.ok() && case_peak - before_case > allowed_growth) {
      failure = Broken("drcd's RSS rose from " + Mib(before_case) + " to " + Mib(case_peak) + " (allowed +" +
                       Mib(allowed_growth) + " for a request of " + std::to_string(hostile.request.size()) + " bytes)");
    }
    if (!failure.ok()) {
      ++failed;
      ADD_FAILURE() << "[" << hostile.group << "] " << hostile.name << ": " << failure.ToString();
    }
    DeleteCreated(port, response);
    if (!drcd.Running()) {
      ADD_FAILURE() << "drcd died during " << hostile.name << "; its log:\n" << drcd.ReadLog(4000);
      return;
    }
  }

  // Eight 8 MB bodies at once, while /healthz must keep answering.
  int concurrent_failed = 0, probes = 0, probes_answered = 0;
  long long concurrent_peak = baseline;
  if (filter == nullptr || *filter == '\0' || std::string("concurrent").find(filter) != std::string::npos) {
    const HostileCase* big = nullptr;
    for (const HostileCase& hostile : cases) {
      if (hostile.name.find("2e6 one-column") != std::string::npos) big = &hostile;
    }
    if (big != nullptr) {
      sampler.Reset();
      std::vector<Status> failures(kConcurrentBodies);
      std::vector<std::thread> senders;
      std::atomic<int> running{kConcurrentBodies};
      for (int i = 0; i < kConcurrentBodies; ++i) {
        senders.emplace_back([&, i] {
          RawResponse response = SendRaw(port, big->request, big->deadline);
          failures[i] = big->check(response);
          --running;
        });
      }
      while (running > 0) {
        ++probes;
        RawResponse health = SendRaw(port, BuildRequest("GET", "/healthz", {}, ""), std::chrono::seconds(2));
        if (health.transport.ok() && health.status == 200) ++probes_answered;
        std::this_thread::sleep_for(std::chrono::milliseconds(250));
      }
      for (std::thread& sender : senders) sender.join();
      concurrent_peak = sampler.Peak();
      for (int i = 0; i < kConcurrentBodies; ++i) {
        if (failures[i].ok()) continue;
        ++concurrent_failed;
        ADD_FAILURE() << "[concurrent] body " << i << " of " << kConcurrentBodies << ": " << failures[i].ToString();
      }
      EXPECT_EQ(probes_answered, probes) << "/healthz answered " << probes_answered << " of " << probes
                                         << " probes (2 s each) while " << kConcurrentBodies
                                         << " 8 MB bodies were in flight";
      EXPECT_LE(concurrent_peak - baseline, kConcurrentRssToleranceBytes)
          << "drcd's RSS peaked at " << Mib(concurrent_peak) << " with " << kConcurrentBodies
          << " 8 MB bodies in flight (baseline " << Mib(baseline) << ")";
    }
  }

  // Memory given back: what the allocator returns after a pause.
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const long long after = ResidentBytes(drcd.pid());
  RawResponse health = SendRaw(port, BuildRequest("GET", "/healthz", {}, ""), std::chrono::seconds(5));
  EXPECT_TRUE(drcd.Running()) << "drcd is not running at the end";
  EXPECT_EQ(health.status, 200) << "/healthz at the end: " << health.transport.ToString() << health.body;
  EXPECT_LE(after - baseline, kFinalRssToleranceBytes)
      << "drcd's RSS is " << Mib(after) << " after the run, baseline " << Mib(baseline);

  const double seconds = std::chrono::duration<double>(Clock::now() - started).count();
  std::string groups;
  for (const auto& [group, count] : per_group) {
    groups += " " + group + "=" + std::to_string(count) + "/" +
              std::to_string(static_cast<int>(seconds_per_group[group] + 0.5)) + "s";
  }
  std::printf(
      "hostile requests: %zu cases (group=cases/seconds: %s), %d 2xx, %d 4xx, %d 5xx, %d unanswered, %d failed; "
      "concurrent %d x 8 MB: %d failed, /healthz %d/%d; RSS baseline %s, peak %s (%s), "
      "concurrent peak %s, after %s; %.1f s\n",
      cases.size(), groups.substr(1).c_str(), answered_2xx, answered_4xx, answered_5xx, unanswered, failed,
      kConcurrentBodies, concurrent_failed, probes_answered, probes, Mib(baseline).c_str(), Mib(peak).c_str(),
      peak_case.c_str(), Mib(concurrent_peak).c_str(), Mib(after).c_str(), seconds);
  std::fflush(stdout);
}

}  // namespace
}  // namespace drc::hostile
