#pragma once

// The controller and experiment operations of drcd, transport-free: they
// run inside a single-threaded solver worker process (drcd forks them; see worker_operations.h), take
// the request model (api/controller_model.h) and the state the daemon
// persists, and give back the response model plus the new state to persist.
//
// Persistence contract (what makes "kill -9 and restart gives exactly the
// next step" true): a controller is fully determined by
//   - its create request (spec_json, stored byte-for-byte),
//   - its error scenarios (ScenarioMatrix, drawn once at create),
//   - its step state (ControllerStateSnapshot, rewritten by every step),
// and a controller rebuilt from those three computes bit-identical steps to
// the one a worker kept in memory (ControllerCache's test checks it with
// EXPECT_EQ on the doubles).
//
// Scenario time window: a sampled persistent controller stores the error
// scenarios e(0..2N) for horizon N (ControllerScenarioSteps). Stage i of
// step k is tightened with e(k + i) while k + i <= 2N, i.e. exactly
// time-varying for the first N steps, and with e(2N) beyond
// (ErrorScenarios::At clamps): the error e(t) = sum_s Phi^s w converges
// geometrically to its stationary law, and after 2N steps of a stable Phi it
// is as settled as the horizon itself assumes (for the paper's double
// integrator rho(Phi)^(2N) ~ 6e-8 at N = 10). Supplied error_samples are
// stationary (one time index). Experiments sample T + N per run instead
// (SimulateClosedLoopRun), since their length is known.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <list>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <Eigen/Dense>

#include "api/controller_model.h"
#include "common/status.h"
#include "solvers/mpc/closed_loop.h"
#include "solvers/mpc/error_scenarios.h"
#include "solvers/mpc/tube_controller.h"

namespace drc::operations {

/// An absolute point in time after which a job's solves must stop; unset
/// means no deadline beyond the request's own options.
using Deadline = std::optional<std::chrono::steady_clock::time_point>;

/// The last time index of a sampled persistent controller's scenarios:
/// 2 * horizon (see the file comment).
int ControllerScenarioSteps(int horizon);

/// The error scenarios as the store keeps them (ControllerRecord's
/// scenario_rows, scenario_cols, scenarios): one row per time index t =
/// 0..steps, each row the count error vectors of that time side by side,
/// so rows = steps + 1, cols = count * n and element (t, j, i) is at
/// values[(t * count + j) * n + i] -- exactly ErrorScenarios::Flatten(). Only
/// the state dimension n (from the spec) is needed to read it back.
struct ScenarioMatrix {
  int rows = 0;                ///< steps + 1
  int cols = 0;                ///< count * n
  std::vector<double> values;  ///< rows * cols numbers, row-major
};

/// The store layout of `scenarios`.
ScenarioMatrix FlattenScenarios(const ErrorScenarios& scenarios);
/// Inverse of FlattenScenarios for state dimension `state_dimension`;
/// bit-exact. Fails with kInvalidArgument at "/scenarios" on sizes that do
/// not fit.
StatusOr<ErrorScenarios> UnflattenScenarios(const ScenarioMatrix& matrix, int state_dimension);

/// The part of a controller every step rewrites, in the store's layout
/// (field for field store::ControllerStateRecord without its revision).
///
/// `plan` is the previous solve's primal-dual point (NlpWarmStart), empty
/// when has_plan is false, else
///   [num_variables, num_constraints, w (num_variables),
///    bound_lower_multipliers (num_variables),
///    bound_upper_multipliers (num_variables),
///    constraint_multipliers (num_constraints)]
/// with the two sizes as exact integer-valued doubles, so the plan can be
/// read back without building the NLP first.
struct ControllerStateSnapshot {
  std::int64_t step = 0;        ///< k of the next step
  std::vector<double> nominal;  ///< z(k), length n
  bool has_plan = false;        ///< a previous solution exists
  std::vector<double> plan;     ///< see above
  /// The residual window of an adaptive controller (ResidualWindow::Flatten),
  /// empty when adaptation is off.
  std::vector<double> adaptation;
};

/// `state` in the store layout.
ControllerStateSnapshot SnapshotState(const TubeControllerState& state);
/// A 64-bit digest of every bit of `state` (FNV-1a over its step, has_plan
/// and the doubles' bit patterns, word by word). drcd sends it instead of
/// the state when it asks a worker to step a controller the worker may hold
/// (ControllerCache::Holds): equal digests at one revision of one controller
/// mean the same state but for a 2^-64 chance.
std::uint64_t StateDigest(const ControllerStateSnapshot& state);
/// Inverse of SnapshotState; bit-exact. Fails with kInvalidArgument at
/// "/state/..." when the layout does not hold together (the controller's
/// RestoreState then checks that the sizes fit its program).
StatusOr<TubeControllerState> ParseSnapshot(const ControllerStateSnapshot& snapshot);

/// The solver's spec of a controller body, without its scenarios: the
/// constraints built with request_builder (errors at
/// "/constraints/i/constraint/...", "/constraints/i/method"), the options
/// from the request's, the adaptation with the model's noise and the body's
/// seed. Shapes across fields are checked by TubeController::Create.
StatusOr<TubeControllerSpec> BuildTubeControllerSpec(const api::ControllerBodySpec& body);
/// The noise model of a noise spec (validated later by its users).
NoiseModel BuildNoiseModel(const api::NoiseSpec& noise);

/// A controller built from a create request, with what the daemon stores.
struct BuiltController {
  std::unique_ptr<TubeController> controller;  ///< at step 0
  api::ControllerView view;                    ///< id empty: the store assigns it
  ScenarioMatrix scenarios;                    ///< to store once
  ControllerStateSnapshot state;               ///< to store: step 0, z(0) = x(0), no plan
};

/// Validates the request, solves the DARE, samples the error scenarios
/// (count or level/beta via ChooseScenarioCount, through Phi = A + B K,
/// seeded by `seed`, for ControllerScenarioSteps(horizon)) or takes
/// error_samples as given, and creates the TubeController. Errors carry the
/// request's JSON pointers ("/system/A", "/scenarios/error_samples",
/// "/constraints/0/method", "/noise/covariance", ...).
StatusOr<BuiltController> BuildController(const api::ControllerCreateRequest& request);

/// The controller from its request and stored scenarios, at step 0 (the
/// rebuild half of BuildController: no sampling).
StatusOr<std::unique_ptr<TubeController>> RebuildController(const api::ControllerCreateRequest& request,
                                                            ErrorScenarios scenarios);

/// The Controller view of `controller` as it is now, with `id`.
api::ControllerView DescribeController(const TubeController& controller, const std::string& id);

/// The response model of one control step.
api::StepResponse ToStepResponse(const ControlStep& step);

/// What the store holds of a controller beyond its state: enough to rebuild it.
struct StoredController {
  std::string spec_json;   ///< the create request text, as stored
  ScenarioMatrix scenarios;  ///< the stored error scenarios
};

/// The answer of ControllerCache::Step.
struct StepOutcome {
  api::StepResponse response;     ///< the answer to send
  ControllerStateSnapshot state;  ///< the new state to persist (revision + 1)
  bool rebuilt = false;           ///< the controller was rebuilt rather than taken from the cache
  bool restored = false;          ///< a stale cached controller took the job's state
};

/// The answer of ControllerCache::Reset.
struct ResetOutcome {
  api::ControllerView controller;  ///< after the reset, with the id
  ControllerStateSnapshot state;   ///< to persist: step 0, z(0) = x(0), no plan
};

/// Default number of controllers a worker keeps built.
inline constexpr std::size_t kDefaultControllerCacheCapacity = 32;

/// The built controllers of one worker process, least recently used first
/// out. An entry is the controller a worker last stepped or reset, tagged
/// with the revision its state will have once the daemon has stored it
/// (the revision of the job plus one, as Store::UpdateControllerState
/// returns). A job is served from the cache only if its (id, revision)
/// matches an entry and its state equals the entry's bit for bit; otherwise
/// the controller is rebuilt from the stored spec and scenarios and the
/// job's state is restored into it. Either way the answer is the same, bit
/// for bit. Not thread-safe (one worker, one thread).
class ControllerCache {
 public:
  /// A cache of at most `capacity` controllers (at least 1).
  explicit ControllerCache(std::size_t capacity = kDefaultControllerCacheCapacity);


  /// One control step of controller `controller_id` whose stored state is
  /// `state` at `revision`, at measurement `x`. `state` may be null only
  /// when Holds(controller_id, revision, digest of the stored state) is
  /// true (the cached controller's own state is the stored one); `stored`
  /// may be null only when Contains is true. Every solve stops at `deadline` (status
  /// time_limit, with the documented fallback); a deadline already passed
  /// fails with kDeadlineExceeded before solving. Errors: kInvalidArgument
  /// at "/x" for a bad measurement; kInternal when the stored parts do not
  /// rebuild (they were valid at create); the stored parts' own problems
  /// otherwise.
  StatusOr<StepOutcome> Step(const std::string& controller_id, std::int64_t revision, const StoredController* stored,
                             const ControllerStateSnapshot* state, const Eigen::VectorXd& x, Deadline deadline = {});

  /// Starts controller `controller_id` again from `initial_state` (k = 0,
  /// z(0) = x0, no plan; the scenarios stay). `stored` may be null only
  /// when the controller is cached (at any revision: a reset replaces the
  /// whole state). Fails at "/initial_state"
  /// for a bad state.
  StatusOr<ResetOutcome> Reset(const std::string& controller_id, std::int64_t revision, const StoredController* stored,
                               const Eigen::VectorXd& initial_state);

  /// Drops controller `controller_id` (after a delete); no-op if absent.
  void Forget(const std::string& controller_id);

  /// Number of cached controllers.
  std::size_t size() const { return entries_.size(); }
  /// The most controllers kept.
  std::size_t capacity() const { return capacity_; }
  /// Whether `controller_id` is cached, at any revision: then a step or
  /// reset needs no stored spec and scenarios. A controller another worker
  /// stepped since (its entry is stale) takes the job's state, which fully
  /// determines its next step, instead of being rebuilt: steps of one
  /// controller may alternate between workers at the cost of a state copy.
  bool Contains(const std::string& controller_id) const { return index_.count(controller_id) != 0; }
  /// Whether the cached `controller_id` holds the state stored at
  /// `revision` whose StateDigest is `digest`: the state this cache's last
  /// step or reset of it produced, which the daemon then stored as
  /// `revision`. Then a step needs neither the state nor the stored parts.
  bool Holds(const std::string& controller_id, std::int64_t revision, std::uint64_t digest) const;

 private:
  struct Entry {
    std::string id;
    std::int64_t next_revision = 0;
    /// StateDigest of the controller's state, once known (a step, a reset
    /// or a job's state set it).
    std::optional<std::uint64_t> digest;
    std::unique_ptr<TubeController> controller;
    double own_time_limit_s = 0;  // the spec's limit; a job's deadline may lower it per step
  };
  using EntryList = std::list<Entry>;

  /// The cached entry of (id, revision), moved to the front, or null.
  Entry* Find(const std::string& controller_id, std::int64_t revision);
  /// The controller to serve a job: cached (given `state` if stale), or
  /// rebuilt from `stored`.
  StatusOr<Entry*> Acquire(const std::string& controller_id, std::int64_t revision, const StoredController* stored,
                           const ControllerStateSnapshot* state, bool* rebuilt, bool* restored);
  /// Stores a built controller at the front, evicting the least recently used.
  Entry* Insert(std::string controller_id, std::unique_ptr<TubeController> controller);

  std::size_t capacity_;
  EntryList entries_;  // most recently used first
  std::unordered_map<std::string, EntryList::iterator> index_;
};

/// The closed-loop spec of an experiment request: the controller body as
/// in BuildController, the plant, runs, steps and seed.
StatusOr<ClosedLoopSpec> BuildClosedLoopSpec(const api::ExperimentCreateRequest& request);

/// Options of one experiment chunk.
struct ExperimentChunkOptions {
  /// Also report each run's states, nominal states and inputs.
  bool include_trajectories = false;
  /// > 0: thin each reported run's trajectories by a stride so that they
  /// hold at most this many numbers together (0: every step).
  int trajectory_values = 0;
  /// Each run's solves stop at the deadline; a run during which it passed
  /// is dropped (its result would depend on the deadline) and the chunk
  /// ends incomplete.
  Deadline deadline;
};

/// What a chunk produced: runs first_run, first_run + 1, ... in order.
struct ExperimentChunk {
  std::vector<api::ClosedLoopRunModel> runs;
  /// False when the deadline cut the chunk short: runs.size() < run_count.
  bool complete = true;
};

/// Runs first_run .. first_run + run_count - 1 of the experiment
/// (SimulateClosedLoopRun; each run draws its own numbers from (seed, run),
/// so chunks may be computed anywhere, in any order). Fails with
/// kInvalidArgument at "/first_run" or "/run_count" when the range is not
/// inside [0, runs), the request's own errors at its JSON pointers, and
/// kDeadlineExceeded when the deadline passed before the first run finished.
StatusOr<ExperimentChunk> RunExperimentChunk(const api::ExperimentCreateRequest& request, int first_run,
                                             int run_count, const ExperimentChunkOptions& options = {});

/// The model of one simulated run (trajectories only when asked for,
/// thinned to at most `trajectory_values` numbers when that is > 0).
api::ClosedLoopRunModel ToRunModel(const ClosedLoopRun& run, int run_index, bool include_trajectories,
                                   int trajectory_values = 0);

/// The stride that thins (T + 1) rows of states and nominal states (n
/// each) and T rows of inputs (m each) to at most `budget` numbers (>= 1;
/// 1 when `budget` <= 0 or they fit).
int TrajectoryStride(int steps, int state_dimension, int input_dimension, int budget);

/// The experiment result over decoded runs (AggregateClosedLoop). Fails
/// with kInvalidArgument at "/runs/i/..." when the runs disagree in steps
/// or constraints or a run is inconsistent with itself.
StatusOr<api::ClosedLoopResultModel> AggregateClosedLoopRuns(const std::vector<api::ClosedLoopRunModel>& runs);

}  // namespace drc::operations
