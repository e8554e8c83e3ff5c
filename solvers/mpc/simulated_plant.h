#pragma once

// The plant of a closed-loop run, apart from its controller: so that the
// in-process closed loop (closed_loop.h) and a remote control client (the
// DDS plant of clients/dds) simulate exactly the same plant for a seed.

#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Dense>

#include "common/status.h"
#include "solvers/mpc/closed_loop.h"

namespace drc {

/// The random stream of `purpose` (0: offline scenarios, 1: plant noise) of
/// run `run` of a closed loop seeded `seed`: SplitMix64-mixed so that
/// neighbouring seeds or runs share no engine state.
std::uint64_t ClosedLoopStreamSeed(std::uint64_t seed, int run, int purpose);

/// x(k+1) = (A + lambda D) x(k) + B_p u(k) + w_p(k) for k < spec.steps, from
/// x(0) = the controller's initial state, with w_p drawn from (seed, run).
class SimulatedPlant {
 public:
  /// The plant of run `run` of `spec`; kInvalidArgument at "/plant/..." for
  /// a D or B_p of the wrong shape, or for a bad noise law.
  static StatusOr<SimulatedPlant> Create(const ClosedLoopSpec& spec, int run);

  /// x(k), length n.
  const Eigen::VectorXd& state() const { return x_; }
  /// k: the inputs applied so far.
  int step() const { return k_; }
  /// x(k)'Q x(k) + u'R u: the stage cost of applying `u` now.
  double StageCost(const Eigen::VectorXd& u) const;
  /// Applies u(k) (length m): x moves to x(k+1). kInvalidArgument for a u of
  /// the wrong length or not finite, kOutOfRange-like kInvalidArgument after
  /// spec.steps inputs.
  Status Apply(const Eigen::VectorXd& u);
  /// C_c(x(k), 0) <= 0 for each state constraint c of the controller.
  std::vector<bool> ConstraintsMet() const;

 private:
  SimulatedPlant() = default;
  Eigen::MatrixXd a_, b_, q_, r_;
  std::vector<StateConstraint> constraints_;
  ErrorScenarios noise_;
  Eigen::VectorXd x_;
  int k_ = 0;
  int steps_ = 0;
};

/// A controller's answer inside a closed loop.
struct LoopControl {
  Eigen::VectorXd u;         ///< u(k), length m
  bool optimal = true;       ///< false counts a failed step
  double solve_time_ms = 0;
  /// z(k+1) after the step, length n; empty when the controller's nominal
  /// state is not visible (a remote controller): ClosedLoopRun::nominal
  /// then stays empty.
  Eigen::VectorXd nominal;
  /// The step's adaptation (inactive when off or not visible).
  AdaptationReport adaptation;
};

/// Run `run` of `spec` against any controller: `control(x(k), k)` gives
/// u(k) (a failed call ends the run with its Status), the plant is
/// SimulatedPlant(spec, run). `initial_nominal` is z(0) if known (else empty).
StatusOr<ClosedLoopRun> SimulatePlantRun(
    const ClosedLoopSpec& spec, int run,
    const std::function<StatusOr<LoopControl>(const Eigen::VectorXd& x, int k)>& control,
    const Eigen::VectorXd& initial_nominal = {});

}  // namespace drc
