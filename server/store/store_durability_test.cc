// What the store promises about crashes: a state write that returned ok is
// on the disk, whatever kills the process afterwards.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <latch>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "server/store/sqlite_store.h"
#include "server/store/store_test_support.h"

namespace drc::store {
namespace {

using testing::Bits;
using testing::TempDir;

constexpr const char* kOwner = "owner-hash";

// The state written as revision `revision`, so that the parent can check
// that what it finds is the state of that revision and not a mixture.
ControllerStateRecord StateOfRevision(std::int64_t revision) {
  ControllerStateRecord state;
  state.step = revision - 1;
  state.nominal = {0.1 * static_cast<double>(revision), -1.0 / static_cast<double>(revision), 7.0};
  state.has_plan = true;
  state.plan.assign(40, 0.0);
  for (std::size_t i = 0; i < state.plan.size(); ++i) state.plan[i] = static_cast<double>(revision) / (i + 3.0);
  return state;
}

ControllerRecord DraftController(std::int64_t scenario_rows, std::int64_t scenario_cols) {
  // Designated initializers: GCC 12 reports a false maybe-uninitialized for
  // assigning a short literal to a member string of a default-built record.
  return ControllerRecord{
      .id = {},
      .owner = kOwner,
      .spec_json = R"({"horizon":10})",
      .scenario_rows = scenario_rows,
      .scenario_cols = scenario_cols,
      .scenarios = std::vector<double>(static_cast<std::size_t>(scenario_rows * scenario_cols), 0.25),
      .state = StateOfRevision(1),
      .created_unix_ms = 0,
  };
}

// Reads exactly one int64 from `fd`; false at end of file.
bool ReadAck(int fd, std::int64_t& value) {
  char* out = reinterpret_cast<char*>(&value);
  std::size_t got = 0;
  while (got < sizeof value) {
    const ssize_t n = ::read(fd, out + got, sizeof value - got);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    got += static_cast<std::size_t>(n);
  }
  return true;
}

// In a forked child: open the store, step the controller from
// `start_revision` on as fast as possible, and after each acknowledged write
// send its revision down `ack_fd`. Never returns; the parent kills it.
[[noreturn]] void StepUntilKilled(const std::string& data_dir, const StoreOptions& options, const std::string& id,
                                  std::int64_t start_revision, int ack_fd) {
  StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(data_dir, options);
  if (!store.ok()) _exit(2);
  std::int64_t revision = start_revision;
  for (int i = 0; i < 1'000'000; ++i) {
    StatusOr<std::int64_t> next = (*store)->UpdateControllerState(id, kOwner, revision, StateOfRevision(revision + 1));
    if (!next.ok()) _exit(3);
    revision = *next;
    if (::write(ack_fd, &revision, sizeof revision) != static_cast<ssize_t>(sizeof revision)) _exit(4);
  }
  _exit(5);
}

// Both durabilities survive kill -9 of the writing process (kProcess gives
// up only power loss, which a test cannot cause).
class StoreDurabilityTest : public ::testing::TestWithParam<Durability> {
 protected:
  StoreOptions Options() const {
    StoreOptions options;
    options.durability = GetParam();
    return options;
  }
};

TEST_P(StoreDurabilityTest, KillNineNeverLosesAnAcknowledgedStep) {
  TempDir dir;
  std::string id;
  {
    StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(dir.path(), Options());
    ASSERT_TRUE(store.ok()) << store.status().ToString();
    StatusOr<ControllerRecord> created = (*store)->CreateController(DraftController(2, 1));
    ASSERT_TRUE(created.ok()) << created.status().ToString();
    id = created->id;
  }

  std::int64_t stored_revision = 1;
  // Several rounds: each restart must also recover the WAL the previous
  // kill left behind.
  for (int round = 0; round < 3; ++round) {
    int ack_pipe[2];
    ASSERT_EQ(::pipe(ack_pipe), 0);
    std::fflush(nullptr);  // the child must not flush the parent's buffers again
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      ::close(ack_pipe[0]);
      StepUntilKilled(dir.path(), Options(), id, stored_revision, ack_pipe[1]);
    }
    ::close(ack_pipe[1]);

    // Kill the child while it is writing, after a number of acknowledgements
    // that differs per round so the kill lands at different points.
    const int acks_before_kill = 20 + 7 * round;
    std::int64_t last_ack = stored_revision;
    std::int64_t ack = 0;
    int acks = 0;
    while (acks < acks_before_kill && ReadAck(ack_pipe[0], ack)) {
      last_ack = ack;
      ++acks;
    }
    ASSERT_EQ(::kill(child, SIGKILL), 0);
    // Acknowledgements already in the pipe were sent before the kill.
    while (ReadAck(ack_pipe[0], ack)) last_ack = ack;
    ::close(ack_pipe[0]);
    int wait_status = 0;
    ASSERT_EQ(::waitpid(child, &wait_status, 0), child);
    ASSERT_TRUE(WIFSIGNALED(wait_status)) << "child exited with " << WEXITSTATUS(wait_status);
    ASSERT_EQ(WTERMSIG(wait_status), SIGKILL);
    ASSERT_EQ(acks, acks_before_kill);

    StatusOr<std::unique_ptr<SqliteStore>> reopened = SqliteStore::Open(dir.path(), Options());
    ASSERT_TRUE(reopened.ok()) << reopened.status().ToString();
    StatusOr<ControllerRecord> read = (*reopened)->GetController(id, kOwner);
    ASSERT_TRUE(read.ok()) << read.status().ToString();
    // Every acknowledged write is there; at most the one in flight beyond.
    EXPECT_GE(read->state.revision, last_ack);
    EXPECT_LE(read->state.revision, last_ack + 1);
    const ControllerStateRecord expected = StateOfRevision(read->state.revision);
    EXPECT_EQ(read->state.step, expected.step);
    EXPECT_EQ(Bits(read->state.nominal), Bits(expected.nominal));
    EXPECT_EQ(Bits(read->state.plan), Bits(expected.plan));
    stored_revision = read->state.revision;
  }
}

// In a forked child: step each of `ids` from revision `start` on, one
// thread per controller, all at once (so that their writes share commits),
// and after each acknowledged write send (index, revision) down `ack_fd`
// in one write (atomic on a pipe). Never returns; the parent kills it.
[[noreturn]] void StepConcurrentlyUntilKilled(const std::string& data_dir, const StoreOptions& options,
                                              const std::vector<std::string>& ids, std::int64_t start, int ack_fd) {
  StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(data_dir, options);
  if (!store.ok()) _exit(2);
  std::vector<std::thread> writers;
  for (std::size_t index = 0; index < ids.size(); ++index) {
    writers.emplace_back([&, index] {
      std::int64_t revision = start;
      for (int i = 0; i < 1'000'000; ++i) {
        StatusOr<std::int64_t> next =
            (*store)->UpdateControllerState(ids[index], kOwner, revision, StateOfRevision(revision + 1));
        if (!next.ok()) _exit(3);
        revision = *next;
        const std::int64_t ack[2] = {static_cast<std::int64_t>(index), revision};
        if (::write(ack_fd, ack, sizeof ack) != static_cast<ssize_t>(sizeof ack)) _exit(4);
      }
    });
  }
  for (std::thread& writer : writers) writer.join();
  _exit(5);
}

TEST_P(StoreDurabilityTest, KillNineNeverLosesAnAcknowledgedStepOfConcurrentControllers) {
  // Group commit: the acknowledgements of writes that shared a commit are
  // sent only after that commit, so none may be missing after the kill.
  TempDir dir;
  std::vector<std::string> ids;
  {
    StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(dir.path(), Options());
    ASSERT_TRUE(store.ok()) << store.status().ToString();
    for (int i = 0; i < 4; ++i) {
      StatusOr<ControllerRecord> created = (*store)->CreateController(DraftController(2, 1));
      ASSERT_TRUE(created.ok()) << created.status().ToString();
      ids.push_back(created->id);
    }
  }
  int ack_pipe[2];
  ASSERT_EQ(::pipe(ack_pipe), 0);
  std::fflush(nullptr);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(ack_pipe[0]);
    StepConcurrentlyUntilKilled(dir.path(), Options(), ids, 1, ack_pipe[1]);
  }
  ::close(ack_pipe[1]);
  std::vector<std::int64_t> last_ack(ids.size(), 1);
  std::int64_t ack[2];
  auto read_ack = [&]() {
    std::int64_t index = 0, revision = 0;
    if (!ReadAck(ack_pipe[0], index) || !ReadAck(ack_pipe[0], revision)) return false;
    ack[0] = index;
    ack[1] = revision;
    return true;
  };
  for (int acks = 0; acks < 200 && read_ack(); ++acks) last_ack[static_cast<std::size_t>(ack[0])] = ack[1];
  ASSERT_EQ(::kill(child, SIGKILL), 0);
  while (read_ack()) last_ack[static_cast<std::size_t>(ack[0])] = ack[1];
  ::close(ack_pipe[0]);
  int wait_status = 0;
  ASSERT_EQ(::waitpid(child, &wait_status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(wait_status)) << "child exited with " << WEXITSTATUS(wait_status);

  StatusOr<std::unique_ptr<SqliteStore>> reopened = SqliteStore::Open(dir.path(), Options());
  ASSERT_TRUE(reopened.ok()) << reopened.status().ToString();
  for (std::size_t i = 0; i < ids.size(); ++i) {
    SCOPED_TRACE(i);
    StatusOr<ControllerRecord> read = (*reopened)->GetController(ids[i], kOwner);
    ASSERT_TRUE(read.ok()) << read.status().ToString();
    // Every acknowledged write is there; at most the one in flight beyond.
    EXPECT_GE(read->state.revision, last_ack[i]);
    EXPECT_LE(read->state.revision, last_ack[i] + 1);
    EXPECT_EQ(Bits(read->state.plan), Bits(StateOfRevision(read->state.revision).plan));
  }
}

TEST_P(StoreDurabilityTest, ConcurrentStepsShareCommitsAndAFailedOneFailsAlone) {
  TempDir dir;
  constexpr int kControllers = 8, kWrites = 25;
  std::vector<std::string> ids;
  {
    std::unique_ptr<Store> store = testing::OpenOrDie(dir.path(), Options());
    for (int i = 0; i < kControllers; ++i) {
      StatusOr<ControllerRecord> created = store->CreateController(DraftController(2, 1));
      ASSERT_TRUE(created.ok());
      ids.push_back(created->id);
    }
    const Store::CommitCounts before = store->commit_counts();
    std::latch start(kControllers);
    std::vector<std::string> failures(kControllers);
    std::vector<int> conflicts(kControllers, 0);
    std::vector<std::thread> writers;
    for (int c = 0; c < kControllers; ++c) {
      writers.emplace_back([&, c] {
        start.arrive_and_wait();
        std::int64_t revision = 1;
        for (int i = 0; i < kWrites; ++i) {
          // Controller 0 also sends a stale revision each time: that write
          // fails with its conflict, inside whatever group it joined, and
          // takes no other write with it.
          if (c == 0) {
            StatusOr<std::int64_t> stale =
                store->UpdateControllerState(ids[0], kOwner, revision - 1, StateOfRevision(revision));
            if (!stale.ok() && stale.status().code() == StatusCode::kAborted) ++conflicts[0];
          }
          StatusOr<std::int64_t> next =
              store->UpdateControllerState(ids[static_cast<std::size_t>(c)], kOwner, revision, StateOfRevision(revision + 1));
          if (!next.ok()) {
            failures[static_cast<std::size_t>(c)] = next.status().ToString();
            return;
          }
          revision = *next;
        }
      });
    }
    for (std::thread& writer : writers) writer.join();
    for (int c = 0; c < kControllers; ++c) EXPECT_EQ(failures[static_cast<std::size_t>(c)], "") << c;
    EXPECT_EQ(conflicts[0], kWrites);
    const Store::CommitCounts after = store->commit_counts();
    EXPECT_EQ(after.writes - before.writes, static_cast<std::uint64_t>(kControllers * kWrites));
    // Eight threads contending for one store: with an fsync per commit some
    // of them share commits (without one a commit is too short for others
    // to pile up behind it, and sharing is rare).
    if (GetParam() == Durability::kPower) {
      EXPECT_LT(after.commits - before.commits, after.writes - before.writes);
    }
    EXPECT_GE((after.commits - before.commits) * SqliteStore::kLargestCommitGroup, after.writes - before.writes);
    std::printf("%d concurrent state writes in %llu commits\n", kControllers * kWrites,
                static_cast<unsigned long long>(after.commits - before.commits));
  }
  // All of it is on the disk, bit for bit.
  std::unique_ptr<Store> reopened = testing::OpenOrDie(dir.path(), Options());
  for (const std::string& id : ids) {
    StatusOr<ControllerRecord> read = reopened->GetController(id, kOwner);
    ASSERT_TRUE(read.ok());
    EXPECT_EQ(read->state.revision, kWrites + 1);
    EXPECT_EQ(Bits(read->state.plan), Bits(StateOfRevision(kWrites + 1).plan));
  }
}

// The cost of one durable step write on this machine. Disabled: a number to
// report, not a property to assert. Run with
//   drc_store_test --gtest_also_run_disabled_tests --gtest_filter='*Latency*'
TEST_P(StoreDurabilityTest, DISABLED_UpdateControllerStateLatency) {
  TempDir dir;
  StatusOr<std::unique_ptr<SqliteStore>> store = SqliteStore::Open(dir.path(), Options());
  ASSERT_TRUE(store.ok());
  // A realistic scenario set, which steps must not rewrite.
  StatusOr<ControllerRecord> created = (*store)->CreateController(DraftController(1000, 4));
  ASSERT_TRUE(created.ok());
  constexpr int kUpdates = 200;
  std::vector<double> microseconds;
  std::int64_t revision = 1;
  for (int i = 0; i < kUpdates; ++i) {
    const auto start = std::chrono::steady_clock::now();
    StatusOr<std::int64_t> next =
        (*store)->UpdateControllerState(created->id, kOwner, revision, StateOfRevision(revision + 1));
    const auto stop = std::chrono::steady_clock::now();
    ASSERT_TRUE(next.ok());
    revision = *next;
    microseconds.push_back(std::chrono::duration<double, std::micro>(stop - start).count());
  }
  std::sort(microseconds.begin(), microseconds.end());
  double total = 0;
  for (double value : microseconds) total += value;
  std::printf("UpdateControllerState x%d (synchronous=%s): mean %.1f us, median %.1f us, p95 %.1f us, max %.1f us\n",
              kUpdates, GetParam() == Durability::kPower ? "FULL" : "NORMAL", total / kUpdates, microseconds[kUpdates / 2], microseconds[kUpdates * 95 / 100],
              microseconds.back());
}

INSTANTIATE_TEST_SUITE_P(Durabilities, StoreDurabilityTest,
                         ::testing::Values(Durability::kPower, Durability::kProcess),
                         [](const ::testing::TestParamInfo<Durability>& info) {
                           return info.param == Durability::kPower ? "power" : "process";
                         });

}  // namespace
}  // namespace drc::store
