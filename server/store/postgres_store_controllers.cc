// PostgresStore's controller methods: create, read, list, compare-and-swap
// state writes with their stored answers (idempotent retries), delete.
#include <string>
#include <utility>
#include <vector>

#include "server/store/double_blob.h"
#include "server/store/postgres_advisory_locks.h"
#include "server/store/postgres_pool.h"
#include "server/store/postgres_store.h"
#include "server/store/postgres_store_internal.h"
#include "server/store/random_id.h"
#include "server/store/record_checks.h"
#include "server/store/record_rows.h"

namespace drc::store {
namespace {

// A plan, or SQL NULL for "no plan" (an empty plan is an empty bytea).
PgParam PlanParam(const ControllerStateRecord& state) {
  return state.has_plan ? PgParam::Bytes(EncodeDoubles(state.plan)) : PgParam::Null(kPgByteaOid);
}

// The adaptation, or SQL NULL for an empty one: a controller without
// adaptation then stores nothing, and reads back exactly as a row written
// before the column existed (ReadStateColumns reads NULL as empty).
PgParam AdaptationParam(const ControllerStateRecord& state) {
  return state.adaptation.empty() ? PgParam::Null(kPgByteaOid) : PgParam::Bytes(EncodeDoubles(state.adaptation));
}

// The revision of controller `id` of `owner`, or std::nullopt when there
// is no such controller.
StatusOr<std::optional<std::int64_t>> OwnedRevision(PostgresConnection& connection, const std::string& id,
                                                    const std::string& owner) {
  StatusOr<PgResult> found = connection.Exec(
      "SELECT s.revision FROM controller_states AS s JOIN controllers AS c ON c.id = s.controller_id "
      "WHERE c.id = $1 AND c.owner = $2",
      {PgParam::Text(id), PgParam::Text(owner)});
  if (!found.ok()) return found.status();
  if (found->rows() == 0) return std::optional<std::int64_t>();
  StatusOr<std::int64_t> revision = found->Int64(0, 0);
  if (!revision.ok()) return revision.status();
  return std::optional<std::int64_t>(*revision);
}

}  // namespace

StatusOr<ControllerRecord> PostgresStore::CreateController(const ControllerRecord& draft,
                                                           std::int64_t max_controllers_of_owner) {
  DRC_RETURN_IF_ERROR(ValidateControllerDraft(draft));
  return Guarded([&]() -> StatusOr<ControllerRecord> {
    StatusOr<ControllerRecord> created = NewControllerRecord(draft);
    if (!created.ok()) return created.status();
    ControllerRecord& record = *created;

    StatusOr<PooledConnection> connection = pool_->Acquire();
    if (!connection.ok()) return connection.status();
    PostgresConnection& session = **connection;
    const bool quota = max_controllers_of_owner > 0;
    if (quota) {
      // Creates of one owner take turns from the count to the commit, so
      // that concurrent ones (of any replica) cannot overshoot the quota.
      DRC_RETURN_IF_ERROR(session.Run("BEGIN"));
      DRC_RETURN_IF_ERROR(session.Run("SELECT pg_advisory_xact_lock($1, $2)",
                                      {PgParam::Int32(kControllerQuotaLockSpace),
                                       PgParam::Int32(TwoKeyLockKey(record.owner))}));
      StatusOr<std::int64_t> owned =
          SingleInt64(session.Exec("SELECT count(*) FROM controllers WHERE owner = $1", {PgParam::Text(record.owner)}));
      if (!owned.ok()) return owned.status();
      DRC_RETURN_IF_ERROR(ControllerQuotaStatus(*owned, max_controllers_of_owner));
    }
    // Both rows in one statement, so that without a quota no transaction
    // (and no round trip) is needed for them to be written together. A
    // repeated 128-bit random id is not expected in the life of the
    // universe; the primary key turns one into a kInternal failure rather
    // than a merge of two controllers.
    DRC_RETURN_IF_ERROR(session.Run(
        "WITH c AS (INSERT INTO controllers (id, owner, spec_json, scenario_rows, scenario_cols, scenarios, "
        "created_unix_ms) VALUES ($1, $2, $3, $4, $5, $6, $7) RETURNING id) "
        "INSERT INTO controller_states (controller_id, step, nominal, plan, adaptation, revision, "
        "updated_unix_ms) SELECT c.id, $8, $9, $10, $11, 1, $7 FROM c",
        {PgParam::Text(record.id), PgParam::Text(record.owner), PgParam::Text(record.spec_json),
         PgParam::Int64(record.scenario_rows), PgParam::Int64(record.scenario_cols),
         PgParam::Bytes(EncodeDoubles(record.scenarios)), PgParam::Int64(record.created_unix_ms),
         PgParam::Int64(record.state.step), PgParam::Bytes(EncodeDoubles(record.state.nominal)),
         PlanParam(record.state), AdaptationParam(record.state)}));
    if (quota) DRC_RETURN_IF_ERROR(session.Run("COMMIT"));
    return record;
  });
}

StatusOr<std::int64_t> PostgresStore::CountControllers(const std::string& owner) {
  return Guarded([&]() -> StatusOr<std::int64_t> {
    StatusOr<PooledConnection> connection = pool_->Acquire();
    if (!connection.ok()) return connection.status();
    return SingleInt64((*connection)->Exec("SELECT count(*) FROM controllers WHERE owner = $1", {PgParam::Text(owner)}));
  });
}

StatusOr<ControllerRecord> PostgresStore::GetController(const std::string& id, const std::string& owner) {
  return Guarded([&]() -> StatusOr<ControllerRecord> {
    StatusOr<PooledConnection> connection = pool_->Acquire();
    if (!connection.ok()) return connection.status();
    StatusOr<PgResult> found = (*connection)->Exec(
        (std::string("SELECT ") + kPgControllerColumns + "WHERE c.id = $1 AND c.owner = $2").c_str(),
        {PgParam::Text(id), PgParam::Text(owner)});
    if (!found.ok()) return found.status();
    if (found->rows() == 0) return ControllerNotFound(id);
    return ReadPgController(*found, 0);
  });
}

StatusOr<ControllerStateRecord> PostgresStore::GetControllerState(const std::string& id, const std::string& owner) {
  return Guarded([&]() -> StatusOr<ControllerStateRecord> {
    StatusOr<PooledConnection> connection = pool_->Acquire();
    if (!connection.ok()) return connection.status();
    StatusOr<PgResult> found = (*connection)->Exec(
        "SELECT s.step, s.nominal, s.plan, s.adaptation, s.revision FROM controllers AS c "
        "JOIN controller_states AS s ON s.controller_id = c.id WHERE c.id = $1 AND c.owner = $2",
        {PgParam::Text(id), PgParam::Text(owner)});
    if (!found.ok()) return found.status();
    if (found->rows() == 0) return ControllerNotFound(id);
    PgRowReader reader(*found, 0);
    ControllerStateRecord state;
    ReadStateColumns(reader, 0, id, &state);
    if (!reader.status().ok()) return reader.status();
    return state;
  });
}

StatusOr<std::string> PostgresStore::ControllerOwner(const std::string& id) {
  return Guarded([&]() -> StatusOr<std::string> {
    StatusOr<PooledConnection> connection = pool_->Acquire();
    if (!connection.ok()) return connection.status();
    StatusOr<PgResult> found =
        (*connection)->Exec("SELECT owner FROM controllers WHERE id = $1", {PgParam::Text(id)});
    if (!found.ok()) return found.status();
    if (found->rows() == 0) return ControllerNotFound(id);
    return found->Text(0, 0);
  });
}

StatusOr<std::vector<ControllerSummary>> PostgresStore::ListControllers(const std::string& owner) {
  return Guarded([&]() -> StatusOr<std::vector<ControllerSummary>> {
    StatusOr<PooledConnection> connection = pool_->Acquire();
    if (!connection.ok()) return connection.status();
    StatusOr<PgResult> listed = (*connection)->Exec(
        "SELECT c.id, c.spec_json, c.scenario_rows, c.scenario_cols, s.step, s.revision, c.created_unix_ms "
        "FROM controllers AS c JOIN controller_states AS s ON s.controller_id = c.id "
        "WHERE c.owner = $1 ORDER BY c.created_unix_ms, c.id",
        {PgParam::Text(owner)});
    if (!listed.ok()) return listed.status();
    return ReadPgRows<ControllerSummary>(*listed, [](const PgResult& result, int row) {
      PgRowReader reader(result, row);
      return ReadSummaryColumns(reader);
    });
  });
}

StatusOr<std::int64_t> PostgresStore::CountAllControllers() {
  return Guarded([&]() -> StatusOr<std::int64_t> {
    StatusOr<PooledConnection> connection = pool_->Acquire();
    if (!connection.ok()) return connection.status();
    return SingleInt64((*connection)->Exec("SELECT count(*) FROM controllers"));
  });
}

StatusOr<std::int64_t> PostgresStore::UpdateControllerState(const std::string& id, const std::string& owner,
                                                            std::int64_t expected_revision,
                                                            const ControllerStateRecord& new_state,
                                                            const StoredAnswer* answer) {
  DRC_RETURN_IF_ERROR(ValidateState(new_state, ""));
  if (answer != nullptr && (answer->key.empty() || answer->key.size() > 64)) {
    return Status::Invalid("/key", "must be 1 to 64 characters");
  }
  return Guarded([&]() -> StatusOr<std::int64_t> {
    StatusOr<PooledConnection> connection = pool_->Acquire();
    if (!connection.ok()) return connection.status();
    PostgresConnection& session = **connection;
    // One statement either way (one round trip, its own transaction): the
    // compare-and-swap and, with an answer, its insert and the forgetting
    // of the oldest, as data-modifying WITH queries. They share one
    // snapshot, so the DELETE does not see the new answer: it keeps the
    // newest kAnswersKeptPerController - 1 of the others. A concurrent
    // write of the same state row makes this one wait for it and then
    // re-check the revision against the committed row: of racing writes
    // from one revision exactly one matches.
    static constexpr const char* kUpdateState =
        "UPDATE controller_states SET step = $3, nominal = $4, plan = $5, adaptation = $8, "
        "revision = revision + 1, updated_unix_ms = $6 "
        "WHERE controller_id = $1 AND revision = $2 "
        "AND EXISTS (SELECT 1 FROM controllers WHERE id = $1 AND owner = $7) "
        "RETURNING revision";
    const std::string keyed = std::string("WITH updated AS (") + kUpdateState +
                              "), inserted AS ("
                              "INSERT INTO controller_answers (controller_id, key, request_digest, answer_json, "
                              "revision) SELECT $1, $9, $10, $11, revision FROM updated RETURNING 1), "
                              "forgotten AS (DELETE FROM controller_answers WHERE controller_id = $1 "
                              "AND EXISTS (SELECT 1 FROM updated) AND revision NOT IN (SELECT revision FROM "
                              "controller_answers WHERE controller_id = $1 ORDER BY revision DESC LIMIT $12) "
                              "RETURNING 1) "
                              "SELECT revision FROM updated";
    // A key stored already is a unique violation of the INSERT, which fails
    // the whole statement: kInternal, the broken promise to look first
    // (store.h).
    StatusOr<PgResult> updated =
        answer == nullptr
            ? session.Exec(kUpdateState,
                           {PgParam::Text(id), PgParam::Int64(expected_revision), PgParam::Int64(new_state.step),
                            PgParam::Bytes(EncodeDoubles(new_state.nominal)), PlanParam(new_state),
                            PgParam::Int64(NowUnixMs()), PgParam::Text(owner), AdaptationParam(new_state)})
            : session.Exec(keyed.c_str(),
                           {PgParam::Text(id), PgParam::Int64(expected_revision), PgParam::Int64(new_state.step),
                            PgParam::Bytes(EncodeDoubles(new_state.nominal)), PlanParam(new_state),
                            PgParam::Int64(NowUnixMs()), PgParam::Text(owner), AdaptationParam(new_state),
                            PgParam::Text(answer->key), PgParam::Text(answer->request_digest),
                            PgParam::Text(answer->answer_json), PgParam::Int64(kAnswersKeptPerController - 1)});
    if (!updated.ok()) return updated.status();
    if (updated->rows() == 0) {
      // Nothing matched: the controller is missing (or another owner's), or
      // its revision moved (revisions only grow, so it still differs).
      StatusOr<std::optional<std::int64_t>> stored = OwnedRevision(session, id, owner);
      if (!stored.ok()) return stored.status();
      if (!stored->has_value()) return ControllerNotFound(id);
      return RevisionConflict(id, expected_revision, **stored);
    }
    StatusOr<std::int64_t> new_revision = updated->Int64(0, 0);
    if (!new_revision.ok()) return new_revision.status();
    state_writes_.fetch_add(1);
    return *new_revision;
  });
}

StatusOr<std::optional<StoredAnswer>> PostgresStore::FindAnswer(const std::string& id, const std::string& owner,
                                                                const std::string& key) {
  return Guarded([&]() -> StatusOr<std::optional<StoredAnswer>> {
    StatusOr<PooledConnection> connection = pool_->Acquire();
    if (!connection.ok()) return connection.status();
    // One row when the controller is the owner's (NULLs when the key is
    // not stored), none when it is missing or another owner's.
    StatusOr<PgResult> found = (*connection)->Exec(
        "SELECT a.request_digest, a.answer_json FROM controllers AS c "
        "LEFT JOIN controller_answers AS a ON a.controller_id = c.id AND a.key = $3 "
        "WHERE c.id = $1 AND c.owner = $2",
        {PgParam::Text(id), PgParam::Text(owner), PgParam::Text(key)});
    if (!found.ok()) return found.status();
    if (found->rows() == 0) return ControllerNotFound(id);
    if (found->IsNull(0, 0)) return std::optional<StoredAnswer>();
    return std::optional<StoredAnswer>(StoredAnswer{key, found->Text(0, 0), found->Text(0, 1)});
  });
}

Status PostgresStore::DeleteController(const std::string& id, const std::string& owner) {
  return Guarded([&]() -> Status {
    StatusOr<PooledConnection> connection = pool_->Acquire();
    if (!connection.ok()) return connection.status();
    // The state and the answers go with it (ON DELETE CASCADE).
    StatusOr<PgResult> deleted = (*connection)->Exec("DELETE FROM controllers WHERE id = $1 AND owner = $2 RETURNING id",
                                                     {PgParam::Text(id), PgParam::Text(owner)});
    if (!deleted.ok()) return deleted.status();
    if (deleted->rows() == 0) return ControllerNotFound(id);
    return Status();
  });
}

}  // namespace drc::store
