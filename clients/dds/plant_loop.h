#pragma once

// The simulated plant's control loop: measure x, ask the controller for u,
// apply u to the plant (x+ = (A + lambda I) x + B u + w), count the
// constraints met. The controller is remote (DDS) or in this process, so
// the two can be compared step for step.

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "common/status.h"
#include "solvers/mpc/closed_loop.h"

namespace drc::dds_client {

/// A controller's answer to one measured state.
struct ControllerAnswer {
  Eigen::VectorXd u;         ///< length m
  std::string status;        ///< "optimal", or the solve status of a fallback u
  double solve_time_ms = 0;  ///< on the solver
  double round_trip_ms = 0;  ///< as the plant saw it (0 in process)
  int attempts = 1;          ///< publications of the measurement
};

/// The controller under test. Step is called with x(0), x(1), ... of one
/// run; Reset starts the next run from x(0) with the same scenarios.
class ControllerUnderTest {
 public:
  virtual ~ControllerUnderTest() = default;
  /// u for `x`; a failed call (no answer, unknown controller) ends the loop.
  virtual StatusOr<ControllerAnswer> Step(const Eigen::VectorXd& x) = 0;
  /// z(0) = x(0) = `initial_state`, k = 0.
  virtual Status Reset(const Eigen::VectorXd& initial_state) = 0;
};

/// What the loop measured.
struct PlantLoopReport {
  ClosedLoopResult result;            ///< satisfaction, cost, ... over the runs
  std::vector<ClosedLoopRun> runs;    ///< each run's trajectories
  std::vector<double> round_trip_ms;  ///< one per step, all runs
  int republished = 0;                ///< measurements published more than once
};

/// Runs spec.runs runs of spec.steps steps against `controller`: run r's
/// plant is SimulatedPlant(spec, r), the very plant of the in-process closed
/// loop for the same seed. Only spec.controller (model, cost, constraints,
/// x(0)), the noise, the mismatch, runs, steps and seed are used: the
/// controller brings its own scenarios. `progress(run, step)` after each
/// step, if set.
StatusOr<PlantLoopReport> RunPlantLoop(const ClosedLoopSpec& spec, ControllerUnderTest& controller,
                                       const std::function<void(int, int)>& progress = {});

}  // namespace drc::dds_client
