#pragma once

// Support points of the kernel method (the kernel DRO of Nemmour, Schölkopf,
// Zhu, L4DC 2021): the finitely many points z where the majorant
// h(z) >= C(x, z) is enforced in place of every z of the uncertainty set. They are the scenarios plus a
// grid over the scenarios' bounding box grown by a margin.

#include <cstdint>
#include <string>

#include <Eigen/Dense>

#include "common/status.h"

namespace drc {

/// The most grid points SupportPoints adds; each is one constraint of the
/// kernel program, so this bounds the solver's size.
inline constexpr int kMaxSupportGridPoints = 50000;

/// How the grid around the scenarios is built.
struct SupportGridOptions {
  /// Points per dimension of the grid (dimension m <= 3); for m > 3 the grid
  /// would have points_per_dim^m points, so points_per_dim^3 uniform random
  /// points in the box are drawn instead. Must be in [2, 64].
  int points_per_dim = 7;
  /// How far the box extends beyond the scenarios' range in every
  /// coordinate, in the units of the uncertainty. Finite and >= 0.
  double margin = 1.0;
  /// Seed of the std::mt19937_64 that draws the random points for m > 3, so
  /// that a request gives the same support points every time.
  uint64_t seed = 1;

  /// OK when the options are usable for uncertainty of `dimension` m >= 1
  /// coordinates; otherwise invalid argument with an empty field and the
  /// reason as message. Besides the ranges above it requires
  /// points_per_dim^min(m, 3) <= kMaxSupportGridPoints. The default
  /// dimension 3 is the worst case, so a caller that does not know m yet
  /// gets a check valid for every m.
  Status Validate(int dimension = 3) const;
};

/// The number of grid points SupportPoints adds for `dimension` m:
/// points_per_dim^min(m, 3) (saturates at INT_MAX; 0 for m < 1 or
/// points_per_dim < 1).
int SupportGridPointCount(const SupportGridOptions& options, int dimension);

/// The support points as rows: first the scenarios (N x m) in their order,
/// then the grid, (N + G) x m with G = SupportGridPointCount(options, m).
/// Per coordinate j the box is [min_i xi_ij - margin, max_i xi_ij + margin].
/// For m <= 3 the grid is the tensor product of linspace(low_j, high_j,
/// points_per_dim), in row-major order (the last coordinate varies fastest);
/// for m > 3 it is points_per_dim^3 points drawn uniformly from the box by
/// std::mt19937_64(seed), coordinates of one point consecutively, each as
/// low + u (high - low) with u = (engine() >> 11) * 2^-53 in [0, 1) (not
/// std::uniform_real_distribution, whose algorithm differs between standard
/// libraries). A coordinate where all scenarios agree and margin = 0 yields
/// repeated points, which are harmless as constraints.
/// Returns the scenarios alone when there are none (no box), when an entry is
/// not finite, or when options.Validate(m) fails; callers validate
/// first.
Eigen::MatrixXd SupportPoints(const Eigen::MatrixXd& scenarios, const SupportGridOptions& options);

}  // namespace drc
