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
  StatusOr<std::vector<store::ExperimentRecord>> interrupted = store_.InterruptedExperiments();
  if (!interrupted.ok()) return interrupted.status();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    for (store::ExperimentRecord& record : *interrupted) queue_.push_back(std::move(record));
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
    queue_.push_back(*record);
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
  bool current = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    cancelled_.insert(id);
    current = current_id_ == id;
  }
  if (current) CancelCurrentJobs();
  return ExperimentJson(*record);
}

void ExperimentRunner::RunLoop() {
  for (;;) {
    store::ExperimentRecord record;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      record = std::move(queue_.front());
      queue_.pop_front();
    }
    RunExperiment(record);
  }
}

void ExperimentRunner::RunExperiment(const store::ExperimentRecord& record) {
  StatusOr<nlohmann::json> request = drc::ParseJson(record.spec_json, record.spec_json.size() + 1);
  if (!request.ok()) {
    (void)store_.FinishExperiment(record.id, store::ExperimentStatus::kFailed, record.result_json,
                                  ProblemText(Status(StatusCode::kInternal, "corrupt stored request")));
    return;
  }
  // The recorded runs, decoded once: each chunk then appends one, and the
  // partial result is aggregated in memory instead of re-read and
  // re-decoded from the store after every run.
  StatusOr<std::vector<store::ExperimentRunRecord>> done = store_.ExperimentRuns(record.id);
  if (!done.ok()) return;
  std::set<std::int64_t> recorded;
  std::vector<api::ClosedLoopRunModel> runs;
  for (const store::ExperimentRunRecord& stored : *done) {
    StatusOr<api::ClosedLoopRunModel> decoded = DecodeStoredRun(stored.run_json);
    if (!decoded.ok()) {
      (void)store_.FinishExperiment(record.id, store::ExperimentStatus::kFailed, record.result_json,
                                    ProblemText(Status(StatusCode::kInternal, "corrupt stored run")));
      return;
    }
    recorded.insert(stored.run_index);
    runs.push_back(std::move(*decoded));
  }
  std::string result_json = record.result_json;
  std::vector<std::int64_t> missing;
  for (std::int64_t run = 0; run < record.runs_total; ++run) {
    if (recorded.count(run) == 0) missing.push_back(run);
  }
  const JobPlacement placement{pool::JobPriority::kBatch, std::chrono::steady_clock::now() + kChunkDeadline, ""};
  auto chunk_job = [&request](std::int64_t run) {
    return nlohmann::json{{"op", "experiment.chunk"}, {"request", *request}, {"first_run", run}, {"run_count", 1}};
  };
  for (std::size_t next = 0; next < missing.size();) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (stopping_) return;  // stays live in the store: resumed at the next start
      if (cancelled_.count(record.id) != 0) return;
      current_id_ = record.id;
      current_jobs_[0] = current_jobs_[1] = 0;
    }
    const bool pair = next + 1 < missing.size() && runner_.Stats().workers_alive >= 2 &&
                      std::chrono::steady_clock::now() - runner_.LastInteractiveSubmit() >= quiet_before_second_chunk_;
    const std::size_t count = pair ? 2 : 1;
    // Run publishes each chunk's pool job id in current_jobs_ right after
    // Submit, so that Cancel and Stop can withdraw the running chunks.
    std::optional<StatusOr<nlohmann::json>> replies[2];
    std::thread second;
    if (pair) {
      second = std::thread([&] { replies[1] = runner_.Run(chunk_job(missing[next + 1]), placement, &current_jobs_[1]); });
    }
    replies[0] = runner_.Run(chunk_job(missing[next]), placement, &current_jobs_[0]);
    if (second.joinable()) second.join();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      current_jobs_[0] = current_jobs_[1] = 0;
      current_id_.clear();
      if (stopping_) return;
      if (cancelled_.count(record.id) != 0) return;
    }
    for (std::size_t i = 0; i < count; ++i) {
      const std::int64_t run = missing[next + i];
      const StatusOr<nlohmann::json>& reply = *replies[i];
      if (!reply.ok()) {
        // A request that cannot run fails the experiment; an unavailable
        // pool (shutdown, a crashed worker) is retried at the next start.
        if (reply.status().code() == StatusCode::kUnavailable) {
          std::lock_guard<std::mutex> lock(mutex_);
          queue_.push_back(record);
          return;
        }
        (void)store_.FinishExperiment(record.id, store::ExperimentStatus::kFailed, result_json,
                                      ProblemText(reply.status()));
        return;
      }
      static const nlohmann::json kNoRuns;
      const auto found = reply->find("runs");
      const nlohmann::json& chunk = found != reply->end() ? *found : kNoRuns;
      const bool one_run = chunk.is_array() && chunk.size() == 1;
      StatusOr<api::ClosedLoopRunModel> decoded =
          one_run ? api::DecodeClosedLoopRun(chunk[0])
                  : StatusOr<api::ClosedLoopRunModel>(Status::Invalid("/runs", "not one run"));
      if (!decoded.ok()) {
        (void)store_.FinishExperiment(record.id, store::ExperimentStatus::kFailed, result_json,
                                      ProblemText(Status(StatusCode::kInternal, "malformed experiment chunk reply")));
        return;
      }
      StatusOr<store::ExperimentRecord> after = store_.AppendExperimentRun(record.id, run, chunk[0].dump());
      if (!after.ok() || store::IsTerminal(after->status)) return;
      runs.push_back(std::move(*decoded));
      if (StatusOr<std::string> partial = Aggregate(runs); partial.ok()) {
        result_json = *partial;
        (void)store_.UpdateExperimentProgress(record.id, result_json);
      }
    }
    runner_.metrics().experiment_runs_total.Increment({pair ? "2" : "1"}, static_cast<double>(count));
    next += count;
  }
  // The result is the aggregate over every recorded run. The stored partial
  // result may be one run short: a drcd killed between recording the last
  // run and storing its partial result resumes with no run left to compute.
  if (StatusOr<std::string> all = Aggregate(runs); all.ok()) result_json = *all;
  (void)store_.FinishExperiment(record.id, store::ExperimentStatus::kDone, result_json, "");
}

}  // namespace drc::daemon
