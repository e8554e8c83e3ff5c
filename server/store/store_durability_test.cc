// What the store promises about crashes: a state write that returned ok is
// on the disk, whatever kills the process afterwards.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "server/store/store.h"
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
  StatusOr<std::unique_ptr<Store>> store = Store::Open(data_dir, options);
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
    StatusOr<std::unique_ptr<Store>> store = Store::Open(dir.path(), Options());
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

    StatusOr<std::unique_ptr<Store>> reopened = Store::Open(dir.path(), Options());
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

// The cost of one durable step write on this machine. Disabled: a number to
// report, not a property to assert. Run with
//   drc_store_test --gtest_also_run_disabled_tests --gtest_filter='*Latency*'
TEST_P(StoreDurabilityTest, DISABLED_UpdateControllerStateLatency) {
  TempDir dir;
  StatusOr<std::unique_ptr<Store>> store = Store::Open(dir.path(), Options());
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
