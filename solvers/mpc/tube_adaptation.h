#pragma once

// Online adaptation of a tube controller to the plant it actually runs on.
//
// The paper fixes the ambiguity radius and the error scenarios offline. A
// running controller sees what the plant does: the one-step residual
//   r(k) = x(k+1) - A x(k) - B u(k)
// is exactly the disturbance that drives its tube error, e(k+1) = Phi e(k) +
// r(k), and under a model mismatch A_p = A + Delta it is Delta x(k) + w(k),
// biased where the model's w is not. Two mechanisms use a window of those
// residuals:
//   - the online radius: the shift estimate MMD_hat(model disturbance
//     samples, window) plus a concentration term (the paper's eq.
//     eps_verify, with the window as the "test" sample), clamped to
//     [floor, ceiling], replaces the radius of every constraint whose method
//     has one (gradient, rkhs_norm, kernel; the scenario method has none);
//     with the refresh in "auto", the concentration term alone;
//   - the scenario refresh: the error scenarios are redrawn through Phi from
//     a bootstrap of the window (padded with the model's own disturbance
//     draws while the window is shorter than min_window), so the tube
//     carries the bias the plant has.
// Everything a step decides is a function of the options, the controller's
// seed, the step index and the window, so a controller restored from its
// persisted window decides exactly what the one in memory would have.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "common/status.h"
#include "solvers/mpc/error_scenarios.h"
#include "solvers/robust/robust_method.h"

namespace drc {

/// Which mechanisms run.
enum class AdaptationMode {
  kOff,               ///< neither: the paper's offline controller
  /// The recommended combination: the refresh, and the radius of the
  /// concentration term alone (the refreshed scenarios carry the shift).
  kAuto,
  kRadius,            ///< the online radius only
  kRefresh,           ///< the scenario refresh only
  kRadiusAndRefresh,  ///< both
};

/// "off", "auto", "radius", "refresh", "radius_and_refresh".
const char* AdaptationModeName(AdaptationMode mode);
/// Parses a name above; kInvalidArgument (empty field) otherwise.
StatusOr<AdaptationMode> ParseAdaptationMode(const std::string& name);

/// How the online radius bounds the estimation error on top of the shift.
enum class RadiusConcentration {
  kLemma1,     ///< Lemma 1 for the scenario count: sqrt(1/N) + sqrt(2 ln(1/alpha) / N)
  kBootstrap,  ///< the bootstrap (1 - alpha) quantile of MMD(resampled scenarios, scenarios)
};
/// "lemma1", "bootstrap".
const char* RadiusConcentrationName(RadiusConcentration concentration);
/// Parses a name above; kInvalidArgument (empty field) otherwise.
StatusOr<RadiusConcentration> ParseRadiusConcentration(const std::string& name);

/// The online radius's settings (read when the mode includes it).
struct OnlineRadiusOptions {
  RadiusConcentration concentration = RadiusConcentration::kBootstrap;
  double alpha = 0.15;  ///< the concentration's level, in (0, 1)
  int resamples = 200;  ///< bootstrap resamples B, in [1, 10000]
  /// Smallest radius, >= 0 (> 0 with a kernel constraint, whose majorant's
  /// norm is otherwise unpriced).
  double floor = 0.001;
  double ceiling = 1;   ///< largest radius, >= floor
  /// Draws of the model's disturbance the window is compared with, in [2, 1000].
  int model_samples = 200;
};

/// The scenario refresh's settings (read when the mode includes it).
struct ScenarioRefreshOptions {
  /// Below this many residuals the bootstrap pool is padded with the
  /// model's disturbance draws up to it; in [1, window].
  int min_window = 10;
};

/// A controller's adaptation settings.
struct AdaptationOptions {
  AdaptationMode mode = AdaptationMode::kOff;
  int window = 50;  ///< residuals kept (the newest), in [2, 2000]
  OnlineRadiusOptions radius;
  ScenarioRefreshOptions refresh;

  /// Whether any mechanism runs.
  bool active() const { return mode != AdaptationMode::kOff; }
  /// The online radius runs (kAuto resolved).
  bool uses_radius() const;
  /// The scenario refresh runs (kAuto resolved).
  bool uses_refresh() const;
  /// The online radius adds the shift estimate to the concentration (all
  /// but kAuto, whose refreshed scenarios already carry the shift).
  bool radius_includes_shift() const;
  /// Checks every field; kInvalidArgument naming it relative to the
  /// adaptation object ("window", "radius.alpha", "refresh.min_window", ...).
  Status Validate() const;
};

/// Where a step's error scenarios came from.
enum class ScenarioSource {
  kModel,      ///< the offline draws from the model's noise
  kMixed,      ///< a bootstrap of the window padded with model draws
  kResiduals,  ///< a bootstrap of the window alone
};
/// "model", "mixed", "residuals".
const char* ScenarioSourceName(ScenarioSource source);

/// What a step's adaptation used (ControlStep::adaptation).
struct AdaptationReport {
  bool active = false;        ///< false: adaptation off, the rest unset
  std::vector<double> radius;  ///< per state constraint, the radius of its solve (0 for scenario)
  double shift = 0;           ///< MMD_hat(model samples, window); 0 below 2 residuals
  double concentration = 0;   ///< the online radius's concentration term; 0 without it
  ScenarioSource scenario_source = ScenarioSource::kModel;
  int window = 0;             ///< residuals in the window
};

/// The residuals a controller has observed: the newest `capacity` of them,
/// plus the last measurement and input, which the next measurement turns
/// into a residual. Plain value type.
struct ResidualWindow {
  int capacity = 0;             ///< most residuals kept
  int inputs = 0;               ///< m, the length of last_input
  Eigen::MatrixXd residuals;    ///< rows oldest first, n columns, at most capacity rows
  bool has_last = false;        ///< a step has run since the start (or reset)
  Eigen::VectorXd last_state;   ///< x(k-1), length n
  Eigen::VectorXd last_input;   ///< u(k-1), length m

  /// An empty window of `capacity` for n states and m inputs.
  static ResidualWindow Empty(int capacity, int n, int m);
  /// Appends x - A last_state - B last_input when has_last (the oldest
  /// falls out beyond capacity). `x` must be finite and of length n.
  void Observe(const Eigen::VectorXd& x, const Eigen::MatrixXd& A, const Eigen::MatrixXd& B);
  /// Remembers the step's measurement and input for the next Observe.
  void Remember(const Eigen::VectorXd& x, const Eigen::VectorXd& u);

  /// The persisted layout: [1 (version), capacity, n, m, has_last, count,
  /// last_state (n), last_input (m), residuals row-major (count * n)], with
  /// integers as exact doubles; last_state and last_input are zeros when
  /// has_last is false.
  std::vector<double> Flatten() const;
  /// Inverse of Flatten for n states (m is read from the layout, 1..64);
  /// bit-exact. Fails with kInvalidArgument at "adaptation" when the layout
  /// does not hold together.
  static StatusOr<ResidualWindow> Unflatten(const std::vector<double>& values, int n);
};

/// The unbiased MMD between the model's disturbance samples (rows) and the
/// window's residuals (rows) under the Gaussian kernel of `bandwidth`:
/// sqrt(max(0, MMD^2_u)); 0 when the window has fewer than 2 residuals.
double ShiftEstimate(const Eigen::MatrixXd& model_samples, const Eigen::MatrixXd& residuals, double bandwidth);

/// The online radius: clamp(shift + concentration, floor, ceiling).
double ClampedRadius(double shift, double concentration, const OnlineRadiusOptions& options);

/// The bootstrap pool of the scenario refresh: the window's residuals and,
/// while there are fewer than min_window of them, the first min_window -
/// count rows of `model_samples` translated by the residuals' mean after
/// them (a few residuals show the plant's bias well before their spread). Its source is kModel for an
/// empty window (the pool is then empty: keep the offline scenarios),
/// kMixed while padded, kResiduals after.
Eigen::MatrixXd RefreshPool(const Eigen::MatrixXd& residuals, const Eigen::MatrixXd& model_samples,
                            int min_window, ScenarioSource* source);

/// The seed of step `step`'s refresh draws: SplitMix64-mixed from the
/// controller's seed, so that steps share no engine state.
std::uint64_t RefreshSeed(std::uint64_t seed, std::int64_t step);

/// The part of a controller's adaptation fixed at create: the options, the
/// model's disturbance samples, the bandwidth of the shift estimate and the
/// concentration term. Immutable; Decide is a pure function of its inputs.
class TubeAdaptation {
 public:
  /// What one step uses.
  struct Decision {
    AdaptationReport report;
    /// The refreshed error scenarios (same count, steps and dimension as the
    /// offline ones; for supplied stationary samples, the last step of
    /// trajectories long enough for Phi to forget e(0)); empty (count() == 0)
    /// when the offline ones stay.
    ErrorScenarios scenarios;
  };

  /// An inactive adaptation (Decide is not to be called).
  TubeAdaptation() = default;

  /// Builds the fixed part for a controller whose offline error scenarios
  /// are `scenarios` (drawn through `closed_loop`, n x n), whose state
  /// constraints use `methods`, whose model noise is `noise`, seeded `seed`.
  /// Draws options.radius.model_samples disturbances from `noise`; the shift
  /// bandwidth is their median heuristic; the bootstrap concentration
  /// resamples the settled scenarios e(steps) (the first 1000 of them;
  /// kResourceExhausted at "adaptation.radius.resamples" beyond 2e9 Gram
  /// lookups) with
  /// the first kernel method's bandwidth when it has one, else their median
  /// heuristic. Fails with kInvalidArgument at "adaptation.window", "adaptation.radius.alpha", ... for invalid
  /// options, at "adaptation.radius.concentration" when a bootstrap has
  /// fewer than 2 distinct scenarios to resample, and with the noise's own
  /// errors.
  static StatusOr<TubeAdaptation> Create(const AdaptationOptions& options, const NoiseModel& noise,
                                         const ErrorScenarios& scenarios, const std::vector<RobustMethod>& methods,
                                         const Eigen::MatrixXd& closed_loop, std::uint64_t seed);

  const AdaptationOptions& options() const { return options_; }
  /// The model's disturbance draws, model_samples x n.
  const Eigen::MatrixXd& model_samples() const { return model_samples_; }
  /// The online radius's concentration term (0 when the radius is off).
  double concentration() const { return concentration_; }

  /// The radius of each constraint and the scenarios of step `step` given
  /// the window as it is before the step's solve. Fails only when the
  /// refresh's sampling fails (an overflowing trajectory, kInvalidArgument
  /// at "adaptation.refresh").
  StatusOr<Decision> Decide(std::int64_t step, const ResidualWindow& window) const;

 private:
  AdaptationOptions options_;
  Eigen::MatrixXd model_samples_;
  Eigen::MatrixXd closed_loop_;
  std::vector<double> offline_radius_;  // each method's own epsilon
  std::vector<bool> has_radius_;        // the method has one (not kScenario)
  double shift_bandwidth_ = 1;
  double concentration_ = 0;
  int scenario_count_ = 0;
  int scenario_steps_ = 0;
  int settle_steps_ = 0;  // with supplied (stationary) scenarios: the refresh's trajectory length
  std::uint64_t seed_ = 0;
};

}  // namespace drc
