#pragma once

#include <Eigen/Dense>

#include <cstdint>
#include <utility>
#include <vector>

#include "common/status.h"

namespace drc {

/// Most error trajectories N_s in one set.
inline constexpr int kMaxErrorScenarioCount = 100000;
/// Largest last time index of a sampled set.
inline constexpr int kMaxErrorScenarioSteps = 100000;
/// Most stored numbers count * (steps + 1) * n: 400 MB of doubles.
inline constexpr long long kMaxErrorScenarioValues = 50000000;

/// Where the additive disturbance w of x+ = A x + B u + w comes from.
enum class NoiseModelKind {
  kGaussian,   ///< w ~ N(0, covariance).
  kBootstrap,  ///< w drawn uniformly with replacement from the rows of `samples`.
};

/// The disturbance distribution used to sample error trajectories. Plain
/// value type; only the matrix named by `kind` is read.
struct NoiseModel {
  /// Which of the two matrices below describes the noise.
  NoiseModelKind kind = NoiseModelKind::kGaussian;
  /// kGaussian: n x n, symmetric positive semidefinite (singular allowed; the
  /// noise then stays in its range).
  Eigen::MatrixXd covariance;
  /// kBootstrap: one observed disturbance per row, n columns, at least one row.
  Eigen::MatrixXd samples;

  /// A zero-mean Gaussian model with `covariance`.
  static NoiseModel Gaussian(Eigen::MatrixXd covariance);
  /// A bootstrap model over the rows of `samples`.
  static NoiseModel Bootstrap(Eigen::MatrixXd samples);

  /// Checks the model for state dimension `dimension`: shape, finiteness,
  /// symmetry to a relative 1e-9 and eigenvalues >= -1e-12 * the largest.
  /// Fails with kInvalidArgument at "/noise/covariance" or "/noise/samples".
  Status Validate(int dimension) const;
};

/// How many error trajectories to sample and how long.
struct ErrorScenarioOptions {
  /// Number of trajectories N_s, in [1, 100000].
  int count = 0;
  /// Last time index; each trajectory has steps + 1 states e(0..steps). In
  /// [0, 100000], with count * (steps + 1) * n <= 5e7.
  int steps = 0;
  /// Seed of the std::mt19937_64 engine; equal seeds give identical numbers
  /// on every platform with the same libm.
  std::uint64_t seed = 0;
};

/// The offline error scenarios of tube MPC: N_s trajectories of the error
/// e(t+1) = Phi e(t) + w(t), e(0) = 0, stored by time step. Immutable once
/// built; cheap to move, copies the numbers on copy.
class ErrorScenarios {
 public:
  /// An empty set (count() == 0), only to be assigned over; At must not be
  /// called on it.
  ErrorScenarios() = default;

  /// Number of trajectories N_s.
  int count() const { return by_step_.empty() ? 0 : static_cast<int>(by_step_.front().rows()); }
  /// Last stored time index (0 for FromSamples).
  int steps() const { return by_step_.empty() ? 0 : static_cast<int>(by_step_.size()) - 1; }
  /// State dimension n.
  int dimension() const { return by_step_.empty() ? 0 : static_cast<int>(by_step_.front().cols()); }

  /// The scenarios of time t, N_s x n (row j = e^j(t)). t beyond steps()
  /// returns the last step (the `stationary` reuse, and the natural choice
  /// for an error distribution that has settled); negative t returns step 0.
  /// The reference lives as long as this object.
  const Eigen::MatrixXd& At(int t) const;

  /// All steps; by_step()[t] is At(t) for t <= steps().
  const std::vector<Eigen::MatrixXd>& by_step() const { return by_step_; }

  /// Samples options.count trajectories through `closed_loop` (n x n, finite)
  /// for options.steps steps. The draws are made step by step, scenario by
  /// scenario within a step, so a longer run with the same seed extends the
  /// same trajectories. Gaussian noise is L z with L L' = covariance from an
  /// eigen-decomposition (eigenvalues within 1e-12 of the largest treated as
  /// zero) and z standard normal by the Marsaglia polar method on the
  /// engine's raw output, so no standard-library distribution is involved.
  /// Fails with kInvalidArgument naming its argument (argument_path.h):
  /// "closed_loop" (shape, finiteness, overflowing trajectories),
  /// "noise.covariance" or "noise.samples", "options.count" or
  /// "options.steps"; with kResourceExhausted at "options.count" beyond 5e7
  /// stored numbers.
  static StatusOr<ErrorScenarios> Sample(const Eigen::MatrixXd& closed_loop, const NoiseModel& noise,
                                         const ErrorScenarioOptions& options);

  /// User-supplied error scenarios (one per row, 1 to 64 columns, 1 to 100000 rows,
  /// finite) used for every step: steps() == 0. Fails with kInvalidArgument
  /// at "samples".
  static StatusOr<ErrorScenarios> FromSamples(const Eigen::MatrixXd& samples);

  /// The numbers in row-major order by step, then scenario, then coordinate:
  /// element (t, j, i) at ((t * count + j) * dimension + i). Together with
  /// count, steps and dimension this is everything needed to rebuild the set.
  std::vector<double> Flatten() const;

  /// Inverse of Flatten; bit-exact. Fails with kInvalidArgument at
  /// "values" when the sizes are out of range, `values` has the wrong
  /// length or holds a non-finite number.
  static StatusOr<ErrorScenarios> Unflatten(int count, int steps, int dimension, const std::vector<double>& values);

 private:
  explicit ErrorScenarios(std::vector<Eigen::MatrixXd> by_step) : by_step_(std::move(by_step)) {}

  std::vector<Eigen::MatrixXd> by_step_;
};

}  // namespace drc
