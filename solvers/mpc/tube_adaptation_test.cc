#include "solvers/mpc/tube_adaptation.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "solvers/kernel/gaussian_kernel.h"
#include "solvers/mpc/error_scenarios.h"
#include "solvers/mpc/tube_controller_test_support.h"
#include "solvers/robust/robust_method.h"

namespace drc {
namespace {

// The bit pattern of a double: EXPECT_EQ on doubles calls -0.0 and 0.0
// equal, and a round trip must keep the sign of zero too.
std::uint64_t Bits(double value) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &value, sizeof bits);
  return bits;
}

void ExpectBitIdentical(const std::vector<double>& actual, const std::vector<double>& expected) {
  ASSERT_EQ(actual.size(), expected.size());
  for (std::size_t i = 0; i < actual.size(); ++i) EXPECT_EQ(Bits(actual[i]), Bits(expected[i])) << "entry " << i;
}

using testing_support::BoxMuller;

RobustMethod Method(RobustMethodKind kind, double epsilon) {
  RobustMethod method;
  method.kind = kind;
  method.epsilon = epsilon;
  return method;
}

// ---------------------------------------------------------------- window

TEST(ResidualWindow, ObserveBeforeRememberAddsNothing) {
  ResidualWindow window = ResidualWindow::Empty(3, 2, 1);
  EXPECT_EQ(window.capacity, 3);
  EXPECT_EQ(window.inputs, 1);
  EXPECT_EQ(window.residuals.rows(), 0);
  EXPECT_EQ(window.residuals.cols(), 2);
  EXPECT_FALSE(window.has_last);
  // No previous measurement and input: nothing to form a residual from.
  window.Observe(Eigen::Vector2d(1, 2), Eigen::Matrix2d::Identity(), Eigen::Vector2d(1, 1));
  EXPECT_EQ(window.residuals.rows(), 0);
}

TEST(ResidualWindow, ObserveAppendsTheOneStepResidual) {
  ResidualWindow window = ResidualWindow::Empty(3, 2, 1);
  const Eigen::Matrix2d A = (Eigen::Matrix2d() << 1, 2, 3, 4).finished();
  const Eigen::MatrixXd B = Eigen::Vector2d(1, 0);
  window.Remember(Eigen::Vector2d(1, -1), Eigen::VectorXd::Constant(1, 2));
  EXPECT_TRUE(window.has_last);
  window.Observe(Eigen::Vector2d(0.5, 2), A, B);
  // A x = (1 - 2, 3 - 4) = (-1, -1), B u = (2, 0), so A x + B u = (1, -1)
  // and r = (0.5, 2) - (1, -1) = (-0.5, 3), all exact in binary.
  ASSERT_EQ(window.residuals.rows(), 1);
  EXPECT_EQ(window.residuals(0, 0), -0.5);
  EXPECT_EQ(window.residuals(0, 1), 3.0);
}

TEST(ResidualWindow, CapacityKeepsTheNewestOldestFirst) {
  ResidualWindow window = ResidualWindow::Empty(3, 2, 1);
  const Eigen::Matrix2d A = Eigen::Matrix2d::Identity();
  const Eigen::MatrixXd B = Eigen::Vector2d(1, 1);
  // With x(k-1) = 0 and u(k-1) = 0 remembered, each residual is the
  // measurement itself: (k, 10 k) for k = 1..5.
  for (int k = 1; k <= 5; ++k) {
    window.Remember(Eigen::Vector2d::Zero(), Eigen::VectorXd::Zero(1));
    window.Observe(Eigen::Vector2d(k, 10 * k), A, B);
    EXPECT_EQ(window.residuals.rows(), std::min(k, 3));
  }
  // The two oldest (k = 1, 2) fell out; the rest stay oldest first.
  ASSERT_EQ(window.residuals.rows(), 3);
  for (int row = 0; row < 3; ++row) {
    EXPECT_EQ(window.residuals(row, 0), row + 3.0);
    EXPECT_EQ(window.residuals(row, 1), 10.0 * (row + 3));
  }
}

TEST(ResidualWindow, FlattenUnflattenIsBitExact) {
  // has_last true: the layout header, x(k-1), u(k-1), then the residuals
  // row-major, each number as it was (-0.0 keeps its sign; 0.1 is not a
  // short binary fraction).
  ResidualWindow window = ResidualWindow::Empty(4, 2, 1);
  window.residuals = (Eigen::MatrixXd(3, 2) << -0.0, 0.1, 1e-300, -7.25, 0.1 + 0.2, -1e300).finished();
  window.has_last = true;
  window.last_state = Eigen::Vector2d(-0.0, 0.1);
  window.last_input = Eigen::VectorXd::Constant(1, -0.1);
  const std::vector<double> flat = window.Flatten();
  const std::vector<double> expected = {1, 4, 2, 1, 1, 3, -0.0, 0.1, -0.1,
                                        -0.0, 0.1, 1e-300, -7.25, 0.1 + 0.2, -1e300};
  ExpectBitIdentical(flat, expected);
  StatusOr<ResidualWindow> back = ResidualWindow::Unflatten(flat, 2);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->capacity, 4);
  EXPECT_EQ(back->inputs, 1);
  EXPECT_TRUE(back->has_last);
  ASSERT_EQ(back->residuals.rows(), 3);
  ASSERT_EQ(back->residuals.cols(), 2);
  ASSERT_EQ(back->last_state.size(), 2);
  ASSERT_EQ(back->last_input.size(), 1);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 2; ++c) EXPECT_EQ(Bits(back->residuals(r, c)), Bits(window.residuals(r, c)));
  }
  EXPECT_EQ(Bits(back->last_state[0]), Bits(-0.0));
  EXPECT_EQ(Bits(back->last_state[1]), Bits(0.1));
  EXPECT_EQ(Bits(back->last_input[0]), Bits(-0.1));
  ExpectBitIdentical(back->Flatten(), flat);

  // has_last false: the last state and input are written as zeros and come
  // back absent.
  ResidualWindow fresh = ResidualWindow::Empty(5, 2, 1);
  fresh.residuals = (Eigen::MatrixXd(2, 2) << 0.1, -0.0, 3, 4).finished();
  const std::vector<double> fresh_flat = fresh.Flatten();
  ExpectBitIdentical(fresh_flat, {1, 5, 2, 1, 0, 2, 0, 0, 0, 0.1, -0.0, 3, 4});
  StatusOr<ResidualWindow> fresh_back = ResidualWindow::Unflatten(fresh_flat, 2);
  ASSERT_TRUE(fresh_back.ok()) << fresh_back.status().ToString();
  EXPECT_FALSE(fresh_back->has_last);
  EXPECT_EQ(fresh_back->capacity, 5);
  EXPECT_EQ(fresh_back->inputs, 1);
  EXPECT_EQ(fresh_back->last_state.size(), 0);
  EXPECT_EQ(fresh_back->last_input.size(), 0);
  ASSERT_EQ(fresh_back->residuals.rows(), 2);
  EXPECT_EQ(Bits(fresh_back->residuals(0, 1)), Bits(-0.0));
  ExpectBitIdentical(fresh_back->Flatten(), fresh_flat);

  // An empty window round-trips too (count 0).
  const ResidualWindow empty = ResidualWindow::Empty(2, 3, 2);
  StatusOr<ResidualWindow> empty_back = ResidualWindow::Unflatten(empty.Flatten(), 3);
  ASSERT_TRUE(empty_back.ok());
  EXPECT_EQ(empty_back->inputs, 2);
  EXPECT_EQ(empty_back->residuals.rows(), 0);
  EXPECT_EQ(empty_back->residuals.cols(), 3);
}

TEST(ResidualWindow, UnflattenRefusesABadLayout) {
  ResidualWindow window = ResidualWindow::Empty(3, 2, 1);
  window.residuals = (Eigen::MatrixXd(2, 2) << 1, 2, 3, 4).finished();
  window.has_last = true;
  window.last_state = Eigen::Vector2d(5, 6);
  window.last_input = Eigen::VectorXd::Constant(1, 7);
  const std::vector<double> good = window.Flatten();  // 6 + 2 + 1 + 4 = 13 numbers
  ASSERT_EQ(good.size(), 13u);
  ASSERT_TRUE(ResidualWindow::Unflatten(good, 2).ok());

  auto expect_refused = [](const std::vector<double>& values, int n, const std::string& why) {
    StatusOr<ResidualWindow> result = ResidualWindow::Unflatten(values, n);
    ASSERT_FALSE(result.ok()) << why;
    EXPECT_EQ(result.status().code(), StatusCode::kInvalidArgument) << why;
    EXPECT_EQ(result.status().field(), "adaptation") << why;
  };
  std::vector<double> bad = good;
  bad[0] = 2;
  expect_refused(bad, 2, "unknown version");
  // n is the controller's: a layout for 2 states is not one for 3 (or 1).
  expect_refused(good, 3, "wrong n");
  expect_refused(good, 1, "wrong n");
  // m is read from the layout and must be a count in 1..64; a different
  // but valid m with the matching length is the controller's to refuse
  // (RestoreState compares it with its inputs).
  for (double m : {0.0, 65.0, 1.5, -1.0}) {
    bad = good;
    bad[3] = m;
    expect_refused(bad, 2, "m " + std::to_string(m));
  }
  // m = 2 with the 13 numbers of m = 1: the wrong length for m = 2.
  bad = good;
  bad[3] = 2;
  expect_refused(bad, 2, "m 2 with the length of m 1");
  // count 4 > capacity 3, with the length a count of 4 would need, so that
  // only the count is wrong.
  bad = good;
  bad[5] = 4;
  bad.push_back(8);
  bad.push_back(9);
  expect_refused(bad, 2, "count above capacity");
  bad = good;
  bad[1] = 1;  // capacity below 2 (Validate's smallest window)
  expect_refused(bad, 2, "capacity 1");
  bad = good;
  bad.push_back(0);
  expect_refused(bad, 2, "one number too many");
  bad = good;
  bad.pop_back();
  expect_refused(bad, 2, "one number too few");
  for (double flag : {0.5, 2.0, -1.0}) {
    bad = good;
    bad[4] = flag;
    expect_refused(bad, 2, "has_last " + std::to_string(flag));
  }
  expect_refused({1, 3, 2}, 2, "shorter than the header");
}

// ---------------------------------------------------------------- shift

TEST(ShiftEstimate, PointMassesHaveTheClosedForm) {
  // x_i = 0 and y_j = mu for all i, j: every within-sample kernel is
  // k(0, 0) = k(mu, mu) = 1, every cross kernel is exp(-|mu|^2 / (2 s^2)).
  // The U-statistic's within terms average N(N-1) ones over N(N-1) pairs
  // (and M(M-1) over M(M-1)), the cross term averages N M equal values
  // (or, at N == M, N(N-1) of them): MMD^2_u = 1 + 1 - 2 exp(...) either way.
  const double s = 0.8;
  const Eigen::Vector2d mu(0.3, -0.4);  // |mu|^2 = 0.25
  const double expected = std::sqrt(2.0 - 2.0 * std::exp(-0.25 / (2 * s * s)));
  const Eigen::MatrixXd model = Eigen::MatrixXd::Zero(50, 2);
  for (int rows : {7, 50}) {  // Gretton's N != M form and the paper's N == M form
    const Eigen::MatrixXd residuals = mu.transpose().replicate(rows, 1);
    EXPECT_NEAR(ShiftEstimate(model, residuals, s), expected, 1e-12) << rows << " residuals";
  }
  // Identical point masses: MMD^2_u = 1 + 1 - 2 = 0.
  EXPECT_NEAR(ShiftEstimate(model, Eigen::MatrixXd::Zero(9, 2), s), 0.0, 1e-12);
}

TEST(ShiftEstimate, GaussianShiftMatchesTheClosedForm) {
  // x ~ N(0, S), y ~ N(mu, S), S = s0^2 I, d = 2, kernel bandwidth sigma.
  // For D ~ N(m, C): E exp(-|D|^2 / (2 sigma^2)) = det(I + C/sigma^2)^(-1/2)
  // exp(-m'(sigma^2 I + C)^(-1) m / 2) (the Gaussian integral of the kernel
  // against the density of D). x - x' and y - y' are N(0, 2S), x - y is
  // N(-mu, 2S), so
  //   MMD^2 = 2 det(I + 2S/sigma^2)^(-1/2) [1 - exp(-mu'(sigma^2 I + 2S)^(-1) mu / 2)].
  // With s0 = sigma = 1 and mu = (1.5, 1): det = 9, the factor 1/3, and
  // mu'(3 I)^(-1) mu = 3.25 / 3, so MMD^2 = (2/3) (1 - exp(-3.25/6)) ~ 0.279.
  const double s0 = 1.0, sigma = 1.0;
  const Eigen::Vector2d mu(1.5, 1.0);
  const double det = std::pow(1.0 + 2.0 * s0 * s0 / (sigma * sigma), 2);
  const double closed_form =
      2.0 / std::sqrt(det) * (1.0 - std::exp(-0.5 * mu.squaredNorm() / (sigma * sigma + 2.0 * s0 * s0)));
  EXPECT_NEAR(closed_form, (2.0 / 3.0) * (1.0 - std::exp(-3.25 / 6.0)), 1e-15);

  const int count = 2000;
  BoxMuller normals(20240611);
  Eigen::MatrixXd x(count, 2), y(count, 2);
  for (int i = 0; i < count; ++i) {
    for (int c = 0; c < 2; ++c) x(i, c) = s0 * normals.Next();
    for (int c = 0; c < 2; ++c) y(i, c) = mu[c] + s0 * normals.Next();
  }
  const double estimate = ShiftEstimate(x, y, sigma);

  // The tolerance: the estimate is a U-statistic of order 2 in z_i = (x_i,
  // y_i) with kernel h(z_i, z_j) = k(x_i,x_j) + k(y_i,y_j) - k(x_i,y_j) -
  // k(x_j,y_i); under the alternative its variance is 4 Var(h1(z)) / N to
  // leading order, h1(z) = E h(z, z'). Estimate h1(z_i) by the mean of
  // h(z_i, z_j) over j != i and take 4 standard deviations (a correct
  // estimator misses by more with probability ~6e-5 over seeds; here sd is
  // about 0.010, so the band is about +-0.04 around MMD^2 ~ 0.28, and this
  // seed's estimate is within 2 sd of it).
  auto k = [sigma](const Eigen::RowVectorXd& a, const Eigen::RowVectorXd& b) {
    return std::exp(-(a - b).squaredNorm() / (2 * sigma * sigma));
  };
  Eigen::VectorXd h1 = Eigen::VectorXd::Zero(count);
  for (int i = 0; i < count; ++i) {
    double sum = 0;
    for (int j = 0; j < count; ++j) {
      if (j == i) continue;
      sum += k(x.row(i), x.row(j)) + k(y.row(i), y.row(j)) - k(x.row(i), y.row(j)) - k(x.row(j), y.row(i));
    }
    h1[i] = sum / (count - 1);
  }
  const double mean_h1 = h1.mean();
  const double variance = (h1.array() - mean_h1).square().sum() / (count - 1);
  const double sd = std::sqrt(4.0 * variance / count);
  // The U-statistic is the mean of h over the pairs, which is the mean of
  // the h1 estimates: a second computation of the same number.
  EXPECT_NEAR(estimate * estimate, mean_h1, 1e-10);
  // The test is only informative when the deviation is small next to
  // MMD^2 itself.
  ASSERT_LT(sd, 0.02);
  EXPECT_NEAR(estimate * estimate, closed_form, 4 * sd) << "sd " << sd;
}

TEST(ShiftEstimate, FewerThanTwoResidualsGiveZero) {
  const Eigen::MatrixXd model = (Eigen::MatrixXd(3, 2) << 0, 0, 1, 0, 0, 1).finished();
  EXPECT_EQ(ShiftEstimate(model, Eigen::MatrixXd(0, 2), 1.0), 0.0);
  // One residual far from the model: still 0 (no U-statistic over one row).
  EXPECT_EQ(ShiftEstimate(model, Eigen::RowVector2d(100, 100), 1.0), 0.0);
}

// ---------------------------------------------------------------- radius

TEST(ClampedRadius, ClampsShiftPlusConcentration) {
  OnlineRadiusOptions options;
  options.floor = 0.1;
  options.ceiling = 0.5;
  EXPECT_EQ(ClampedRadius(0.01, 0.02, options), 0.1);   // 0.03 < floor
  EXPECT_EQ(ClampedRadius(0.4, 0.3, options), 0.5);     // 0.7 > ceiling
  EXPECT_EQ(ClampedRadius(0.125, 0.25, options), 0.375);  // inside: the sum, exact in binary
  EXPECT_EQ(ClampedRadius(0.05, 0.05, options), 0.1);   // at the floor
}

// ---------------------------------------------------------------- pool

TEST(RefreshPool, PadsWithShiftedModelRowsWhileTheWindowIsShort) {
  Eigen::MatrixXd model(20, 2);
  for (int i = 0; i < 20; ++i) model.row(i) << i, -0.5 * i;

  ScenarioSource source = ScenarioSource::kResiduals;
  const Eigen::MatrixXd empty = RefreshPool(Eigen::MatrixXd(0, 2), model, 10, &source);
  EXPECT_EQ(empty.rows(), 0);
  EXPECT_EQ(source, ScenarioSource::kModel);

  // Three residuals with mean ((1 + 3 + 2) / 3, (2 - 4 + 5) / 3) = (2, 1).
  const Eigen::MatrixXd few = (Eigen::MatrixXd(3, 2) << 1, 2, 3, -4, 2, 5).finished();
  const Eigen::MatrixXd padded = RefreshPool(few, model, 10, &source);
  EXPECT_EQ(source, ScenarioSource::kMixed);
  ASSERT_EQ(padded.rows(), 10);
  ASSERT_EQ(padded.cols(), 2);
  for (int r = 0; r < 3; ++r) {
    EXPECT_EQ(padded(r, 0), few(r, 0));
    EXPECT_EQ(padded(r, 1), few(r, 1));
  }
  // Then model rows 0..6, (i, -i/2) + (2, 1).
  for (int i = 0; i < 7; ++i) {
    EXPECT_EQ(padded(3 + i, 0), i + 2.0) << "model row " << i;
    EXPECT_EQ(padded(3 + i, 1), -0.5 * i + 1.0) << "model row " << i;
  }

  Eigen::MatrixXd many(12, 2);
  for (int i = 0; i < 12; ++i) many.row(i) << 0.1 * i, -3.0 + i;
  const Eigen::MatrixXd full = RefreshPool(many, model, 10, &source);
  EXPECT_EQ(source, ScenarioSource::kResiduals);
  ASSERT_EQ(full.rows(), 12);
  EXPECT_TRUE(full == many);
}

// ---------------------------------------------------------------- options

TEST(AdaptationOptions, ValidateNamesEachBadField) {
  EXPECT_TRUE(AdaptationOptions{}.Validate().ok());
  auto field_of = [](void (*spoil)(AdaptationOptions*)) {
    AdaptationOptions options;
    spoil(&options);
    const Status status = options.Validate();
    EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
    return status.field();
  };
  EXPECT_EQ(field_of([](AdaptationOptions* o) { o->window = 1; }), "window");
  EXPECT_EQ(field_of([](AdaptationOptions* o) { o->window = 5001; }), "window");
  EXPECT_EQ(field_of([](AdaptationOptions* o) { o->radius.alpha = 0; }), "radius.alpha");
  EXPECT_EQ(field_of([](AdaptationOptions* o) { o->radius.alpha = 1; }), "radius.alpha");
  EXPECT_EQ(field_of([](AdaptationOptions* o) { o->radius.alpha = NAN; }), "radius.alpha");
  EXPECT_EQ(field_of([](AdaptationOptions* o) { o->radius.resamples = 0; }), "radius.resamples");
  EXPECT_EQ(field_of([](AdaptationOptions* o) { o->radius.resamples = 10001; }), "radius.resamples");
  EXPECT_EQ(field_of([](AdaptationOptions* o) { o->radius.floor = -0.001; }), "radius.floor");
  EXPECT_EQ(field_of([](AdaptationOptions* o) { o->radius.floor = INFINITY; }), "radius.floor");
  EXPECT_EQ(field_of([](AdaptationOptions* o) {
              o->radius.floor = 0.5;
              o->radius.ceiling = 0.4;
            }),
            "radius.ceiling");
  EXPECT_EQ(field_of([](AdaptationOptions* o) { o->radius.ceiling = INFINITY; }), "radius.ceiling");
  EXPECT_EQ(field_of([](AdaptationOptions* o) { o->radius.model_samples = 1; }), "radius.model_samples");
  EXPECT_EQ(field_of([](AdaptationOptions* o) { o->radius.model_samples = 2001; }), "radius.model_samples");
  EXPECT_EQ(field_of([](AdaptationOptions* o) { o->refresh.min_window = 0; }), "refresh.min_window");
  EXPECT_EQ(field_of([](AdaptationOptions* o) {
              o->window = 5;
              o->refresh.min_window = 6;
            }),
            "refresh.min_window");
  // The edges are accepted.
  AdaptationOptions edges;
  edges.window = 2;
  edges.refresh.min_window = 2;
  edges.radius.floor = 0;
  edges.radius.ceiling = 0;
  edges.radius.model_samples = 2;
  edges.radius.resamples = 1;
  EXPECT_TRUE(edges.Validate().ok());
}

TEST(AdaptationOptions, ParsesEveryNameAndRefusesOthers) {
  const std::vector<std::pair<std::string, AdaptationMode>> modes = {
      {"off", AdaptationMode::kOff},
      {"auto", AdaptationMode::kAuto},
      {"radius", AdaptationMode::kRadius},
      {"refresh", AdaptationMode::kRefresh},
      {"radius_and_refresh", AdaptationMode::kRadiusAndRefresh}};
  for (const auto& [name, mode] : modes) {
    StatusOr<AdaptationMode> parsed = ParseAdaptationMode(name);
    ASSERT_TRUE(parsed.ok()) << name;
    EXPECT_EQ(*parsed, mode) << name;
    EXPECT_EQ(AdaptationModeName(mode), name);
  }
  for (const std::string bad : {"", "Off", "radius+refresh", "both", "refresh "}) {
    StatusOr<AdaptationMode> parsed = ParseAdaptationMode(bad);
    ASSERT_FALSE(parsed.ok()) << "'" << bad << "'";
    EXPECT_EQ(parsed.status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(parsed.status().field(), "");
  }
  StatusOr<RadiusConcentration> lemma = ParseRadiusConcentration("lemma1");
  StatusOr<RadiusConcentration> bootstrap = ParseRadiusConcentration("bootstrap");
  ASSERT_TRUE(lemma.ok() && bootstrap.ok());
  EXPECT_EQ(*lemma, RadiusConcentration::kLemma1);
  EXPECT_EQ(*bootstrap, RadiusConcentration::kBootstrap);
  EXPECT_STREQ(RadiusConcentrationName(RadiusConcentration::kLemma1), "lemma1");
  EXPECT_STREQ(RadiusConcentrationName(RadiusConcentration::kBootstrap), "bootstrap");
  for (const std::string bad : {"", "lemma", "Lemma1", "bootstrap1"}) {
    StatusOr<RadiusConcentration> parsed = ParseRadiusConcentration(bad);
    ASSERT_FALSE(parsed.ok()) << "'" << bad << "'";
    EXPECT_EQ(parsed.status().code(), StatusCode::kInvalidArgument);
  }
  EXPECT_STREQ(ScenarioSourceName(ScenarioSource::kModel), "model");
  EXPECT_STREQ(ScenarioSourceName(ScenarioSource::kMixed), "mixed");
  EXPECT_STREQ(ScenarioSourceName(ScenarioSource::kResiduals), "residuals");
}

TEST(AdaptationOptions, MechanismsPerMode) {
  struct Expected {
    AdaptationMode mode;
    bool active, radius, refresh;
  };
  // "auto" is the refresh with the concentration-only radius
  // (tube_adaptation.cc: the recommended combination on the paper's closed
  // loop); only it leaves the shift out of the radius.
  for (const Expected& e : {Expected{AdaptationMode::kOff, false, false, false},
                            Expected{AdaptationMode::kAuto, true, true, true},
                            Expected{AdaptationMode::kRadius, true, true, false},
                            Expected{AdaptationMode::kRefresh, true, false, true},
                            Expected{AdaptationMode::kRadiusAndRefresh, true, true, true}}) {
    AdaptationOptions options;
    options.mode = e.mode;
    EXPECT_EQ(options.active(), e.active) << AdaptationModeName(e.mode);
    EXPECT_EQ(options.uses_radius(), e.radius) << AdaptationModeName(e.mode);
    EXPECT_EQ(options.uses_refresh(), e.refresh) << AdaptationModeName(e.mode);
    EXPECT_EQ(options.radius_includes_shift(), e.mode != AdaptationMode::kAuto) << AdaptationModeName(e.mode);
  }
}

// ---------------------------------------------------------------- TubeAdaptation

// A 2-state setup: Phi = 0.5 I (hand-picked, so trajectories through it are
// exact binary fractions), offline scenarios of 30 trajectories over 20
// steps drawn from the same Gaussian as the model noise.
struct Fixture {
  NoiseModel noise = NoiseModel::Gaussian(0.04 * Eigen::Matrix2d::Identity());
  Eigen::MatrixXd phi = 0.5 * Eigen::Matrix2d::Identity();
  ErrorScenarios scenarios;
  Fixture() {
    StatusOr<ErrorScenarios> sampled = ErrorScenarios::Sample(phi, noise, ErrorScenarioOptions{30, 20, 3});
    EXPECT_TRUE(sampled.ok());
    scenarios = std::move(*sampled);
  }
};

ResidualWindow WindowOf(const Eigen::MatrixXd& residuals, int capacity) {
  ResidualWindow window = ResidualWindow::Empty(capacity, static_cast<int>(residuals.cols()), 1);
  window.residuals = residuals;
  return window;
}

TEST(TubeAdaptation, CreateRefusesBadOptionsUnderAdaptation) {
  Fixture setup;
  AdaptationOptions options;
  options.mode = AdaptationMode::kRefresh;
  options.window = 1;
  StatusOr<TubeAdaptation> bad = TubeAdaptation::Create(options, setup.noise, setup.scenarios,
                                                        {Method(RobustMethodKind::kGradient, 0.1)}, setup.phi, 1);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().field(), "adaptation.window");
  options.window = 10;
  options.radius.alpha = 2;
  bad = TubeAdaptation::Create(options, setup.noise, setup.scenarios, {}, setup.phi, 1);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().field(), "adaptation.radius.alpha");
}

TEST(TubeAdaptation, DecideIsDeterministicAndKeepsTheShape) {
  Fixture setup;
  AdaptationOptions options;
  options.mode = AdaptationMode::kRadiusAndRefresh;
  options.window = 20;
  options.refresh.min_window = 5;
  options.radius.model_samples = 40;
  options.radius.resamples = 30;
  const std::vector<RobustMethod> methods = {Method(RobustMethodKind::kGradient, 0.1)};
  StatusOr<TubeAdaptation> first = TubeAdaptation::Create(options, setup.noise, setup.scenarios, methods, setup.phi, 42);
  StatusOr<TubeAdaptation> second = TubeAdaptation::Create(options, setup.noise, setup.scenarios, methods, setup.phi, 42);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  ASSERT_TRUE(second.ok());
  EXPECT_TRUE(first->model_samples() == second->model_samples());
  EXPECT_EQ(first->model_samples().rows(), 40);
  EXPECT_EQ(first->concentration(), second->concentration());

  // Eight distinct residuals (min_window 5: the bootstrap of the window alone).
  Eigen::MatrixXd residuals(8, 2);
  for (int i = 0; i < 8; ++i) residuals.row(i) << 0.1 * i - 0.3, 0.05 * (i % 3) + 0.2;
  const ResidualWindow window = WindowOf(residuals, 20);
  StatusOr<TubeAdaptation::Decision> a = first->Decide(5, window);
  StatusOr<TubeAdaptation::Decision> b = second->Decide(5, window);
  StatusOr<TubeAdaptation::Decision> again = first->Decide(5, window);
  ASSERT_TRUE(a.ok() && b.ok() && again.ok());
  ASSERT_EQ(a->scenarios.count(), setup.scenarios.count());
  EXPECT_EQ(a->scenarios.steps(), setup.scenarios.steps());
  EXPECT_EQ(a->scenarios.dimension(), setup.scenarios.dimension());
  // Same options, seed, step and window: the same numbers, bit for bit.
  EXPECT_EQ(a->scenarios.Flatten(), b->scenarios.Flatten());
  EXPECT_EQ(a->scenarios.Flatten(), again->scenarios.Flatten());
  for (const auto* other : {&*b, &*again}) {
    EXPECT_EQ(a->report.active, other->report.active);
    EXPECT_EQ(a->report.radius, other->report.radius);
    EXPECT_EQ(a->report.shift, other->report.shift);
    EXPECT_EQ(a->report.concentration, other->report.concentration);
    EXPECT_EQ(a->report.scenario_source, other->report.scenario_source);
    EXPECT_EQ(a->report.window, other->report.window);
  }
  EXPECT_TRUE(a->report.active);
  EXPECT_EQ(a->report.window, 8);
  EXPECT_EQ(a->report.scenario_source, ScenarioSource::kResiduals);

  // Another step draws through another seed: other scenarios.
  StatusOr<TubeAdaptation::Decision> later = first->Decide(6, window);
  ASSERT_TRUE(later.ok());
  EXPECT_NE(a->scenarios.Flatten(), later->scenarios.Flatten());
  // Every refreshed disturbance is a window row, so e(1) (= w(0)) rows are
  // residual rows.
  const Eigen::MatrixXd& e1 = a->scenarios.At(1);
  for (int j = 0; j < e1.rows(); ++j) {
    bool found = false;
    for (int i = 0; i < residuals.rows(); ++i) found = found || (e1.row(j) == residuals.row(i));
    EXPECT_TRUE(found) << "scenario " << j;
  }

  // A different controller seed gives different scenarios, too.
  StatusOr<TubeAdaptation> reseeded = TubeAdaptation::Create(options, setup.noise, setup.scenarios, methods, setup.phi, 43);
  ASSERT_TRUE(reseeded.ok());
  StatusOr<TubeAdaptation::Decision> other_seed = reseeded->Decide(5, window);
  ASSERT_TRUE(other_seed.ok());
  EXPECT_NE(a->scenarios.Flatten(), other_seed->scenarios.Flatten());
}

TEST(TubeAdaptation, ConstantResidualsGiveTheGeometricSum) {
  Fixture setup;
  AdaptationOptions options;
  options.mode = AdaptationMode::kRefresh;
  options.window = 10;
  options.refresh.min_window = 1;
  options.radius.model_samples = 20;
  StatusOr<TubeAdaptation> adaptation = TubeAdaptation::Create(
      options, setup.noise, setup.scenarios, {Method(RobustMethodKind::kGradient, 0.1)}, setup.phi, 9);
  ASSERT_TRUE(adaptation.ok()) << adaptation.status().ToString();
  EXPECT_EQ(adaptation->concentration(), 0.0);  // no online radius in this mode
  const Eigen::RowVector2d r(1, -2);
  const ResidualWindow window = WindowOf(r.replicate(4, 1), 10);
  StatusOr<TubeAdaptation::Decision> decision = adaptation->Decide(3, window);
  ASSERT_TRUE(decision.ok()) << decision.status().ToString();
  EXPECT_EQ(decision->report.scenario_source, ScenarioSource::kResiduals);
  ASSERT_EQ(decision->scenarios.count(), 30);
  ASSERT_EQ(decision->scenarios.steps(), 20);
  // Every draw is r, so e(t) = sum_{s<t} Phi^s r = r (1 + 1/2 + ... +
  // 2^(1-t)) = r (2 - 2^(1-t)), for every scenario. All partial sums are
  // binary fractions of at most 21 bits, so the recursion is exact.
  for (int t = 0; t <= 20; ++t) {
    const double factor = 2.0 - std::ldexp(1.0, 1 - t);
    const Eigen::MatrixXd& at = decision->scenarios.At(t);
    for (int j = 0; j < 30; ++j) {
      EXPECT_EQ(at(j, 0), factor * r[0]) << "t " << t << " scenario " << j;
      EXPECT_EQ(at(j, 1), factor * r[1]) << "t " << t << " scenario " << j;
    }
  }
  // The radius is off: the gradient constraint keeps its own epsilon.
  ASSERT_EQ(decision->report.radius.size(), 1u);
  EXPECT_EQ(decision->report.radius[0], 0.1);
  EXPECT_EQ(decision->report.concentration, 0.0);

  // An empty window keeps the offline scenarios.
  StatusOr<TubeAdaptation::Decision> none = adaptation->Decide(3, ResidualWindow::Empty(10, 2, 1));
  ASSERT_TRUE(none.ok());
  EXPECT_EQ(none->scenarios.count(), 0);
  EXPECT_EQ(none->report.scenario_source, ScenarioSource::kModel);
  EXPECT_EQ(none->report.window, 0);
  EXPECT_EQ(none->report.shift, 0.0);
}

TEST(TubeAdaptation, DecideSetsTheOnlineRadiusOfRadiusMethods) {
  Fixture setup;
  AdaptationOptions options;
  options.mode = AdaptationMode::kRadius;
  options.window = 30;
  options.radius.concentration = RadiusConcentration::kLemma1;
  options.radius.alpha = 0.15;
  options.radius.floor = 0.01;
  options.radius.ceiling = 1.0;
  options.radius.model_samples = 100;
  // A scenario constraint (its epsilon is no radius, so 0.3 must not show)
  // and a gradient one.
  const std::vector<RobustMethod> methods = {Method(RobustMethodKind::kScenario, 0.3),
                                             Method(RobustMethodKind::kGradient, 0.1)};
  StatusOr<TubeAdaptation> adaptation = TubeAdaptation::Create(options, setup.noise, setup.scenarios, methods, setup.phi, 5);
  ASSERT_TRUE(adaptation.ok()) << adaptation.status().ToString();
  // Lemma 1 with C = 1 for the N = 30 scenarios.
  const double n = 30, alpha = 0.15;
  const double lemma = std::sqrt(1 / n) + std::sqrt(2 * std::log(1 / alpha) / n);
  EXPECT_NEAR(adaptation->concentration(), lemma, 1e-14);
  ASSERT_EQ(adaptation->model_samples().rows(), 100);
  ASSERT_EQ(adaptation->model_samples().cols(), 2);
  StatusOr<double> bandwidth = MedianHeuristicBandwidth(adaptation->model_samples());
  ASSERT_TRUE(bandwidth.ok());

  // A window from the model's own law (small shift: radius inside the
  // clamp) and one far off (no cross kernel left, shift = sqrt of the two
  // within-sample means, well above 1 - lemma: clamped at the ceiling).
  BoxMuller normals(77);
  Eigen::MatrixXd near(25, 2), far(25, 2);
  for (int i = 0; i < 25; ++i) {
    for (int c = 0; c < 2; ++c) near(i, c) = 0.2 * normals.Next();
    for (int c = 0; c < 2; ++c) far(i, c) = 10 + 0.2 * normals.Next();
  }
  for (const Eigen::MatrixXd* residuals : {&near, &far}) {
    StatusOr<TubeAdaptation::Decision> decision = adaptation->Decide(2, WindowOf(*residuals, 30));
    ASSERT_TRUE(decision.ok());
    const double shift = ShiftEstimate(adaptation->model_samples(), *residuals, *bandwidth);
    EXPECT_EQ(decision->report.shift, shift);
    EXPECT_EQ(decision->report.concentration, adaptation->concentration());
    const double radius = std::min(std::max(shift + lemma, options.radius.floor), options.radius.ceiling);
    ASSERT_EQ(decision->report.radius.size(), 2u);
    EXPECT_EQ(decision->report.radius[0], 0.0);
    EXPECT_NEAR(decision->report.radius[1], radius, 1e-14);
    // The radius mode alone keeps the offline scenarios.
    EXPECT_EQ(decision->scenarios.count(), 0);
    EXPECT_EQ(decision->report.scenario_source, ScenarioSource::kModel);
  }
  // The two cases are the two sides of the clamp: shift + lemma inside
  // (1, not reached) for the near window, the ceiling for the far one.
  const double near_shift = ShiftEstimate(adaptation->model_samples(), near, *bandwidth);
  const double far_shift = ShiftEstimate(adaptation->model_samples(), far, *bandwidth);
  EXPECT_LT(near_shift + lemma, 1.0);
  EXPECT_GT(far_shift + lemma, 1.0);
  // Below two residuals the shift is 0 and the radius is the concentration.
  StatusOr<TubeAdaptation::Decision> single = adaptation->Decide(2, WindowOf(far.topRows(1), 30));
  ASSERT_TRUE(single.ok());
  EXPECT_EQ(single->report.shift, 0.0);
  EXPECT_NEAR(single->report.radius[1], lemma, 1e-14);
}

// Known bug (reported, not fixed here): user-supplied error scenarios
// (ErrorScenarios::FromSamples, steps() == 0, what a controller created
// with "error_samples" holds) are refreshed by ErrorScenarios::Sample with
// steps 0, i.e. e(0) = 0 only: the refreshed set is all zeros and the
// tube's tightening vanishes instead of carrying the residuals' bias.
// Enable once Decide draws a settled set for stationary scenarios.
TEST(TubeAdaptation, RefreshOfUserSamplesCarriesTheResiduals) {
  Eigen::MatrixXd samples(5, 2);
  samples << 0.1, 0.2, -0.3, 0.1, 0.2, -0.2, 0.0, 0.3, -0.1, -0.1;
  StatusOr<ErrorScenarios> offline = ErrorScenarios::FromSamples(samples);
  ASSERT_TRUE(offline.ok());
  AdaptationOptions options;
  options.mode = AdaptationMode::kRefresh;
  options.window = 10;
  options.refresh.min_window = 1;
  options.radius.model_samples = 20;
  StatusOr<TubeAdaptation> adaptation =
      TubeAdaptation::Create(options, NoiseModel::Gaussian(0.04 * Eigen::Matrix2d::Identity()), *offline, {},
                             0.5 * Eigen::Matrix2d::Identity(), 1);
  ASSERT_TRUE(adaptation.ok());
  const ResidualWindow window = WindowOf((Eigen::MatrixXd(3, 2) << 1, 1, 2, 2, 3, 3).finished(), 10);
  StatusOr<TubeAdaptation::Decision> decision = adaptation->Decide(0, window);
  ASSERT_TRUE(decision.ok());
  ASSERT_EQ(decision->scenarios.count(), 5);
  // Every residual is >= 1 in both coordinates and Phi = 0.5 I is
  // nonnegative, so any error that has seen one draw is >= 1: the set the
  // stationary controller tightens with (At(steps())) must be.
  const Eigen::MatrixXd& used = decision->scenarios.At(decision->scenarios.steps());
  EXPECT_GE(used.minCoeff(), 1.0) << used;
}

}  // namespace
}  // namespace drc
