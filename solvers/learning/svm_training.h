#pragma once

// Learning an SVM constraint from labeled states (paper section 4, "Learned
// SVM constraint", and Remark rem:SVM): libsvm's C-SVC with the Gaussian (RBF)
// kernel, converted into an SvmConstraint whose sign follows the paper,
// C(x) <= 0 exactly where the classifier predicts the safe label +1.

#include <cstdint>
#include <memory>
#include <string>

#include <Eigen/Dense>

#include "common/status.h"
#include "solvers/constraints/svm_constraint.h"

namespace drc {

/// The most training samples TrainSvmConstraint accepts: libsvm's solver is
/// roughly quadratic in the count, and a larger set is not a learned
/// constraint anyone waits for inside a request.
inline constexpr int kMaxSvmTrainingSamples = 20000;

/// The libsvm parameters of TrainSvmConstraint (C-SVC, RBF kernel). The
/// defaults suit states of the double integrator measured in their own
/// units (positions and velocities of order 1 to 10).
struct SvmTrainingOptions {
  /// gamma of k(a, b) = exp(-gamma ||a - b||^2), in 1 / (units of x)^2;
  /// finite and > 0. 0.5 is a kernel width sigma = 1 / sqrt(2 gamma) = 1
  /// state unit: narrow enough to follow a boundary that bends over a few
  /// units, wide enough that a few hundred samples cover the plane.
  double gamma = 0.5;
  /// The soft-margin penalty C of C-SVC; finite and > 0. Large enough (10)
  /// that a separable set is separated, small enough to keep the dual
  /// coefficients, and with them the RKHS norm the `rkhs_norm` tightening
  /// charges, moderate.
  double cost = 10;
  /// libsvm's stopping tolerance on the KKT violation (its `eps`); finite, > 0.
  double tolerance = 1e-3;
  /// libsvm's kernel cache in MB; finite and > 0. Only speed depends on it.
  double cache_megabytes = 100;
  /// libsvm's shrinking heuristic; only speed depends on it.
  bool shrinking = true;

  /// OK when every field is in range; otherwise invalid argument at
  /// "/<field>" with a message starting with the field's name ("gamma must
  /// be ..."), the first such field in declaration order.
  Status Validate() const;
};

/// Trains a C-SVC with the RBF kernel on `samples` (N x d, one sample per
/// row, 1 <= N <= kMaxSvmTrainingSamples) and `labels` (length N, +1 safe,
/// -1 unsafe, both present) and returns its decision function as an
/// SvmConstraint C(x, xi) evaluated at x + xi, signed so that C <= 0 where
/// libsvm predicts +1 (on the measure-zero set C == 0 libsvm says -1; the
/// constraint calls it safe). The support vectors, coefficients and
/// intercept are copied out of the libsvm model, which is freed before
/// returning. Prints nothing: it installs a hook that discards libsvm's
/// progress output, which stays installed for the whole process (libsvm has
/// one global print hook). Thread-safe; concurrent calls train one at a
/// time, because they share that hook. Fails with kInvalidArgument at
/// "/samples" (no rows or no columns), "/samples/i/k" (non-finite),
/// "/labels" (length differs from N, or only one class present),
/// "/labels/i" (not +1 or -1) or "/options/<field>" (Validate fails); with
/// kResourceExhausted at "/samples" above kMaxSvmTrainingSamples rows; with
/// kInternal if libsvm rejects the problem or returns a model without
/// support vectors.
StatusOr<std::unique_ptr<SvmConstraint>> TrainSvmConstraint(const Eigen::MatrixXd& samples,
                                                            const Eigen::VectorXi& labels,
                                                            const SvmTrainingOptions& options);

/// The true boundary of the artificial data set: the safe states are those
/// with x2 >= ArtificialSvmBoundary(x1) = -2.5 + 0.75 sin(x1 / 2).
///
/// Why this curve: from x0 = (10, 0) the unconstrained LQR of the double
/// integrator dives to x2 = -4.3 near x1 = 8, so a floor between -3.25 and
/// -1.75 is active over the whole approach x1 in [1, 10], like C_exp; the
/// sine (period 4 pi, about 12.6 state units) makes it bend both ways there,
/// so a linear classifier could not learn it, yet it is smooth on the scale
/// of the default kernel width, so an RBF SVM can.
double ArtificialSvmBoundary(double x1);

/// +1 (safe) when x2 >= ArtificialSvmBoundary(x1), else -1.
int ArtificialSvmLabel(double x1, double x2);

/// Which samples ArtificialSvmDataset draws.
struct ArtificialSvmDatasetOptions {
  /// Number of samples N, in [2, kMaxSvmTrainingSamples].
  int count = 600;
  /// Seed of the std::mt19937_64 engine.
  std::uint64_t seed = 1;
  /// The box, in state units. The default [-3, 13] x [-14, 3] holds the
  /// closed loop from x0 = (10, 0) under the paper's noise with a margin of
  /// a few noise standard deviations, and both sides of the boundary. It
  /// reaches far below the boundary because an RBF decision function decays
  /// to its intercept away from the data: with a thin unsafe band under the
  /// boundary, the MPC (|u| <= 10 changes x2 by up to 10 per step) jumped
  /// across it into the "safe" void beneath. Bounds must be finite with
  /// lower < upper.
  double x1_lower = -3;
  double x1_upper = 13;
  double x2_lower = -14;
  double x2_upper = 3;

  /// OK when the fields are in range; otherwise invalid argument at
  /// "/<field>" with a message starting with the field's name.
  Status Validate() const;
};

/// Labeled states for TrainSvmConstraint.
struct SvmDataset {
  Eigen::MatrixXd samples;  ///< N x 2, one state (x1, x2) per row
  Eigen::VectorXi labels;   ///< length N, ArtificialSvmLabel of each row
};

/// The artificial data set of the paper's learned SVM constraint, which the
/// paper does not specify: `count` states uniform in the options' box,
/// labeled without noise by ArtificialSvmLabel. Deterministic in the seed on
/// every platform: the uniforms are the engine's top 53 bits scaled to
/// [0, 1), no standard-library distribution, x1 before x2 for each sample.
/// A box too small to contain both labels is not rejected here;
/// TrainSvmConstraint rejects the one-class set it gives. Fails with
/// kInvalidArgument at "/<field>" when options.Validate() fails.
StatusOr<SvmDataset> ArtificialSvmDataset(const ArtificialSvmDatasetOptions& options);

}  // namespace drc
