#include "solvers/mpc/error_scenarios.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace drc {
namespace {

Eigen::MatrixXd Matrix(int rows, int cols, std::initializer_list<double> values) {
  Eigen::MatrixXd matrix(rows, cols);
  auto it = values.begin();
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) matrix(i, j) = *it++;
  }
  return matrix;
}

ErrorScenarios SampleOrDie(const Eigen::MatrixXd& closed_loop, const NoiseModel& noise, int count, int steps,
                           std::uint64_t seed) {
  StatusOr<ErrorScenarios> scenarios = ErrorScenarios::Sample(closed_loop, noise, {count, steps, seed});
  EXPECT_TRUE(scenarios.ok()) << scenarios.status().ToString();
  return std::move(scenarios).value();
}

const Eigen::MatrixXd kClosedLoop = Matrix(2, 2, {0.7, 0.2, -0.1, 0.5});
const Eigen::MatrixXd kCovariance = Matrix(2, 2, {2.0, 0.6, 0.6, 1.0});

TEST(ErrorScenarios, SameSeedGivesIdenticalNumbers) {
  const NoiseModel noise = NoiseModel::Gaussian(kCovariance);
  const ErrorScenarios first = SampleOrDie(kClosedLoop, noise, 50, 8, 7);
  const ErrorScenarios again = SampleOrDie(kClosedLoop, noise, 50, 8, 7);
  const ErrorScenarios other = SampleOrDie(kClosedLoop, noise, 50, 8, 8);
  EXPECT_EQ(first.Flatten(), again.Flatten());
  EXPECT_NE(first.Flatten(), other.Flatten());
  EXPECT_EQ(first.count(), 50);
  EXPECT_EQ(first.steps(), 8);
  EXPECT_EQ(first.dimension(), 2);
  // Draws go step by step, so a longer run extends the same trajectories.
  const ErrorScenarios longer = SampleOrDie(kClosedLoop, noise, 50, 12, 7);
  for (int t = 0; t <= 8; ++t) EXPECT_EQ(longer.At(t), first.At(t)) << t;

  const NoiseModel bootstrap = NoiseModel::Bootstrap(Matrix(3, 2, {1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(SampleOrDie(kClosedLoop, bootstrap, 20, 5, 3).Flatten(),
            SampleOrDie(kClosedLoop, bootstrap, 20, 5, 3).Flatten());
  EXPECT_NE(SampleOrDie(kClosedLoop, bootstrap, 20, 5, 3).Flatten(),
            SampleOrDie(kClosedLoop, bootstrap, 20, 5, 4).Flatten());
}

TEST(ErrorScenarios, StartsAtZeroAndFollowsTheRecursion) {
  const Eigen::MatrixXd samples = Matrix(4, 2, {0.1, -0.2, 0.3, 0.05, -0.4, 0.0, 0.25, 0.25});
  const ErrorScenarios scenarios = SampleOrDie(kClosedLoop, NoiseModel::Bootstrap(samples), 30, 10, 11);
  EXPECT_EQ(scenarios.At(0), Eigen::MatrixXd::Zero(30, 2));
  for (int t = 0; t < scenarios.steps(); ++t) {
    for (int j = 0; j < scenarios.count(); ++j) {
      const Eigen::RowVectorXd previous = scenarios.At(t).row(j);
      const Eigen::RowVectorXd noise = scenarios.At(t + 1).row(j) - (kClosedLoop * previous.transpose()).transpose();
      double closest = std::numeric_limits<double>::infinity();
      for (int row = 0; row < samples.rows(); ++row) {
        closest = std::min(closest, (noise - samples.row(row)).cwiseAbs().maxCoeff());
      }
      EXPECT_LT(closest, 1e-15) << "t = " << t << ", j = " << j;
    }
  }
}

TEST(ErrorScenarios, BootstrapDrawsOnlySuppliedRowsUniformly) {
  const Eigen::MatrixXd samples = Matrix(5, 3, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15});
  const int count = 20000;
  // Phi = 0 makes e(1) the first noise draw itself, bit for bit.
  const ErrorScenarios scenarios =
      SampleOrDie(Eigen::MatrixXd::Zero(3, 3), NoiseModel::Bootstrap(samples), count, 1, 5);
  std::vector<int> hits(5, 0);
  for (int j = 0; j < count; ++j) {
    int matched = -1;
    for (int row = 0; row < 5; ++row) {
      if (scenarios.At(1).row(j) == samples.row(row)) matched = row;
    }
    ASSERT_GE(matched, 0) << "row " << j << " is not a supplied sample";
    ++hits[matched];
  }
  const double standard_error = std::sqrt(count * 0.2 * 0.8);
  for (int row = 0; row < 5; ++row) EXPECT_NEAR(hits[row], 0.2 * count, 5 * standard_error) << row;
}

TEST(ErrorScenarios, GaussianNoiseMatchesCovariance) {
  const int count = 20000;
  const int steps = 3;
  const ErrorScenarios scenarios =
      SampleOrDie(Eigen::MatrixXd::Zero(2, 2), NoiseModel::Gaussian(kCovariance), count, steps, 99);
  // With Phi = 0 every step holds independent draws of w.
  Eigen::MatrixXd draws(count * steps, 2);
  for (int t = 1; t <= steps; ++t) draws.middleRows((t - 1) * count, count) = scenarios.At(t);
  const double total = draws.rows();
  const Eigen::RowVectorXd mean = draws.colwise().mean();
  const Eigen::MatrixXd second_moment = draws.transpose() * draws / total;
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(mean(i), 0.0, 5 * std::sqrt(kCovariance(i, i) / total)) << i;
    for (int k = 0; k < 2; ++k) {
      // Var(w_i w_k) = S_ii S_kk + S_ik^2 for a zero-mean Gaussian.
      const double variance = kCovariance(i, i) * kCovariance(k, k) + kCovariance(i, k) * kCovariance(i, k);
      EXPECT_NEAR(second_moment(i, k), kCovariance(i, k), 5 * std::sqrt(variance / total)) << i << k;
    }
  }
}

TEST(ErrorScenarios, ScalarErrorVarianceAccumulates) {
  // e(t) = sum_{s<t} phi^(t-1-s) w(s), so Var e(t) = sigma^2 sum_{k<t} phi^(2k).
  const double phi = 0.8;
  const double sigma_squared = 0.5;
  const int count = 20000;
  const int steps = 6;
  const ErrorScenarios scenarios =
      SampleOrDie(Matrix(1, 1, {phi}), NoiseModel::Gaussian(Matrix(1, 1, {sigma_squared})), count, steps, 1234);
  double expected = 0;
  for (int t = 1; t <= steps; ++t) {
    expected += sigma_squared * std::pow(phi, 2 * (t - 1));
    const double variance = scenarios.At(t).squaredNorm() / count;
    EXPECT_NEAR(variance, expected, 5 * expected * std::sqrt(2.0 / count)) << t;
  }
}

TEST(ErrorScenarios, SingularCovarianceStaysInItsRange) {
  Eigen::Vector3d direction(1.0, 2.0, -1.0);
  const Eigen::MatrixXd covariance = 0.3 * direction * direction.transpose();
  const int count = 20000;
  const ErrorScenarios scenarios =
      SampleOrDie(Eigen::MatrixXd::Zero(3, 3), NoiseModel::Gaussian(covariance), count, 1, 42);
  const Eigen::Vector3d unit = direction.normalized();
  double along_squared = 0;
  for (int j = 0; j < count; ++j) {
    const Eigen::Vector3d w = scenarios.At(1).row(j).transpose();
    const Eigen::Vector3d orthogonal = w - unit.dot(w) * unit;
    EXPECT_LT(orthogonal.norm(), 1e-14 * (1 + w.norm())) << j;
    along_squared += unit.dot(w) * unit.dot(w);
  }
  const double expected = 0.3 * direction.squaredNorm();  // variance along the direction
  EXPECT_NEAR(along_squared / count, expected, 5 * expected * std::sqrt(2.0 / count));
}

TEST(ErrorScenarios, FlattenRoundTripIsExact) {
  const ErrorScenarios scenarios = SampleOrDie(kClosedLoop, NoiseModel::Gaussian(kCovariance), 7, 4, 3);
  const std::vector<double> values = scenarios.Flatten();
  ASSERT_EQ(values.size(), 7u * 5u * 2u);
  // Element (t, j, i) sits at ((t * count + j) * dimension + i).
  EXPECT_EQ(values[(3 * 7 + 5) * 2 + 1], scenarios.At(3)(5, 1));
  const StatusOr<ErrorScenarios> restored = ErrorScenarios::Unflatten(7, 4, 2, values);
  ASSERT_TRUE(restored.ok()) << restored.status().ToString();
  EXPECT_EQ(restored->count(), 7);
  EXPECT_EQ(restored->steps(), 4);
  EXPECT_EQ(restored->dimension(), 2);
  for (int t = 0; t <= 4; ++t) EXPECT_EQ(restored->At(t), scenarios.At(t)) << t;
  EXPECT_EQ(restored->Flatten(), values);
}

TEST(ErrorScenarios, AtClampsBeyondTheLastStep) {
  const ErrorScenarios scenarios = SampleOrDie(kClosedLoop, NoiseModel::Gaussian(kCovariance), 5, 3, 1);
  EXPECT_EQ(&scenarios.At(4), &scenarios.At(3));
  EXPECT_EQ(&scenarios.At(1000), &scenarios.At(3));
  EXPECT_EQ(&scenarios.At(-1), &scenarios.At(0));
  EXPECT_NE(scenarios.At(3), scenarios.At(2));

  const Eigen::MatrixXd samples = Matrix(3, 2, {1, 2, 3, 4, 5, 6});
  const StatusOr<ErrorScenarios> supplied = ErrorScenarios::FromSamples(samples);
  ASSERT_TRUE(supplied.ok());
  EXPECT_EQ(supplied->steps(), 0);
  EXPECT_EQ(supplied->count(), 3);
  EXPECT_EQ(supplied->At(0), samples);
  EXPECT_EQ(supplied->At(17), samples);
  const StatusOr<ErrorScenarios> restored = ErrorScenarios::Unflatten(3, 0, 2, supplied->Flatten());
  ASSERT_TRUE(restored.ok());
  EXPECT_EQ(restored->At(5), samples);
}

void ExpectError(const StatusOr<ErrorScenarios>& result, StatusCode code, const std::string& field) {
  ASSERT_FALSE(result.ok()) << field;
  EXPECT_EQ(result.status().code(), code) << result.status().ToString();
  EXPECT_EQ(result.status().field(), field) << result.status().ToString();
}

TEST(ErrorScenarios, RejectsBadInput) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const NoiseModel noise = NoiseModel::Gaussian(kCovariance);
  const auto invalid = StatusCode::kInvalidArgument;
  ExpectError(ErrorScenarios::Sample(kClosedLoop, noise, {0, 5, 1}), invalid, "options.count");
  ExpectError(ErrorScenarios::Sample(kClosedLoop, noise, {100001, 0, 1}), invalid, "options.count");
  ExpectError(ErrorScenarios::Sample(kClosedLoop, noise, {10, -1, 1}), invalid, "options.steps");
  ExpectError(ErrorScenarios::Sample(kClosedLoop, noise, {10, 100001, 1}), invalid, "options.steps");
  ExpectError(ErrorScenarios::Sample(kClosedLoop, noise, {100000, 250, 1}), StatusCode::kResourceExhausted,
              "options.count");
  ExpectError(ErrorScenarios::Sample(Matrix(2, 3, {1, 2, 3, 4, 5, 6}), noise, {10, 5, 1}), invalid, "closed_loop");
  ExpectError(ErrorScenarios::Sample(Matrix(2, 2, {nan, 0, 0, 0}), noise, {10, 5, 1}), invalid, "closed_loop");

  for (const Eigen::MatrixXd& covariance :
       {Eigen::MatrixXd(Eigen::MatrixXd::Identity(3, 3)), Matrix(2, 2, {1, 0.5, 0, 1}),
        Matrix(2, 2, {1, 0, 0, -1e-6}), Matrix(2, 2, {1, nan, nan, 1})}) {
    ExpectError(ErrorScenarios::Sample(kClosedLoop, NoiseModel::Gaussian(covariance), {10, 5, 1}), invalid,
                "noise.covariance");
  }
  // A negative eigenvalue at rounding level is still PSD.
  EXPECT_TRUE(
      ErrorScenarios::Sample(kClosedLoop, NoiseModel::Gaussian(Matrix(2, 2, {1, 0, 0, -1e-14})), {10, 5, 1}).ok());

  for (const Eigen::MatrixXd& samples : {Eigen::MatrixXd(0, 2), Matrix(2, 3, {1, 2, 3, 4, 5, 6}),
                                         Matrix(2, 2, {1, 2, nan, 4})}) {
    ExpectError(ErrorScenarios::Sample(kClosedLoop, NoiseModel::Bootstrap(samples), {10, 5, 1}), invalid,
                "noise.samples");
  }

  ExpectError(ErrorScenarios::FromSamples(Eigen::MatrixXd(0, 2)), invalid, "samples");
  ExpectError(ErrorScenarios::FromSamples(Matrix(1, 2, {1, nan})), invalid, "samples");

  ExpectError(ErrorScenarios::Unflatten(2, 1, 2, std::vector<double>(7, 0.0)), invalid, "values");
  ExpectError(ErrorScenarios::Unflatten(0, 1, 2, {}), invalid, "values");
  ExpectError(ErrorScenarios::Unflatten(1, 0, 0, {}), invalid, "values");
  ExpectError(ErrorScenarios::Unflatten(1, 0, 2, {1.0, nan}), invalid, "values");
}

}  // namespace
}  // namespace drc
