#pragma once

// Closed-loop experiments of drcd: accepted at once (202), run in chunks of
// one run each as batch jobs behind interactive work. Runs are claimed from
// the store (Store::ClaimExperimentRun), so every replica on one store
// runs any experiment's runs, none twice; every finished run is recorded
// in the store, so that a drcd that dies loses only the runs it was
// running (another replica, or itself after a restart, repeats them). The
// runner that records the last run aggregates every recorded run, by run
// index, into the result, which therefore does not depend on how many
// replicas ran it; the partial result is written at most once a second.
//
// Two chunks (two runs) are in flight at once, one per worker, only while
// no interactive job has been submitted for a while (by default
// kQuietBeforeSecondChunk) and
// both workers are alive; otherwise one: a control loop stepping its
// controllers then always finds a worker no experiment holds, and a step
// that arrives during a pair waits at most for one run (and the next pair
// waits for the quiet again).

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "server/daemon/job_runner.h"
#include "server/daemon/quota.h"
#include "server/store/store.h"
#include "common/status.h"

namespace drc::daemon {

/// How long interactive work must have been quiet before an experiment
/// takes the second worker too.
inline constexpr std::chrono::milliseconds kQuietBeforeSecondChunk{1000};

/// The experiment endpoints and the thread that runs them. Thread-safe;
/// `store` and `runner` must outlive it.
class ExperimentRunner {
 public:
  /// `run_quota` limits the runs not yet finished of an owner's live
  /// experiments (0: no limit); `quiet_before_second_chunk` (>= 0) is how
  /// long interactive work must have been quiet before a second chunk runs.
  ExperimentRunner(store::Store& store, JobRunner& runner, Quota run_quota = {},
                   std::chrono::milliseconds quiet_before_second_chunk = kQuietBeforeSecondChunk);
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
  /// What RunClaimedChunks did.
  enum class ChunkOutcome {
    kNothingClaimed,  ///< no run was waiting
    kNotRecorded,     ///< runs were claimed, none recorded (pool or store unavailable, stopping)
    kRecorded,        ///< at least one run recorded (or an experiment ended)
  };
  /// Claims one run (two when the pool is quiet) and runs them.
  ChunkOutcome RunClaimedChunks();
  /// Records a chunk's reply through its claim, finishing the experiment
  /// when it was the last run; true when a run was recorded.
  bool RecordChunk(store::ExperimentRunClaim& claim, const StatusOr<nlohmann::json>& reply);
  /// The result JSON over every recorded run of experiment `id`.
  StatusOr<std::string> AggregateRecordedRuns(const std::string& id);
  /// Ends `record` as done with the aggregate of its recorded runs.
  void FinishFromRecordedRuns(const store::ExperimentRecord& record);
  /// Finishes live experiments whose every run is recorded.
  void FinishCompletedExperiments();
  /// Cancels the chunks in flight (Cancel, Stop).
  void CancelCurrentJobs();

  store::Store& store_;
  JobRunner& runner_;
  const Quota run_quota_;
  const std::chrono::milliseconds quiet_before_second_chunk_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool work_arrived_ = false;        // an experiment was created here since the last claim
  std::string current_ids_[2];       // the experiments of the chunks in flight
  std::chrono::steady_clock::time_point last_progress_;  // the runner thread's own
  std::atomic<std::uint64_t> current_jobs_[2] = {0, 0};  // pool ids of the chunks in flight, 0: none
  bool stopping_ = false;
  std::thread thread_;
};

/// The Experiment JSON of a stored record.
StatusOr<nlohmann::json> ExperimentJson(const store::ExperimentRecord& record);

}  // namespace drc::daemon
