// SqliteStore's controller methods: create, read, list, compare-and-swap state
// writes with their stored answers (idempotent retries), delete.
#include "server/store/sqlite_store.h"

#include <sqlite3.h>

#include <string>
#include <utility>
#include <vector>

#include "server/store/double_blob.h"
#include "server/store/random_id.h"
#include "server/store/record_checks.h"
#include "server/store/record_rows.h"
#include "server/store/sqlite_store_internal.h"

namespace drc::store {
namespace {

// The adaptation, or SQL NULL for an empty one: a controller without
// adaptation then stores nothing, and reads back exactly as a row written
// before the column existed (ReadStateColumns reads NULL as empty).
Status BindAdaptation(SqliteStatement& statement, int index, const ControllerStateRecord& state) {
  if (state.adaptation.empty()) return statement.BindNull(index);
  return statement.BindBlob(index, EncodeDoubles(state.adaptation));
}

}  // namespace

// ---- Controllers ------------------------------------------------------------------

StatusOr<ControllerRecord> SqliteStore::CreateController(const ControllerRecord& draft,
                                                   std::int64_t max_controllers_of_owner) {
  DRC_RETURN_IF_ERROR(ValidateControllerDraft(draft));
  return Locked([&]() -> StatusOr<ControllerRecord> {
    StatusOr<ControllerRecord> created = NewControllerRecord(draft);
    if (!created.ok()) return created.status();
    ControllerRecord& record = *created;

    WriteTransaction transaction(*db_, *statements_);
    DRC_RETURN_IF_ERROR(transaction.Begin());
    if (max_controllers_of_owner > 0) {
      StatusOr<std::int64_t> owned = CountOf(statements_->count_controllers, record.owner);
      if (!owned.ok()) return owned.status();
      DRC_RETURN_IF_ERROR(ControllerQuotaStatus(*owned, max_controllers_of_owner));
    }
    {
      SqliteStatement& insert = statements_->insert_controller;
      ScopedReset reset(insert);
      DRC_RETURN_IF_ERROR(insert.BindText(1, record.id));
      DRC_RETURN_IF_ERROR(insert.BindText(2, record.owner));
      DRC_RETURN_IF_ERROR(insert.BindText(3, record.spec_json));
      DRC_RETURN_IF_ERROR(insert.BindInt64(4, record.scenario_rows));
      DRC_RETURN_IF_ERROR(insert.BindInt64(5, record.scenario_cols));
      DRC_RETURN_IF_ERROR(insert.BindBlob(6, EncodeDoubles(record.scenarios)));
      DRC_RETURN_IF_ERROR(insert.BindInt64(7, record.created_unix_ms));
      // A repeated 128-bit random id is not expected in the life of the
      // universe; the primary key turns one into a kInternal failure rather
      // than a merge of two controllers.
      DRC_RETURN_IF_ERROR(insert.Run());
    }
    {
      SqliteStatement& insert = statements_->insert_state;
      ScopedReset reset(insert);
      DRC_RETURN_IF_ERROR(insert.BindText(1, record.id));
      DRC_RETURN_IF_ERROR(insert.BindInt64(2, record.state.step));
      DRC_RETURN_IF_ERROR(insert.BindBlob(3, EncodeDoubles(record.state.nominal)));
      if (record.state.has_plan) {
        DRC_RETURN_IF_ERROR(insert.BindBlob(4, EncodeDoubles(record.state.plan)));
      } else {
        DRC_RETURN_IF_ERROR(insert.BindNull(4));
      }
      DRC_RETURN_IF_ERROR(BindAdaptation(insert, 5, record.state));
      DRC_RETURN_IF_ERROR(insert.BindInt64(6, record.created_unix_ms));
      DRC_RETURN_IF_ERROR(insert.Run());
    }
    DRC_RETURN_IF_ERROR(transaction.Commit());
    return record;
  });
}

StatusOr<std::int64_t> SqliteStore::CountControllers(const std::string& owner) {
  return Locked([&]() { return CountOf(statements_->count_controllers, owner); });
}

StatusOr<ControllerRecord> SqliteStore::GetController(const std::string& id, const std::string& owner) {
  return Locked([&]() -> StatusOr<ControllerRecord> {
    SqliteStatement& select = statements_->select_controller;
    ScopedReset reset(select);
    DRC_RETURN_IF_ERROR(select.BindText(1, id));
    DRC_RETURN_IF_ERROR(select.BindText(2, owner));
    StatusOr<std::optional<ControllerRecord>> record = ReadOne<ControllerRecord>(select, ReadController);
    if (!record.ok()) return record.status();
    if (!record->has_value()) return ControllerNotFound(id);
    return std::move(**record);
  });
}

StatusOr<ControllerStateRecord> SqliteStore::GetControllerState(const std::string& id, const std::string& owner) {
  return Locked([&]() -> StatusOr<ControllerStateRecord> {
    SqliteStatement& select = statements_->select_state;
    ScopedReset reset(select);
    DRC_RETURN_IF_ERROR(select.BindText(1, id));
    DRC_RETURN_IF_ERROR(select.BindText(2, owner));
    StatusOr<std::optional<ControllerStateRecord>> state =
        ReadOne<ControllerStateRecord>(select, [&id](const SqliteStatement& statement) -> StatusOr<ControllerStateRecord> {
          RowReader row(statement);
          ControllerStateRecord read;
          ReadStateColumns(row, 0, id, &read);
          if (!row.status().ok()) return row.status();
          return read;
        });
    if (!state.ok()) return state.status();
    if (!state->has_value()) return ControllerNotFound(id);
    return std::move(**state);
  });
}

StatusOr<std::string> SqliteStore::ControllerOwner(const std::string& id) {
  return Locked([&]() -> StatusOr<std::string> {
    SqliteStatement& select = statements_->select_controller_owner;
    ScopedReset reset(select);
    DRC_RETURN_IF_ERROR(select.BindText(1, id));
    StatusOr<std::optional<std::string>> owner =
        ReadOne<std::string>(select, [](const SqliteStatement& statement) -> StatusOr<std::string> {
          return RowReader(statement).Text(0);
        });
    if (!owner.ok()) return owner.status();
    if (!owner->has_value()) return ControllerNotFound(id);
    return std::move(**owner);
  });
}

StatusOr<std::vector<ControllerSummary>> SqliteStore::ListControllers(const std::string& owner) {
  return Locked([&]() -> StatusOr<std::vector<ControllerSummary>> {
    SqliteStatement& list = statements_->list_controllers;
    ScopedReset reset(list);
    DRC_RETURN_IF_ERROR(list.BindText(1, owner));
    return ReadAll<ControllerSummary>(list, [](const SqliteStatement& statement) {
      RowReader row(statement);
      return ReadSummaryColumns(row);
    });
  });
}

StatusOr<std::int64_t> SqliteStore::CountAllControllers() {
  return Locked([&]() -> StatusOr<std::int64_t> {
    SqliteStatement& count = statements_->count_all_controllers;
    ScopedReset reset(count);
    StatusOr<bool> row = count.Step();
    if (!row.ok()) return row.status();
    if (!*row) return Status(StatusCode::kInternal, "count(*) returned no row");
    return count.ColumnInt64(0);
  });
}

StatusOr<std::int64_t> SqliteStore::UpdateControllerState(const std::string& id, const std::string& owner,
                                                    std::int64_t expected_revision,
                                                    const ControllerStateRecord& new_state,
                                                    const StoredAnswer* answer) {
  DRC_RETURN_IF_ERROR(ValidateState(new_state, ""));
  if (answer != nullptr && (answer->key.empty() || answer->key.size() > 64)) {
    return Status::Invalid("/key", "must be 1 to 64 characters");
  }
  // The write, inside the open group's transaction.
  auto write = [&]() -> StatusOr<std::int64_t> {
    std::optional<std::int64_t> new_revision;
    {
      SqliteStatement& update = statements_->update_state;
      ScopedReset reset(update);
      DRC_RETURN_IF_ERROR(update.BindText(1, id));
      DRC_RETURN_IF_ERROR(update.BindInt64(2, expected_revision));
      DRC_RETURN_IF_ERROR(update.BindInt64(3, new_state.step));
      DRC_RETURN_IF_ERROR(update.BindBlob(4, EncodeDoubles(new_state.nominal)));
      if (new_state.has_plan) {
        DRC_RETURN_IF_ERROR(update.BindBlob(5, EncodeDoubles(new_state.plan)));
      } else {
        DRC_RETURN_IF_ERROR(update.BindNull(5));
      }
      DRC_RETURN_IF_ERROR(update.BindInt64(6, NowUnixMs()));
      DRC_RETURN_IF_ERROR(update.BindText(7, owner));
      DRC_RETURN_IF_ERROR(BindAdaptation(update, 8, new_state));
      StatusOr<bool> row = update.Step();
      if (!row.ok()) return row.status();
      if (*row) new_revision = update.ColumnInt64(0);
      // Step to SQLITE_DONE so that the statement has finished before COMMIT.
      while (*row) {
        row = update.Step();
        if (!row.ok()) return row.status();
      }
    }
    if (!new_revision.has_value()) {
      // Nothing matched: the controller is missing (or another owner's), or
      // its revision moved. Tell which, inside the same transaction.
      SqliteStatement& select = statements_->select_revision;
      ScopedReset reset(select);
      DRC_RETURN_IF_ERROR(select.BindText(1, id));
      DRC_RETURN_IF_ERROR(select.BindText(2, owner));
      StatusOr<bool> row = select.Step();
      if (!row.ok()) return row.status();
      if (!*row) return ControllerNotFound(id);
      return RevisionConflict(id, expected_revision, select.ColumnInt64(0));
    }
    if (answer != nullptr) {
      {
        SqliteStatement& insert = statements_->insert_answer;
        ScopedReset reset(insert);
        DRC_RETURN_IF_ERROR(insert.BindText(1, id));
        DRC_RETURN_IF_ERROR(insert.BindText(2, answer->key));
        DRC_RETURN_IF_ERROR(insert.BindText(3, answer->request_digest));
        DRC_RETURN_IF_ERROR(insert.BindText(4, answer->answer_json));
        DRC_RETURN_IF_ERROR(insert.BindInt64(5, *new_revision));
        DRC_RETURN_IF_ERROR(insert.Run());
      }
      SqliteStatement& forget = statements_->forget_old_answers;
      ScopedReset reset(forget);
      DRC_RETURN_IF_ERROR(forget.BindText(1, id));
      DRC_RETURN_IF_ERROR(forget.BindInt64(2, kAnswersKeptPerController));
      DRC_RETURN_IF_ERROR(forget.Run());
    }
    return *new_revision;
  };
  auto run = [](SqliteStatement& statement) {
    ScopedReset reset(statement);
    return statement.Run();
  };
  writers_arriving_.fetch_add(1);
  std::unique_lock<std::mutex> lock(mutex_);
  writers_arriving_.fetch_sub(1);
  // Ends the group when no other writer is on its way to join it (or it is
  // full, or broken); otherwise leaves that to the last of them.
  auto end_if_last = [this](const CommitGroup& group) {
    if (writers_arriving_.load() == 0 || group.joined >= kLargestCommitGroup || !group.status.ok()) EndGroupLocked();
  };
  try {
    if (group_ == nullptr) {
      // A rollback that failed can leave a transaction open; start clean.
      if (!db_->InAutocommit()) (void)run(statements_->rollback);
      DRC_RETURN_IF_ERROR(run(statements_->begin));
      group_ = std::make_shared<CommitGroup>();
    }
    const std::shared_ptr<CommitGroup> group = group_;
    ++group->joined;
    const Status saved = run(statements_->savepoint);
    StatusOr<std::int64_t> written = saved.ok() ? write() : StatusOr<std::int64_t>(saved);
    if (saved.ok()) {
      if (!written.ok()) {
        // SQLite may have rolled the whole transaction back by itself (a
        // full disk, an I/O error): then the group's earlier writes are
        // gone too, and they must fail with this write's error.
        if (db_->InAutocommit()) {
          group->status = written.status();
        } else if (Status undone = run(statements_->rollback_to_savepoint); !undone.ok()) {
          group->status = undone;
        }
      }
      if (!db_->InAutocommit()) {
        if (Status released = run(statements_->release_savepoint); !released.ok() && group->status.ok()) {
          group->status = released;
        }
      }
    }
    if (written.ok()) ++group->writes;
    end_if_last(*group);
    if (!written.ok()) return written;
    group_ended_.wait(lock, [&group] { return group->ended; });
    if (!group->status.ok()) return group->status;
    return written;
  } catch (const std::bad_alloc&) {
    if (group_ != nullptr) {
      group_->status = Status(StatusCode::kUnavailable, "out of memory");
      EndGroupLocked();
    }
    return Status(StatusCode::kUnavailable, "out of memory");
  } catch (const std::exception& e) {
    if (group_ != nullptr) {
      group_->status = Status(StatusCode::kInternal, std::string("store: ") + e.what());
      EndGroupLocked();
    }
    return Status(StatusCode::kInternal, std::string("store: ") + e.what());
  }
}

void SqliteStore::EndGroupLocked() {
  const std::shared_ptr<CommitGroup> group = std::move(group_);
  group_.reset();
  if (group->status.ok()) {
    ScopedReset reset(statements_->commit);
    group->status = statements_->commit.Run();
  }
  if (!group->status.ok() && !db_->InAutocommit()) {
    ScopedReset reset(statements_->rollback);
    (void)statements_->rollback.Run();
  }
  if (group->status.ok() && group->writes > 0) {
    ++group_commits_;
    grouped_writes_ += static_cast<std::uint64_t>(group->writes);
  }
  group->ended = true;
  group_ended_.notify_all();
}

SqliteStore::CommitCounts SqliteStore::commit_counts() {
  std::lock_guard<std::mutex> guard(mutex_);
  return CommitCounts{grouped_writes_, group_commits_};
}

StatusOr<std::optional<StoredAnswer>> SqliteStore::FindAnswer(const std::string& id, const std::string& owner,
                                                        const std::string& key) {
  return Locked([&]() -> StatusOr<std::optional<StoredAnswer>> {
    {
      SqliteStatement& select = statements_->select_answer;
      ScopedReset reset(select);
      DRC_RETURN_IF_ERROR(select.BindText(1, id));
      DRC_RETURN_IF_ERROR(select.BindText(2, owner));
      DRC_RETURN_IF_ERROR(select.BindText(3, key));
      StatusOr<std::optional<StoredAnswer>> found =
          ReadOne<StoredAnswer>(select, [&key](const SqliteStatement& statement) -> StatusOr<StoredAnswer> {
            RowReader row(statement);
            StoredAnswer answer{key, row.Text(0), row.Text(1)};
            if (!row.status().ok()) return row.status();
            return answer;
          });
      if (!found.ok() || found->has_value()) return found;
    }
    // No answer: tell a missing controller from a key never stored.
    SqliteStatement& owned = statements_->select_revision;
    ScopedReset reset(owned);
    DRC_RETURN_IF_ERROR(owned.BindText(1, id));
    DRC_RETURN_IF_ERROR(owned.BindText(2, owner));
    StatusOr<bool> row = owned.Step();
    if (!row.ok()) return row.status();
    if (!*row) return ControllerNotFound(id);
    return std::optional<StoredAnswer>();
  });
}

Status SqliteStore::DeleteController(const std::string& id, const std::string& owner) {
  return Locked([&]() -> Status {
    WriteTransaction transaction(*db_, *statements_);
    DRC_RETURN_IF_ERROR(transaction.Begin());
    {
      SqliteStatement& remove = statements_->delete_controller;
      ScopedReset reset(remove);
      DRC_RETURN_IF_ERROR(remove.BindText(1, id));
      DRC_RETURN_IF_ERROR(remove.BindText(2, owner));
      DRC_RETURN_IF_ERROR(remove.Run());
    }
    if (db_->Changes() == 0) return ControllerNotFound(id);
    return transaction.Commit();
  });
}

}  // namespace drc::store
