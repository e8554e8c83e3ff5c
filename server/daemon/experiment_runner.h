#pragma once

// Closed-loop experiments of drcd: accepted at once (202), run in chunks of
// one run each as batch jobs behind interactive work, every finished run
// recorded in the store with the partial result, so that a restarted drcd
// resumes an interrupted experiment where it stopped. One chunk is in
// flight at a time: with two workers, a controller's step always finds a
// worker that no experiment holds.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <set>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "server/daemon/job_runner.h"
#include "server/daemon/quota.h"
#include "server/store/store.h"
#include "common/status.h"

namespace drc::daemon {

/// The experiment endpoints and the thread that runs them. Thread-safe;
/// `store` and `runner` must outlive it.
class ExperimentRunner {
 public:
  /// `run_quota` limits the runs not yet finished of an owner's live
  /// experiments (0: no limit).
  ExperimentRunner(store::Store& store, JobRunner& runner, Quota run_quota = {});
  /// Stops the thread (see Stop).
  ~ExperimentRunner();
  ExperimentRunner(const ExperimentRunner&) = delete;
  ExperimentRunner& operator=(const ExperimentRunner&) = delete;

  /// Requeues the experiments a previous drcd left queued or running, then
  /// starts the runner thread.
  Status Start();
  /// Stops taking chunks, cancels the running one and joins the thread.
  /// Live experiments stay live in the store and resume at the next Start.
  void Stop();

  /// POST /v1/experiments: validates on a worker (no run is computed),
  /// stores the experiment queued and returns its Experiment JSON. Past the
  /// run quota: kInvalidArgument at /runs when `runs` alone exceeds it,
  /// kQuotaExceeded at /runs when the owner's queued runs plus `runs` do
  /// (checked before the worker runs, and again in the storing transaction).
  StatusOr<nlohmann::json> Create(const std::string& owner, const nlohmann::json& request,
                                  std::chrono::steady_clock::time_point deadline);
  /// GET /v1/experiments/{id}, with the partial result while running.
  StatusOr<nlohmann::json> Get(const std::string& owner, const std::string& id);
  /// GET /v1/experiments.
  StatusOr<nlohmann::json> List(const std::string& owner);
  /// DELETE /v1/experiments/{id}: cancels a live experiment (its runs and
  /// partial result stay) and returns it.
  StatusOr<nlohmann::json> Cancel(const std::string& owner, const std::string& id);

 private:
  void RunLoop();
  /// Runs the missing runs of `record` one chunk at a time.
  void RunExperiment(const store::ExperimentRecord& record);

  store::Store& store_;
  JobRunner& runner_;
  const Quota run_quota_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<store::ExperimentRecord> queue_;
  std::set<std::string> cancelled_;
  std::string current_id_;
  std::atomic<std::uint64_t> current_job_{0};
  bool stopping_ = false;
  std::thread thread_;
};

/// The Experiment JSON of a stored record.
StatusOr<nlohmann::json> ExperimentJson(const store::ExperimentRecord& record);

}  // namespace drc::daemon
