#include "solvers/kernel/support_points.h"

#include <gtest/gtest.h>

#include <limits>

namespace drc {
namespace {

TEST(SupportGridOptions, DefaultsAreValid) {
  EXPECT_TRUE(SupportGridOptions{}.Validate().ok());
  EXPECT_TRUE(SupportGridOptions{}.Validate(1).ok());
  EXPECT_TRUE(SupportGridOptions{}.Validate(10).ok());
}

TEST(SupportGridOptions, RejectsBadValues) {
  SupportGridOptions options;
  options.points_per_dim = 1;
  Status status = options.Validate();
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(status.field(), "");
  EXPECT_EQ(status.message(), "points_per_dim must be in [2, 64], got 1");
  options.points_per_dim = 65;
  EXPECT_FALSE(options.Validate(1).ok());
  options.points_per_dim = 7;
  for (double bad :
       {-1.0, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    options.margin = bad;
    status = options.Validate();
    EXPECT_FALSE(status.ok());
    EXPECT_NE(status.message().find("margin"), std::string::npos);
  }
  options.margin = 0.0;
  EXPECT_TRUE(options.Validate().ok());
  status = options.Validate(0);
  EXPECT_FALSE(status.ok());
  EXPECT_EQ(status.message(), "dimension must be >= 1");
}

TEST(SupportGridOptions, PointLimitDependsOnDimension) {
  SupportGridOptions options;
  options.points_per_dim = 64;
  EXPECT_TRUE(options.Validate(1).ok());   // 64
  EXPECT_TRUE(options.Validate(2).ok());   // 4096
  EXPECT_FALSE(options.Validate(3).ok());  // 262144
  EXPECT_FALSE(options.Validate().ok());   // worst case is m = 3
  EXPECT_FALSE(options.Validate(8).ok());  // sampled, also 64^3
  options.points_per_dim = 36;             // 46656 <= 50000
  EXPECT_TRUE(options.Validate(3).ok());
  options.points_per_dim = 37;  // 50653 > 50000
  const Status status = options.Validate(3);
  EXPECT_FALSE(status.ok());
  EXPECT_NE(status.message().find("50000"), std::string::npos);
}

TEST(SupportGridPointCount, PowersCappedAtThree) {
  SupportGridOptions options;  // 7 per dimension
  EXPECT_EQ(SupportGridPointCount(options, 1), 7);
  EXPECT_EQ(SupportGridPointCount(options, 2), 49);
  EXPECT_EQ(SupportGridPointCount(options, 3), 343);
  EXPECT_EQ(SupportGridPointCount(options, 5), 343);
  EXPECT_EQ(SupportGridPointCount(options, 0), 0);
}

TEST(SupportPoints, OneDimensionalLinspace) {
  Eigen::MatrixXd scenarios(3, 1);
  scenarios << 0.5, -1.0, 2.0;
  SupportGridOptions options;
  options.points_per_dim = 5;
  options.margin = 1.0;
  const Eigen::MatrixXd points = SupportPoints(scenarios, options);
  ASSERT_EQ(points.rows(), 3 + 5);
  ASSERT_EQ(points.cols(), 1);
  EXPECT_EQ(points.topRows(3), scenarios);
  // linspace(-2, 3, 5) = -2, -0.75, 0.5, 1.75, 3.
  const double expected[] = {-2.0, -0.75, 0.5, 1.75, 3.0};
  for (int k = 0; k < 5; ++k) EXPECT_DOUBLE_EQ(points(3 + k, 0), expected[k]);
}

TEST(SupportPoints, TwoDimensionalGridRowMajorWithExactEdges) {
  Eigen::MatrixXd scenarios(2, 2);
  scenarios << 0.0, 0.0, 2.0, 1.0;
  SupportGridOptions options;
  options.points_per_dim = 3;
  options.margin = 1.0;
  const Eigen::MatrixXd points = SupportPoints(scenarios, options);
  ASSERT_EQ(points.rows(), 2 + 9);
  EXPECT_EQ(points.topRows(2), scenarios);
  // Box [-1, 3] x [-1, 2]; the second coordinate varies fastest.
  EXPECT_EQ(points.row(2), Eigen::RowVector2d(-1.0, -1.0));
  EXPECT_EQ(points.row(3), Eigen::RowVector2d(-1.0, 0.5));
  EXPECT_EQ(points.row(4), Eigen::RowVector2d(-1.0, 2.0));
  EXPECT_EQ(points.row(5), Eigen::RowVector2d(1.0, -1.0));
  EXPECT_EQ(points.row(10), Eigen::RowVector2d(3.0, 2.0));
  const Eigen::MatrixXd grid = points.bottomRows(9);
  EXPECT_EQ(grid.colwise().minCoeff(), Eigen::RowVector2d(-1.0, -1.0));
  EXPECT_EQ(grid.colwise().maxCoeff(), Eigen::RowVector2d(3.0, 2.0));
}

TEST(SupportPoints, ThreeDimensionalCountAndEdges) {
  Eigen::MatrixXd scenarios(4, 3);
  scenarios << 0.1, 0.2, 0.3, -0.4, 0.5, 0.0, 0.7, -0.8, 0.9, 0.0, 0.0, -1.0;
  SupportGridOptions options;  // 7, margin 1
  const Eigen::MatrixXd points = SupportPoints(scenarios, options);
  ASSERT_EQ(points.rows(), 4 + 343);
  const Eigen::MatrixXd grid = points.bottomRows(343);
  EXPECT_EQ(grid.colwise().minCoeff(), Eigen::RowVector3d(-1.4, -1.8, -2.0));
  EXPECT_EQ(grid.colwise().maxCoeff(), Eigen::RowVector3d(1.7, 1.5, 1.9));
}

TEST(SupportPoints, HighDimensionSamplesReproduciblyInsideBox) {
  Eigen::MatrixXd scenarios(3, 4);
  scenarios << 0, 1, 2, 3, 1, 0, -2, 5, 0.5, 0.5, 0, 4;
  SupportGridOptions options;
  options.points_per_dim = 4;
  options.margin = 0.5;
  const Eigen::MatrixXd points = SupportPoints(scenarios, options);
  ASSERT_EQ(points.rows(), 3 + 64);
  EXPECT_EQ(points.topRows(3), scenarios);
  const Eigen::RowVector4d low(-0.5, -0.5, -2.5, 2.5), high(1.5, 1.5, 2.5, 5.5);
  const Eigen::MatrixXd sampled = points.bottomRows(64);
  for (int i = 0; i < 64; ++i) {
    EXPECT_TRUE((sampled.row(i).array() >= low.array()).all());
    EXPECT_TRUE((sampled.row(i).array() < high.array()).all());
  }
  // Spread over the box, not collapsed: each coordinate covers most of it.
  const Eigen::RowVector4d range = sampled.colwise().maxCoeff() - sampled.colwise().minCoeff();
  EXPECT_TRUE((range.array() > 0.7 * (high - low).array()).all());

  EXPECT_EQ(SupportPoints(scenarios, options), points);  // same seed, same points
  options.seed = 2;
  EXPECT_NE(SupportPoints(scenarios, options).bottomRows(64), sampled);
}

TEST(SupportPoints, InvalidInputsGiveScenariosAlone) {
  Eigen::MatrixXd scenarios(2, 2);
  scenarios << 0, 0, 1, 1;
  SupportGridOptions options;
  options.points_per_dim = 0;
  EXPECT_EQ(SupportPoints(scenarios, options), scenarios);
  options = SupportGridOptions{};
  options.margin = -1;
  EXPECT_EQ(SupportPoints(scenarios, options), scenarios);
  options = SupportGridOptions{};
  scenarios(1, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(SupportPoints(scenarios, options).rows(), 2);
  EXPECT_EQ(SupportPoints(Eigen::MatrixXd(0, 2), options).rows(), 0);
}

}  // namespace
}  // namespace drc
