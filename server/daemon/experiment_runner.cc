#include "server/daemon/experiment_runner.h"

#include <optional>
#include <thread>
#include <vector>

#include "api/controller_codec.h"
#include "api/json_codec.h"
#include "operations/controller_operations.h"
#include "server/http/problem.h"

namespace drc::daemon {
namespace {

// A run as the store holds it (its JSON), decoded.
StatusOr<api::ClosedLoopRunModel> DecodeStoredRun(const std::string& run_json) {
  StatusOr<nlohmann::json> value = drc::ParseJson(run_json, run_json.size() + 1);
  if (!value.ok()) return value.status();
  return api::DecodeClosedLoopRun(*value);
}

// The result JSON over `runs`; empty when there are none.
StatusOr<std::string> Aggregate(const std::vector<api::ClosedLoopRunModel>& runs) {
  if (runs.empty()) return std::string();
  StatusOr<api::ClosedLoopResultModel> result = operations::AggregateClosedLoopRuns(runs);
  if (!result.ok()) return result.status();
  return api::Encode(*result).dump();
}

// A chunk is one run: a Kernel DRC run of 20 steps takes seconds, so a
// worker is never held for long, and this is how long one may take.
constexpr auto kChunkDeadline = std::chrono::minutes(10);

// How often an idle runner asks the store for runs (those of experiments
// created at another replica) and how often a partial result is written.
constexpr auto kClaimPollInterval = std::chrono::milliseconds(500);
constexpr auto kProgressInterval = std::chrono::seconds(1);
// How often a busy runner looks for experiments with every run recorded.
constexpr auto kFinishCheckInterval = std::chrono::seconds(5);

std::string ProblemText(const Status& status) { return http::ProblemFromStatus(status).body; }

// A refusal for the run quota: over it (429), or one experiment larger
// than the whole quota (422 at /runs).
bool IsQuotaRefusal(const Status& status) {
  return status.code() == StatusCode::kQuotaExceeded ||
         (status.code() == StatusCode::kInvalidArgument && status.field() == "/runs");
}

}  // namespace

StatusOr<nlohmann::json> ExperimentJson(const store::ExperimentRecord& record) {
  nlohmann::json view = {{"id", record.id},
                         {"status", store::ExperimentStatusName(record.status)},
                         {"progress", record.runs_total == 0 ? 1.0
                                                             : static_cast<double>(record.runs_done) /
                                                                   static_cast<double>(record.runs_total)},
                         {"runs", record.runs_total},
                         {"runs_done", record.runs_done}};
  StatusOr<nlohmann::json> spec = drc::ParseJson(record.spec_json, record.spec_json.size() + 1);
  if (!spec.ok()) return Status(StatusCode::kInternal, "corrupt stored experiment " + record.id);
  view["steps"] = spec->value("steps", 1);
  if (!record.result_json.empty()) {
    StatusOr<nlohmann::json> result = drc::ParseJson(record.result_json, record.result_json.size() + 1);
    if (!result.ok()) return Status(StatusCode::kInternal, "corrupt stored result of experiment " + record.id);
    view["result"] = *result;
  }
  if (!record.error.empty()) {
    StatusOr<nlohmann::json> error = drc::ParseJson(record.error, record.error.size() + 1);
    if (!error.ok()) return Status(StatusCode::kInternal, "corrupt stored error of experiment " + record.id);
    view["error"] = *error;
  }
  return view;
}

ExperimentRunner::ExperimentRunner(store::Store& store, JobRunner& runner, Quota run_quota,
                                   std::chrono::milliseconds quiet_before_second_chunk)
    : store_(store),
      runner_(runner),
      run_quota_(std::move(run_quota)),
      quiet_before_second_chunk_(quiet_before_second_chunk) {}

ExperimentRunner::~ExperimentRunner() { Stop(); }

Status ExperimentRunner::Start() {
  // A store that cannot be read now would fail the first claim the same
  // way; asked here so that drcd does not start on one.
  StatusOr<std::vector<store::ExperimentRecord>> interrupted = store_.InterruptedExperiments();
  if (!interrupted.ok()) return interrupted.status();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = false;
  }
  thread_ = std::thread([this] { RunLoop(); });
  return Status();
}

void ExperimentRunner::Stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_ && !thread_.joinable()) return;
    stopping_ = true;
  }
  wake_.notify_all();
  CancelCurrentJobs();
  if (thread_.joinable()) thread_.join();
}

void ExperimentRunner::CancelCurrentJobs() {
  for (std::atomic<std::uint64_t>& job : current_jobs_) {
    if (const std::uint64_t id = job.load(); id != 0) runner_.Cancel(id);
  }
}

StatusOr<nlohmann::json> ExperimentRunner::Create(const std::string& owner, const nlohmann::json& request,
                                                  std::chrono::steady_clock::time_point deadline) {
  StatusOr<api::ExperimentCreateRequest> decoded = api::DecodeExperimentCreateRequest(request);
  if (!decoded.ok()) return decoded.status();
  // Checked before the worker's validation; the store checks again.
  if (Status quota = store_.CheckExperimentRunQuota(owner, decoded->runs, run_quota_.limit); !quota.ok()) {
    return IsQuotaRefusal(quota) ? run_quota_.Rejected(quota) : quota;
  }
  // Build its controller once on a worker so that a bad system or
  // constraint is a 422 now rather than a failed experiment later; the
  // experiment's own fields are the controller body plus these three.
  nlohmann::json controller = request;
  for (const char* field : {"plant", "runs", "steps"}) controller.erase(field);
  StatusOr<nlohmann::json> checked = runner_.Run({{"op", "controller.create"}, {"request", controller}},
                                                 {pool::JobPriority::kInteractive, deadline, ""});
  if (!checked.ok()) return checked.status();
  StatusOr<store::ExperimentRecord> record =
      store_.CreateExperiment(owner, request.dump(), decoded->runs, run_quota_.limit);
  if (!record.ok()) return IsQuotaRefusal(record.status()) ? run_quota_.Rejected(record.status()) : record.status();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    work_arrived_ = true;
  }
  wake_.notify_all();
  return ExperimentJson(*record);
}

StatusOr<nlohmann::json> ExperimentRunner::Get(const std::string& owner, const std::string& id) {
  StatusOr<store::ExperimentRecord> record = store_.GetExperiment(id, owner);
  if (!record.ok()) return record.status();
  return ExperimentJson(*record);
}

StatusOr<nlohmann::json> ExperimentRunner::List(const std::string& owner) {
  StatusOr<std::vector<store::ExperimentRecord>> records = store_.ListExperiments(owner);
  if (!records.ok()) return records.status();
  nlohmann::json experiments = nlohmann::json::array();
  for (const store::ExperimentRecord& record : *records) {
    StatusOr<nlohmann::json> view = ExperimentJson(record);
    if (!view.ok()) return view.status();
    experiments.push_back(*view);
  }
  return nlohmann::json{{"experiments", experiments}};
}

StatusOr<nlohmann::json> ExperimentRunner::Cancel(const std::string& owner, const std::string& id) {
  StatusOr<store::ExperimentRecord> record = store_.CancelExperiment(id, owner);
  if (!record.ok()) return record.status();
  {
    // Only the chunks of this experiment: the other one in flight may be
    // another experiment's run.
    std::lock_guard<std::mutex> lock(mutex_);
    for (int i = 0; i < 2; ++i) {
      if (current_ids_[i] != id) continue;
      if (const std::uint64_t job = current_jobs_[i].load(); job != 0) runner_.Cancel(job);
    }
  }
  return ExperimentJson(*record);
}

void ExperimentRunner::RunLoop() {
  auto last_finish_check = std::chrono::steady_clock::now();
  for (;;) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_) return;
      work_arrived_ = false;
    }
    const ChunkOutcome outcome = RunClaimedChunks();
    // Experiments whose every run is recorded but which nobody finished
    // are finished when there is nothing to claim, and at least every few
    // seconds under steady load.
    const auto now = std::chrono::steady_clock::now();
    if (outcome == ChunkOutcome::kNothingClaimed || now - last_finish_check >= kFinishCheckInterval) {
      last_finish_check = now;
      FinishCompletedExperiments();
    }
    if (outcome == ChunkOutcome::kRecorded) continue;
    // Nothing to claim, or a claim whose run could not be computed or
    // recorded (the pool or the store unavailable): wait before the next.
    // Experiments created here wake this thread at once, those created by
    // another replica on the store are found at the next poll.
    std::unique_lock<std::mutex> lock(mutex_);
    if (stopping_) return;
    wake_.wait_for(lock, kClaimPollInterval, [this] { return stopping_ || work_arrived_; });
  }
}

ExperimentRunner::ChunkOutcome ExperimentRunner::RunClaimedChunks() {
  StatusOr<std::unique_ptr<store::ExperimentRunClaim>> first = store_.ClaimExperimentRun();
  if (!first.ok()) return ChunkOutcome::kNotRecorded;
  if (*first == nullptr) return ChunkOutcome::kNothingClaimed;
  std::unique_ptr<store::ExperimentRunClaim> claims[2] = {std::move(*first), nullptr};
  const bool quiet = runner_.Stats().workers_alive >= 2 &&
                     std::chrono::steady_clock::now() - runner_.LastInteractiveSubmit() >= quiet_before_second_chunk_;
  if (quiet) {
    StatusOr<std::unique_ptr<store::ExperimentRunClaim>> second = store_.ClaimExperimentRun();
    if (second.ok()) claims[1] = std::move(*second);
  }
  const std::size_t count = claims[1] != nullptr ? 2 : 1;
  StatusOr<nlohmann::json> requests[2] = {Status(StatusCode::kInternal, "unset"),
                                          Status(StatusCode::kInternal, "unset")};
  for (std::size_t i = 0; i < count; ++i) {
    const std::string& spec = claims[i]->experiment().spec_json;
    requests[i] = drc::ParseJson(spec, spec.size() + 1);
    if (!requests[i].ok()) {
      (void)store_.FinishExperiment(claims[i]->experiment().id, store::ExperimentStatus::kFailed,
                                    claims[i]->experiment().result_json,
                                    ProblemText(Status(StatusCode::kInternal, "corrupt stored request")));
      return ChunkOutcome::kRecorded;  // the experiment ended: nothing to wait for
    }
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_) return ChunkOutcome::kNotRecorded;  // the claims go back: the runs stay for the next start
    for (std::size_t i = 0; i < 2; ++i) current_ids_[i] = i < count ? claims[i]->experiment().id : std::string();
    current_jobs_[0] = current_jobs_[1] = 0;
  }
  const JobPlacement placement{pool::JobPriority::kBatch, std::chrono::steady_clock::now() + kChunkDeadline, ""};
  auto chunk_job = [&](std::size_t i) {
    // The result keeps the first runs' trajectories (thinned) to draw.
    const int run = claims[i]->run_index();
    return nlohmann::json{{"op", "experiment.chunk"},
                          {"request", *requests[i]},
                          {"first_run", run},
                          {"run_count", 1},
                          {"include_trajectories", run < api::kTrajectorySampleRuns},
                          {"trajectory_values", api::kTrajectorySampleValuesPerRun}};
  };
  // Run publishes each chunk's pool job id in current_jobs_ right after
  // Submit, so that Cancel and Stop can withdraw the running chunks.
  std::optional<StatusOr<nlohmann::json>> replies[2];
  std::thread second;
  if (count == 2) second = std::thread([&] { replies[1] = runner_.Run(chunk_job(1), placement, &current_jobs_[1]); });
  replies[0] = runner_.Run(chunk_job(0), placement, &current_jobs_[0]);
  if (second.joinable()) second.join();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    current_jobs_[0] = current_jobs_[1] = 0;
    current_ids_[0].clear();
    current_ids_[1].clear();
    if (stopping_) return ChunkOutcome::kNotRecorded;
  }
  int recorded = 0;
  for (std::size_t i = 0; i < count; ++i) {
    if (RecordChunk(*claims[i], *replies[i])) ++recorded;
    claims[i].reset();  // a recorded claim holds nothing more; an unrecorded one gives its run back
  }
  if (recorded > 0) runner_.metrics().experiment_runs_total.Increment({count == 2 ? "2" : "1"}, recorded);
  return recorded > 0 ? ChunkOutcome::kRecorded : ChunkOutcome::kNotRecorded;
}

bool ExperimentRunner::RecordChunk(store::ExperimentRunClaim& claim, const StatusOr<nlohmann::json>& reply) {
  const store::ExperimentRecord& experiment = claim.experiment();
  if (!reply.ok()) {
    // An unavailable pool (shutdown, a crashed worker) or a cancelled job:
    // the claim goes back and the run is repeated. A request that cannot
    // run fails the experiment.
    if (reply.status().code() == StatusCode::kUnavailable || reply.status().code() == StatusCode::kCancelled) {
      return false;
    }
    (void)store_.FinishExperiment(experiment.id, store::ExperimentStatus::kFailed, experiment.result_json,
                                  ProblemText(reply.status()));
    return false;
  }
  static const nlohmann::json kNoRuns;
  const auto found = reply->find("runs");
  const nlohmann::json& chunk = found != reply->end() ? *found : kNoRuns;
  const bool one_run = chunk.is_array() && chunk.size() == 1;
  StatusOr<api::ClosedLoopRunModel> decoded =
      one_run ? api::DecodeClosedLoopRun(chunk[0])
              : StatusOr<api::ClosedLoopRunModel>(Status::Invalid("/runs", "not one run"));
  if (!decoded.ok()) {
    (void)store_.FinishExperiment(experiment.id, store::ExperimentStatus::kFailed, experiment.result_json,
                                  ProblemText(Status(StatusCode::kInternal, "malformed experiment chunk reply")));
    return false;
  }
  StatusOr<store::ExperimentRecord> after = claim.Record(chunk[0].dump());
  if (!after.ok() || store::IsTerminal(after->status)) return after.ok();
  if (after->runs_done >= after->runs_total) {
    FinishFromRecordedRuns(*after);
  } else if (std::chrono::steady_clock::now() - last_progress_ >= kProgressInterval) {
    // The partial result over every recorded run (this replica's and the
    // others'), at most once per interval: it re-reads them all.
    last_progress_ = std::chrono::steady_clock::now();
    StatusOr<std::string> partial = AggregateRecordedRuns(after->id);
    if (partial.ok()) (void)store_.UpdateExperimentProgress(after->id, *partial);
  }
  return true;
}

StatusOr<std::string> ExperimentRunner::AggregateRecordedRuns(const std::string& id) {
  StatusOr<std::vector<store::ExperimentRunRecord>> stored = store_.ExperimentRuns(id);
  if (!stored.ok()) return stored.status();
  // By run index (ExperimentRuns' order), so that the result does not
  // depend on which replica or worker ran which run, or when.
  std::vector<api::ClosedLoopRunModel> runs;
  runs.reserve(stored->size());
  for (const store::ExperimentRunRecord& run : *stored) {
    StatusOr<api::ClosedLoopRunModel> decoded = DecodeStoredRun(run.run_json);
    if (!decoded.ok()) return Status(StatusCode::kInternal, "corrupt stored run " + std::to_string(run.run_index));
    runs.push_back(std::move(*decoded));
  }
  return Aggregate(runs);
}

void ExperimentRunner::FinishFromRecordedRuns(const store::ExperimentRecord& record) {
  StatusOr<std::string> result = AggregateRecordedRuns(record.id);
  if (!result.ok()) {
    // The store could not be read: the experiment stays live and a later
    // check finishes it. Runs that cannot be read or aggregated fail it
    // (else it would stay live for ever, aggregated again at every check).
    if (result.status().code() != StatusCode::kUnavailable) {
      (void)store_.FinishExperiment(record.id, store::ExperimentStatus::kFailed, record.result_json,
                                    ProblemText(result.status()));
    }
    return;
  }
  (void)store_.FinishExperiment(record.id, store::ExperimentStatus::kDone, *result, "");
}

void ExperimentRunner::FinishCompletedExperiments() {
  // Live experiments with every run recorded: their last runner died (or
  // failed to read the runs) before finishing them, or they have no runs.
  // Any replica may finish one; the first ending sticks, and every replica
  // aggregates the same runs to the same result.
  StatusOr<std::vector<store::ExperimentRecord>> live = store_.InterruptedExperiments();
  if (!live.ok()) return;
  for (const store::ExperimentRecord& record : *live) {
    if (record.runs_done >= record.runs_total) FinishFromRecordedRuns(record);
  }
}

}  // namespace drc::daemon
