#include "solvers/mpc/error_scenarios.h"

#include "solvers/common/matrix_checks.h"

#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "solvers/mpc/argument_path.h"
#include "solvers/mpc/lti_system.h"

namespace drc {
namespace {

constexpr double kDefinitenessTolerance = 1e-12;

// Standard normals by the Marsaglia polar method on the raw engine output,
// so the stream is fixed by the seed alone and not by how a standard library
// implements std::normal_distribution.
class NormalGenerator {
 public:
  explicit NormalGenerator(std::mt19937_64& engine) : engine_(engine) {}

  double Next() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double first = 0, second = 0, radius_squared = 0;
    do {
      first = SignedUnit();
      second = SignedUnit();
      radius_squared = first * first + second * second;
    } while (radius_squared >= 1.0 || radius_squared == 0.0);
    const double factor = std::sqrt(-2.0 * std::log(radius_squared) / radius_squared);
    spare_ = second * factor;
    has_spare_ = true;
    return first * factor;
  }

 private:
  // The top 53 bits as k in [0, 2^53), mapped exactly to (k - 2^52) / 2^52
  // in [-1, 1); the polar rejection discards -1 along with the rest of
  // radius >= 1.
  double SignedUnit() {
    const auto k = static_cast<std::int64_t>(engine_() >> 11);
    return static_cast<double>(k - (std::int64_t{1} << 52)) * 0x1p-52;
  }

  std::mt19937_64& engine_;
  double spare_ = 0;
  bool has_spare_ = false;
};

// Uniform index in [0, bound) without modulo bias: reject the lowest
// 2^64 mod bound raw values so the accepted range is a multiple of bound.
std::uint64_t UniformIndex(std::mt19937_64& engine, std::uint64_t bound) {
  const std::uint64_t threshold = (std::uint64_t{0} - bound) % bound;
  for (;;) {
    const std::uint64_t raw = engine();
    if (raw >= threshold) return raw % bound;
  }
}

Status ValidateSizes(long long count, long long steps, long long dimension, const std::string& count_field,
                     const std::string& steps_field) {
  if (count < 1 || count > kMaxErrorScenarioCount) {
    return Status::Invalid(count_field, "the scenario count must be in [1, " +
                                            std::to_string(kMaxErrorScenarioCount) + "], got " +
                                            std::to_string(count));
  }
  if (steps < 0 || steps > kMaxErrorScenarioSteps) {
    return Status::Invalid(steps_field, "the scenario steps must be in [0, " +
                                            std::to_string(kMaxErrorScenarioSteps) + "], got " +
                                            std::to_string(steps));
  }
  // count and steps are at most 1e5 and dimension at most 64, so the
  // product fits in 64 bits.
  const long long values = count * (steps + 1) * dimension;
  if (values > kMaxErrorScenarioValues) {
    return Status(StatusCode::kResourceExhausted,
                  "count * (steps + 1) * dimension = " + std::to_string(values) + " exceeds the limit of " +
                      std::to_string(kMaxErrorScenarioValues) + " stored numbers; use fewer scenarios or steps",
                  count_field);
  }
  return Status();
}

// A factor L with L L' = covariance that stays valid for singular PSD
// matrices (a Cholesky factor would not exist). Eigenvalues inside the PSD
// tolerance band are rounding noise of a zero eigenvalue and set to zero, so
// a rank-deficient covariance yields noise exactly in its range.
Eigen::MatrixXd CovarianceFactor(const Eigen::MatrixXd& covariance) {
  const Eigen::MatrixXd symmetric = 0.5 * (covariance + covariance.transpose());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(symmetric);
  const Eigen::VectorXd& eigenvalues = solver.eigenvalues();
  const double floor = kDefinitenessTolerance * eigenvalues.cwiseAbs().maxCoeff();
  Eigen::VectorXd roots(eigenvalues.size());
  for (Eigen::Index i = 0; i < eigenvalues.size(); ++i) {
    roots(i) = eigenvalues(i) > floor ? std::sqrt(eigenvalues(i)) : 0.0;
  }
  return solver.eigenvectors() * roots.asDiagonal();
}

}  // namespace

NoiseModel NoiseModel::Gaussian(Eigen::MatrixXd covariance) {
  NoiseModel model;
  model.kind = NoiseModelKind::kGaussian;
  model.covariance = std::move(covariance);
  return model;
}

NoiseModel NoiseModel::Bootstrap(Eigen::MatrixXd samples) {
  NoiseModel model;
  model.kind = NoiseModelKind::kBootstrap;
  model.samples = std::move(samples);
  return model;
}

Status NoiseModel::Validate(int dimension) const {
  if (dimension < 1) return Status::Invalid("/system", "the state dimension must be >= 1");
  if (kind == NoiseModelKind::kBootstrap) {
    if (samples.rows() < 1 || samples.cols() != dimension) {
      return Status::Invalid("/noise/samples", "the noise samples must have at least one row of " +
                                                   std::to_string(dimension) + " numbers, got " + MatrixShape(samples));
    }
    if (!samples.allFinite()) return Status::Invalid("/noise/samples", "the noise samples must be finite");
    return Status();
  }
  Eigen::VectorXd eigenvalues;
  DRC_RETURN_IF_ERROR(CheckSymmetricMatrix(covariance, dimension, "/noise/covariance", "the covariance", &eigenvalues));
  if (eigenvalues(0) < -kDefinitenessTolerance * eigenvalues.cwiseAbs().maxCoeff()) {
    return Status::Invalid("/noise/covariance",
                           "the covariance must be positive semidefinite; its smallest eigenvalue is " +
                               FormatNumber(eigenvalues(0)));
  }
  return Status();
}

const Eigen::MatrixXd& ErrorScenarios::At(int t) const {
  if (t <= 0) return by_step_.front();
  if (t >= static_cast<int>(by_step_.size())) return by_step_.back();
  return by_step_[static_cast<std::size_t>(t)];
}

StatusOr<ErrorScenarios> ErrorScenarios::Sample(const Eigen::MatrixXd& closed_loop, const NoiseModel& noise,
                                                const ErrorScenarioOptions& options) {
  const Eigen::Index n = closed_loop.rows();
  if (n < 1 || closed_loop.cols() != n || n > kMaxLtiDimension) {
    return Status::Invalid("closed_loop", "the closed loop must be square with 1 to " +
                                          std::to_string(kMaxLtiDimension) + " states, got " +
                                          MatrixShape(closed_loop));
  }
  if (!closed_loop.allFinite()) return Status::Invalid("closed_loop", "the closed loop must be finite");
  DRC_RETURN_IF_ERROR(ValidateSizes(options.count, options.steps, n, "options.count", "options.steps"));
  // The noise check names "/noise/covariance", "/noise/samples": noise.covariance, noise.samples.
  DRC_RETURN_IF_ERROR(NestedArgument(noise.Validate(static_cast<int>(n)), ""));

  const Eigen::Index count = options.count;
  std::mt19937_64 engine(options.seed);
  NormalGenerator normals(engine);
  Eigen::MatrixXd factor_transpose;
  if (noise.kind == NoiseModelKind::kGaussian) factor_transpose = CovarianceFactor(noise.covariance).transpose();
  const auto sample_rows = static_cast<std::uint64_t>(noise.samples.rows());

  std::vector<Eigen::MatrixXd> by_step;
  by_step.reserve(static_cast<std::size_t>(options.steps) + 1);
  by_step.push_back(Eigen::MatrixXd::Zero(count, n));
  const Eigen::MatrixXd closed_loop_transpose = closed_loop.transpose();
  Eigen::MatrixXd disturbance(count, n);
  for (int t = 0; t < options.steps; ++t) {
    if (noise.kind == NoiseModelKind::kGaussian) {
      for (Eigen::Index j = 0; j < count; ++j) {
        for (Eigen::Index i = 0; i < n; ++i) disturbance(j, i) = normals.Next();
      }
      disturbance = (disturbance * factor_transpose).eval();
    } else {
      for (Eigen::Index j = 0; j < count; ++j) {
        disturbance.row(j) = noise.samples.row(static_cast<Eigen::Index>(UniformIndex(engine, sample_rows)));
      }
    }
    // Rows are scenarios, so Phi e becomes e' Phi'. The product is formed
    // before the noise is added so each state is fl(fl(Phi e) + w).
    Eigen::MatrixXd next = by_step.back() * closed_loop_transpose;
    next += disturbance;
    if (!next.allFinite()) {
      return Status::Invalid("closed_loop", "the error trajectories overflowed at step " + std::to_string(t + 1) +
                                            "; the closed loop is unstable");
    }
    by_step.push_back(std::move(next));
  }
  return ErrorScenarios(std::move(by_step));
}

StatusOr<ErrorScenarios> ErrorScenarios::FromSamples(const Eigen::MatrixXd& samples) {
  if (samples.rows() < 1 || samples.rows() > kMaxErrorScenarioCount || samples.cols() < 1 ||
      samples.cols() > kMaxLtiDimension) {
    return Status::Invalid("samples", "the error scenarios must have 1 to " + std::to_string(kMaxErrorScenarioCount) +
                                          " rows and 1 to " + std::to_string(kMaxLtiDimension) + " columns, got " +
                                          MatrixShape(samples));
  }
  if (!samples.allFinite()) return Status::Invalid("samples", "the error scenarios must be finite");
  return ErrorScenarios(std::vector<Eigen::MatrixXd>{samples});
}

std::vector<double> ErrorScenarios::Flatten() const {
  std::vector<double> values;
  values.reserve(by_step_.empty() ? 0 : by_step_.size() * static_cast<std::size_t>(by_step_.front().size()));
  for (const Eigen::MatrixXd& step : by_step_) {
    for (Eigen::Index j = 0; j < step.rows(); ++j) {
      for (Eigen::Index i = 0; i < step.cols(); ++i) values.push_back(step(j, i));
    }
  }
  return values;
}

StatusOr<ErrorScenarios> ErrorScenarios::Unflatten(int count, int steps, int dimension,
                                                   const std::vector<double>& values) {
  if (dimension < 1 || dimension > kMaxLtiDimension) {
    return Status::Invalid("values", "the stored dimension must be in [1, " + std::to_string(kMaxLtiDimension) +
                                         "], got " + std::to_string(dimension));
  }
  const Status sizes = ValidateSizes(count, steps, dimension, "values", "values");
  if (!sizes.ok()) return Status::Invalid("values", "stored scenarios: " + sizes.message());
  const long long expected = static_cast<long long>(count) * (steps + 1LL) * dimension;
  if (static_cast<long long>(values.size()) != expected) {
    return Status::Invalid("values", "expected " + std::to_string(expected) + " stored numbers, got " +
                                         std::to_string(values.size()));
  }
  std::vector<Eigen::MatrixXd> by_step;
  by_step.reserve(static_cast<std::size_t>(steps) + 1);
  std::size_t next = 0;
  for (int t = 0; t <= steps; ++t) {
    Eigen::MatrixXd step(count, dimension);
    for (int j = 0; j < count; ++j) {
      for (int i = 0; i < dimension; ++i) {
        const double value = values[next++];
        if (!std::isfinite(value)) return Status::Invalid("values", "the stored scenarios must be finite");
        step(j, i) = value;
      }
    }
    by_step.push_back(std::move(step));
  }
  return ErrorScenarios(std::move(by_step));
}

}  // namespace drc
