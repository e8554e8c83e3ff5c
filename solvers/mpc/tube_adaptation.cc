#include "solvers/mpc/tube_adaptation.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "solvers/kernel/bootstrap_radius.h"
#include "solvers/kernel/gaussian_kernel.h"
#include "solvers/mpc/argument_path.h"

namespace drc {
namespace {

constexpr int kLayoutVersion = 1;
constexpr int kMaxWindow = 2000;
constexpr int kMaxModelSamples = 1000;
// The bootstrap concentration resamples at most this many settled
// scenarios, and at most kMaxBootstrapLookups Gram entries in all.
constexpr Eigen::Index kMaxBootstrapScenarios = 1000;
constexpr double kMaxBootstrapLookups = 2e9;
constexpr int kMaxResamples = 10000;

std::uint64_t Mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

bool IsCount(double value, double low, double high) {
  return std::isfinite(value) && value >= low && value <= high && value == std::floor(value);
}

}  // namespace

const char* AdaptationModeName(AdaptationMode mode) {
  switch (mode) {
    case AdaptationMode::kOff: return "off";
    case AdaptationMode::kAuto: return "auto";
    case AdaptationMode::kRadius: return "radius";
    case AdaptationMode::kRefresh: return "refresh";
    case AdaptationMode::kRadiusAndRefresh: return "radius_and_refresh";
  }
  return "off";
}

StatusOr<AdaptationMode> ParseAdaptationMode(const std::string& name) {
  for (AdaptationMode mode : {AdaptationMode::kOff, AdaptationMode::kAuto, AdaptationMode::kRadius,
                              AdaptationMode::kRefresh, AdaptationMode::kRadiusAndRefresh}) {
    if (name == AdaptationModeName(mode)) return mode;
  }
  return Status::Invalid("", "must be off, auto, radius, refresh or radius_and_refresh, got '" + name + "'");
}

const char* RadiusConcentrationName(RadiusConcentration concentration) {
  return concentration == RadiusConcentration::kLemma1 ? "lemma1" : "bootstrap";
}

StatusOr<RadiusConcentration> ParseRadiusConcentration(const std::string& name) {
  if (name == "lemma1") return RadiusConcentration::kLemma1;
  if (name == "bootstrap") return RadiusConcentration::kBootstrap;
  return Status::Invalid("", "must be lemma1 or bootstrap, got '" + name + "'");
}

const char* ScenarioSourceName(ScenarioSource source) {
  switch (source) {
    case ScenarioSource::kModel: return "model";
    case ScenarioSource::kMixed: return "mixed";
    case ScenarioSource::kResiduals: return "residuals";
  }
  return "model";
}

// The recommended combination ("auto") is the scenario refresh with a
// radius of the concentration term alone: the refreshed scenarios already
// carry the shift, so adding MMD_hat(model, window) again counts it twice
// (on the paper's closed loop that makes steps infeasible), while what is
// left is the sampling error of the scenarios, the bootstrap's radius
// rather than Lemma 1's worst case (the README's adaptation tables, chosen
// on seed 1 and reported on seed 2).
bool AdaptationOptions::uses_radius() const {
  return mode == AdaptationMode::kAuto || mode == AdaptationMode::kRadius ||
         mode == AdaptationMode::kRadiusAndRefresh;
}

bool AdaptationOptions::radius_includes_shift() const { return mode != AdaptationMode::kAuto; }

bool AdaptationOptions::uses_refresh() const {
  return mode == AdaptationMode::kAuto || mode == AdaptationMode::kRefresh ||
         mode == AdaptationMode::kRadiusAndRefresh;
}

Status AdaptationOptions::Validate() const {
  if (window < 2 || window > kMaxWindow) {
    return Status::Invalid("window", "must be between 2 and " + std::to_string(kMaxWindow));
  }
  if (!(radius.alpha > 0 && radius.alpha < 1)) return Status::Invalid("radius.alpha", "must be in (0, 1)");
  if (radius.resamples < 1 || radius.resamples > kMaxResamples) {
    return Status::Invalid("radius.resamples", "must be between 1 and " + std::to_string(kMaxResamples));
  }
  if (!(radius.floor >= 0) || !std::isfinite(radius.floor)) {
    return Status::Invalid("radius.floor", "must be a finite number >= 0");
  }
  if (!(radius.ceiling >= radius.floor) || !std::isfinite(radius.ceiling)) {
    return Status::Invalid("radius.ceiling", "must be a finite number >= the floor");
  }
  if (radius.model_samples < 2 || radius.model_samples > kMaxModelSamples) {
    return Status::Invalid("radius.model_samples", "must be between 2 and " + std::to_string(kMaxModelSamples));
  }
  if (refresh.min_window < 1 || refresh.min_window > window) {
    return Status::Invalid("refresh.min_window", "must be between 1 and the window");
  }
  return Status();
}

ResidualWindow ResidualWindow::Empty(int capacity, int n, int m) {
  ResidualWindow window;
  window.capacity = capacity;
  window.inputs = m;
  window.residuals.resize(0, n);
  return window;
}

void ResidualWindow::Observe(const Eigen::VectorXd& x, const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  if (!has_last) return;
  const Eigen::RowVectorXd residual = (x - A * last_state - B * last_input).transpose();
  const Eigen::Index kept = std::min<Eigen::Index>(residuals.rows(), capacity - 1);
  Eigen::MatrixXd next(kept + 1, residuals.cols());
  next.topRows(kept) = residuals.bottomRows(kept);
  next.row(kept) = residual;
  residuals = std::move(next);
}

void ResidualWindow::Remember(const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
  has_last = true;
  last_state = x;
  last_input = u;
}

std::vector<double> ResidualWindow::Flatten() const {
  const int n = static_cast<int>(residuals.cols()), m = inputs;
  const Eigen::Index count = residuals.rows();
  std::vector<double> values = {static_cast<double>(kLayoutVersion), static_cast<double>(capacity),
                                static_cast<double>(n), static_cast<double>(m), has_last ? 1.0 : 0.0,
                                static_cast<double>(count)};
  for (int i = 0; i < n; ++i) values.push_back(has_last ? last_state[i] : 0.0);
  for (int i = 0; i < m; ++i) values.push_back(has_last ? last_input[i] : 0.0);
  for (Eigen::Index r = 0; r < count; ++r) {
    for (int c = 0; c < n; ++c) values.push_back(residuals(r, c));
  }
  return values;
}

StatusOr<ResidualWindow> ResidualWindow::Unflatten(const std::vector<double>& values, int n) {
  auto invalid = [](const std::string& why) { return Status::Invalid("adaptation", "the adaptation state " + why); };
  if (values.size() < 6) return invalid("is too short");
  if (values[0] != kLayoutVersion) return invalid("has an unknown layout");
  if (!IsCount(values[1], 2, kMaxWindow)) return invalid("has a bad capacity");
  if (values[2] != n || !IsCount(values[3], 1, 64)) return invalid("does not have this controller's dimensions");
  const int m = static_cast<int>(values[3]);
  if (values[4] != 0 && values[4] != 1) return invalid("has a bad has_last flag");
  if (!IsCount(values[5], 0, values[1])) return invalid("has a bad residual count");
  const auto count = static_cast<std::size_t>(values[5]);
  const std::size_t expected = 6 + static_cast<std::size_t>(n + m) + count * static_cast<std::size_t>(n);
  if (values.size() != expected) return invalid("has the wrong length");
  ResidualWindow window = Empty(static_cast<int>(values[1]), n, m);
  std::size_t at = 6;
  window.has_last = values[4] == 1;
  window.last_state = Eigen::Map<const Eigen::VectorXd>(values.data() + at, n);
  at += static_cast<std::size_t>(n);
  window.last_input = Eigen::Map<const Eigen::VectorXd>(values.data() + at, m);
  at += static_cast<std::size_t>(m);
  window.residuals.resize(static_cast<Eigen::Index>(count), n);
  for (Eigen::Index r = 0; r < window.residuals.rows(); ++r) {
    for (int c = 0; c < n; ++c) window.residuals(r, c) = values[at++];
  }
  if (!window.has_last) {
    window.last_state.resize(0);
    window.last_input.resize(0);
  }
  return window;
}

double ShiftEstimate(const Eigen::MatrixXd& model_samples, const Eigen::MatrixXd& residuals, double bandwidth) {
  if (residuals.rows() < 2) return 0;
  StatusOr<double> squared = UnbiasedMmdSquared(model_samples, residuals, bandwidth);
  return squared.ok() ? MmdFromSquared(*squared) : 0;
}

double ClampedRadius(double shift, double concentration, const OnlineRadiusOptions& options) {
  return std::clamp(shift + concentration, options.floor, options.ceiling);
}

Eigen::MatrixXd RefreshPool(const Eigen::MatrixXd& residuals, const Eigen::MatrixXd& model_samples, int min_window,
                            ScenarioSource* source) {
  const Eigen::Index count = residuals.rows();
  if (count == 0) {
    *source = ScenarioSource::kModel;
    return Eigen::MatrixXd(0, residuals.cols());
  }
  const Eigen::Index padding = std::min<Eigen::Index>(std::max<Eigen::Index>(0, min_window - count),
                                                      model_samples.rows());
  *source = padding > 0 ? ScenarioSource::kMixed : ScenarioSource::kResiduals;
  Eigen::MatrixXd pool(count + padding, residuals.cols());
  pool.topRows(count) = residuals;
  // The padding carries the window's mean: a few residuals reveal the
  // plant's bias long before their spread means anything, and the model's
  // draws supply the spread meanwhile.
  const Eigen::RowVectorXd bias = residuals.colwise().mean();
  pool.bottomRows(padding) = model_samples.topRows(padding).rowwise() + bias;
  return pool;
}

std::uint64_t RefreshSeed(std::uint64_t seed, std::int64_t step) {
  return Mix(seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(step) * 0xD1B54A32D192ED03ull + 1);
}

StatusOr<TubeAdaptation> TubeAdaptation::Create(const AdaptationOptions& options, const NoiseModel& noise,
                                                const ErrorScenarios& scenarios,
                                                const std::vector<RobustMethod>& methods,
                                                const Eigen::MatrixXd& closed_loop, std::uint64_t seed) {
  if (Status valid = options.Validate(); !valid.ok()) return NestedArgument(valid, "adaptation");
  const int n = scenarios.dimension();
  TubeAdaptation adaptation;
  adaptation.options_ = options;
  adaptation.closed_loop_ = closed_loop;
  adaptation.scenario_count_ = scenarios.count();
  adaptation.scenario_steps_ = scenarios.steps();
  if (scenarios.steps() == 0) {
    // Supplied error samples stand for the settled error law; a refresh
    // draws trajectories until Phi has forgotten e(0) = 0 (rho(Phi)^t <=
    // 1e-6) and keeps their last step.
    const double rho = closed_loop.eigenvalues().cwiseAbs().maxCoeff();
    adaptation.settle_steps_ =
        rho <= 1e-6 ? 1 : static_cast<int>(std::min(100.0, std::ceil(std::log(1e-6) / std::log(std::min(rho, 0.99)))));
  }
  adaptation.seed_ = seed;
  for (const RobustMethod& method : methods) {
    adaptation.offline_radius_.push_back(method.kind == RobustMethodKind::kScenario ? 0 : method.epsilon);
    adaptation.has_radius_.push_back(method.kind != RobustMethodKind::kScenario);
  }
  // w(0..M-1) as one trajectory through a zero closed loop: M independent draws.
  StatusOr<ErrorScenarios> draws =
      ErrorScenarios::Sample(Eigen::MatrixXd::Zero(n, n), noise,
                             ErrorScenarioOptions{1, options.radius.model_samples, Mix(seed ^ 0x5EEDull)});
  if (!draws.ok()) return NestedArgument(draws.status(), "");
  adaptation.model_samples_.resize(options.radius.model_samples, n);
  for (int t = 1; t <= options.radius.model_samples; ++t) adaptation.model_samples_.row(t - 1) = draws->At(t).row(0);
  StatusOr<double> shift_bandwidth = MedianHeuristicBandwidth(adaptation.model_samples_);
  // A degenerate noise (all draws equal) has no length scale; any positive
  // one then measures the shift from a point mass.
  adaptation.shift_bandwidth_ = shift_bandwidth.ok() ? *shift_bandwidth : 1.0;
  if (!options.uses_radius()) return adaptation;
  if (options.radius.concentration == RadiusConcentration::kLemma1) {
    StatusOr<double> lemma = MmdBallRadius(scenarios.count(), options.radius.alpha, 1.0);
    if (!lemma.ok()) return NestedArgument(lemma.status(), "adaptation.radius.alpha");
    adaptation.concentration_ = *lemma;
    return adaptation;
  }
  const Eigen::MatrixXd& settled = scenarios.At(scenarios.steps());
  const Eigen::MatrixXd resampled = settled.topRows(std::min<Eigen::Index>(settled.rows(), kMaxBootstrapScenarios));
  const double rows = static_cast<double>(resampled.rows());
  if (options.radius.resamples * rows * rows > kMaxBootstrapLookups) {
    return Status(StatusCode::kResourceExhausted,
                  "resamples x scenarios^2 must be at most 2e9 (" + std::to_string(resampled.rows()) + " scenarios)",
                  "adaptation.radius.resamples");
  }
  BootstrapRadiusOptions bootstrap;
  bootstrap.resamples = options.radius.resamples;
  bootstrap.alpha = options.radius.alpha;
  bootstrap.seed = Mix(seed ^ 0xB007ull);
  for (const RobustMethod& method : methods) {
    if (method.kind == RobustMethodKind::kKernel && method.bandwidth.has_value()) {
      bootstrap.bandwidth = method.bandwidth;
      break;
    }
  }
  StatusOr<BootstrapRadius> radius = BootstrapMmdRadius(resampled, bootstrap);
  if (!radius.ok()) {
    return Status::Invalid("adaptation.radius.concentration",
                           "the bootstrap cannot resample these error scenarios: " + radius.status().message());
  }
  adaptation.concentration_ = radius->epsilon;
  return adaptation;
}

StatusOr<TubeAdaptation::Decision> TubeAdaptation::Decide(std::int64_t step, const ResidualWindow& window) const {
  Decision decision;
  AdaptationReport& report = decision.report;
  report.active = true;
  report.window = static_cast<int>(window.residuals.rows());
  report.shift = ShiftEstimate(model_samples_, window.residuals, shift_bandwidth_);
  report.radius = offline_radius_;
  if (options_.uses_radius()) {
    report.concentration = concentration_;
    const double radius =
        ClampedRadius(options_.radius_includes_shift() ? report.shift : 0.0, concentration_, options_.radius);
    for (std::size_t c = 0; c < report.radius.size(); ++c) {
      if (has_radius_[c]) report.radius[c] = radius;
    }
  }
  report.scenario_source = ScenarioSource::kModel;
  if (!options_.uses_refresh()) return decision;
  const Eigen::MatrixXd pool =
      RefreshPool(window.residuals, model_samples_, options_.refresh.min_window, &report.scenario_source);
  if (pool.rows() == 0) return decision;
  StatusOr<ErrorScenarios> refreshed = Status();
  if (scenario_steps_ > 0) {
    refreshed = ErrorScenarios::Sample(closed_loop_, NoiseModel::Bootstrap(pool),
                                       ErrorScenarioOptions{scenario_count_, scenario_steps_, RefreshSeed(seed_, step)});
  } else {
    // Only the settled step is kept: e <- Phi e + w, one step of draws at a
    // time, so that memory stays at one set.
    const NoiseModel residuals = NoiseModel::Bootstrap(pool);
    const Eigen::MatrixXd zero = Eigen::MatrixXd::Zero(closed_loop_.rows(), closed_loop_.cols());
    Eigen::MatrixXd errors = Eigen::MatrixXd::Zero(scenario_count_, closed_loop_.rows());
    Status drawn;
    for (int t = 0; t < settle_steps_; ++t) {
      StatusOr<ErrorScenarios> draws = ErrorScenarios::Sample(
          zero, residuals, ErrorScenarioOptions{scenario_count_, 1, RefreshSeed(seed_ + static_cast<std::uint64_t>(t), step)});
      if (!draws.ok()) {
        drawn = draws.status();
        break;
      }
      errors = errors * closed_loop_.transpose() + draws->At(1);
    }
    refreshed = drawn.ok() ? ErrorScenarios::FromSamples(errors) : StatusOr<ErrorScenarios>(drawn);
  }
  if (!refreshed.ok()) {
    return Status::Invalid("adaptation.refresh", "the refreshed scenarios cannot be drawn: " + refreshed.status().message());
  }
  decision.scenarios = std::move(*refreshed);
  return decision;
}

}  // namespace drc
