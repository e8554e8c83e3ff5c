// What every backend shares: the quota checks on top of the counts, the
// names of experiment statuses, and OpenStore's choice of backend.
#include "server/store/store.h"

#include "server/store/postgres_store.h"
#include "server/store/record_checks.h"
#include "server/store/sqlite_store.h"

namespace drc::store {

const char* ExperimentStatusName(ExperimentStatus status) {
  switch (status) {
    case ExperimentStatus::kQueued: return "queued";
    case ExperimentStatus::kRunning: return "running";
    case ExperimentStatus::kDone: return "done";
    case ExperimentStatus::kFailed: return "failed";
    case ExperimentStatus::kCancelled: return "cancelled";
  }
  return "unknown";
}

bool IsTerminal(ExperimentStatus status) {
  return status == ExperimentStatus::kDone || status == ExperimentStatus::kFailed ||
         status == ExperimentStatus::kCancelled;
}

Status Store::CheckControllerQuota(const std::string& owner, std::int64_t max_controllers_of_owner) {
  if (max_controllers_of_owner <= 0) return Status();
  StatusOr<std::int64_t> owned = CountControllers(owner);
  if (!owned.ok()) return owned.status();
  return ControllerQuotaStatus(*owned, max_controllers_of_owner);
}

Status Store::CheckExperimentRunQuota(const std::string& owner, std::int64_t runs_total,
                                      std::int64_t max_queued_runs_of_owner) {
  if (max_queued_runs_of_owner <= 0) return Status();
  DRC_RETURN_IF_ERROR(RunQuotaStatus(0, runs_total, max_queued_runs_of_owner));
  StatusOr<std::int64_t> queued = QueuedExperimentRuns(owner);
  if (!queued.ok()) return queued.status();
  return RunQuotaStatus(*queued, runs_total, max_queued_runs_of_owner);
}

bool IsPostgresLocation(const std::string& location) {
  return location.rfind("postgresql://", 0) == 0 || location.rfind("postgres://", 0) == 0;
}

StatusOr<std::unique_ptr<Store>> OpenStore(const std::string& location, const StoreOptions& options) {
  if (IsPostgresLocation(location)) {
    StatusOr<std::unique_ptr<PostgresStore>> store = PostgresStore::Open(location, options);
    if (!store.ok()) return store.status();
    return std::unique_ptr<Store>(std::move(*store));
  }
  StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(location, options);
  if (!store.ok()) return store.status();
  return std::unique_ptr<Store>(std::move(*store));
}

}  // namespace drc::store
