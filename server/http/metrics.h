#pragma once

// A small Prometheus registry rendering text exposition format 0.0.4.
// Written here because Debian ships no prometheus-cpp package (and the
// daemon needs only counters, gauges and fixed-bucket histograms).
//
// Thread-safety: every family has its own mutex; Increment/Set/Observe and
// RenderPrometheusText may be called from any thread at any time. Families
// must be added before other threads use the registry (Add* is not meant
// to race with rendering, though it is locked too).

#include <cstddef>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

namespace drc::http {

/// Label values of one series, in the order of the family's label names.
using LabelValues = std::vector<std::string>;

/// Formats a sample value as Prometheus expects: integers without a
/// fraction, other numbers in the shortest form that reads back exactly,
/// "+Inf", "-Inf" and "NaN".
std::string FormatMetricValue(double value);

/// Escapes a label value (backslash, double quote, newline).
std::string EscapeLabelValue(std::string_view value);

/// Common part of the three family kinds.
class MetricFamily {
 public:
  virtual ~MetricFamily() = default;
  /// Appends this family's HELP, TYPE and sample lines to `out` (takes the
  /// family's lock).
  virtual void Render(std::string* out) const = 0;
  /// The metric name ("drcd_queue_depth").
  const std::string& name() const { return name_; }

 protected:
  MetricFamily(std::string name, std::string help, std::vector<std::string> label_names);
  /// `{a="x",b="y"}` for `values` (empty string without labels); `extra`
  /// is appended as a last label (the histogram's le).
  std::string LabelText(const LabelValues& values, std::string_view extra = {}) const;
  void RenderHeader(std::string* out, std::string_view type) const;
  /// True when `values` has one value per label name (else the call is a
  /// programming error and is ignored rather than corrupting the output).
  bool HasArity(const LabelValues& values) const { return values.size() == label_names_.size(); }

  std::string name_;
  std::string help_;
  std::vector<std::string> label_names_;
  mutable std::mutex mutex_;
};

/// A monotonically increasing counter per label combination.
class CounterFamily final : public MetricFamily {
 public:
  /// Prefer MetricsRegistry::AddCounter, which owns the family.
  CounterFamily(std::string name, std::string help, std::vector<std::string> label_names)
      : MetricFamily(std::move(name), std::move(help), std::move(label_names)) {}
  /// Adds `amount` (ignored unless > 0) to the series `labels`.
  void Increment(const LabelValues& labels = {}, double amount = 1);
  /// Samples `sample()` for the series `labels` at every render, for a
  /// count kept elsewhere (the store's commits); the sample must never
  /// decrease. Replaces any incremented value of `labels`.
  void SetCallback(const LabelValues& labels, std::function<double()> sample);
  /// The current value of `labels` (0 when never incremented; a callback
  /// is sampled).
  double Value(const LabelValues& labels = {}) const;
  /// See MetricFamily::Render; callbacks are sampled outside the lock.
  void Render(std::string* out) const override;

 private:
  std::map<LabelValues, double> values_;
  std::map<LabelValues, std::function<double()>> callbacks_;
};

/// A value that goes up and down, set directly or sampled by a callback
/// at render time (the callback must be thread-safe and must not call back
/// into this family).
class GaugeFamily final : public MetricFamily {
 public:
  /// Prefer MetricsRegistry::AddGauge, which owns the family.
  GaugeFamily(std::string name, std::string help, std::vector<std::string> label_names)
      : MetricFamily(std::move(name), std::move(help), std::move(label_names)) {}
  /// Sets the series `labels` to `value` (replacing any callback).
  void Set(const LabelValues& labels, double value);
  /// Set for an unlabelled gauge.
  void Set(double value) { Set({}, value); }
  /// Adds `delta` (may be negative) to the series `labels`.
  void Add(const LabelValues& labels, double delta);
  /// Samples `sample()` for the series `labels` at every render.
  void SetCallback(const LabelValues& labels, std::function<double()> sample);
  /// The current value (a callback is sampled).
  double Value(const LabelValues& labels = {}) const;
  /// See MetricFamily::Render; callbacks are sampled outside the lock.
  void Render(std::string* out) const override;

 private:
  std::map<LabelValues, double> values_;
  std::map<LabelValues, std::function<double()>> callbacks_;
};

/// Observations counted into fixed upper bounds (seconds for durations).
class HistogramFamily final : public MetricFamily {
 public:
  /// Prefer MetricsRegistry::AddHistogram, which owns the family.
  /// `upper_bounds` must be increasing; +Inf is implicit.
  HistogramFamily(std::string name, std::string help, std::vector<std::string> label_names,
                  std::vector<double> upper_bounds);
  /// Counts `value` into the series `labels`.
  void Observe(const LabelValues& labels, double value);
  /// Number of observations of `labels`.
  size_t Count(const LabelValues& labels = {}) const;
  /// Sum of the observations of `labels` (0 when none).
  double Sum(const LabelValues& labels = {}) const;
  /// See MetricFamily::Render: cumulative `_bucket{le=..}`, `_sum`, `_count`.
  void Render(std::string* out) const override;

 private:
  struct Series {
    std::vector<size_t> bucket_counts;  // per bound, not cumulative; last = +Inf
    double sum = 0;
    size_t count = 0;
  };
  std::vector<double> upper_bounds_;
  std::map<LabelValues, Series> series_;
};

/// Buckets for HTTP latency, in seconds (1 ms .. 10 s).
std::vector<double> HttpLatencyBuckets();
/// Buckets for solve durations, in seconds (1 ms .. 60 s).
std::vector<double> SolveDurationBuckets();
/// Buckets for a queue wait or a store write, in seconds (50 us .. 1 s).
std::vector<double> FineLatencyBuckets();

/// Owns metric families and renders them in registration order.
class MetricsRegistry {
 public:
  /// Adds a counter family; the name should end in `_total`. Returns a
  /// reference valid as long as the registry. Adding a name twice returns
  /// the existing family when it has the same kind, else aborts the program
  /// (two meanings of one metric name is a programming error).
  CounterFamily& AddCounter(std::string name, std::string help,
                            std::vector<std::string> label_names = {});
  /// Adds a gauge family (see AddCounter).
  GaugeFamily& AddGauge(std::string name, std::string help,
                        std::vector<std::string> label_names = {});
  /// Adds a histogram family (see AddCounter).
  HistogramFamily& AddHistogram(std::string name, std::string help,
                                std::vector<std::string> label_names,
                                std::vector<double> upper_bounds);

  /// The whole registry in text format 0.0.4 (serve as
  /// kPrometheusContentType).
  std::string RenderPrometheusText() const;

 private:
  template <typename Family, typename... Args>
  Family& AddFamily(std::string name, Args&&... args);

  mutable std::mutex mutex_;
  std::vector<std::unique_ptr<MetricFamily>> families_;
};

/// Content-Type of /metrics (the contract's media type).
inline constexpr std::string_view kPrometheusContentType = "text/plain; version=0.0.4";

/// drcd's metric families, declared once so that names and labels are the
/// same everywhere. The references point into `registry`, which must outlive
/// this object. DDS families (samples in/out, ...) are to be added here too.
struct DrcdMetrics {
  explicit DrcdMetrics(MetricsRegistry& registry);

  /// Requests by route template, method and status code (HttpApplication).
  CounterFamily& http_requests_total;
  /// Request latency by route template, seconds (HttpApplication).
  HistogramFamily& http_request_duration_seconds;
  /// Solve time by operation ("tighten", "step", ...), seconds (the pool).
  HistogramFamily& solve_duration_seconds;
  /// Time a job waited for a worker, by operation, seconds (JobRunner).
  HistogramFamily& queue_wait_seconds;
  /// The durable write of a controller's new state, by operation ("step",
  /// "reset"), seconds (ControllerRegistry).
  HistogramFamily& store_write_seconds;
  /// A whole controller operation in drcd (store read, worker job, store
  /// write), by operation, seconds (ControllerRegistry): with the three
  /// above it shows where a step's time goes.
  HistogramFamily& controller_operation_duration_seconds;
  /// Jobs a worker ran, by worker ("0", "1") and priority ("interactive",
  /// "batch") (JobRunner): whether both workers carry the load.
  CounterFamily& worker_jobs_total;
  /// Experiment runs computed, by how many chunks were in flight with it
  /// ("1", or "2": both workers) (ExperimentRunner).
  CounterFamily& experiment_runs_total;
  /// Requests waiting for a worker, by priority ("interactive", "batch").
  GaugeFamily& queue_depth;
  /// Solver worker processes alive.
  GaugeFamily& workers_alive;
  /// Solver worker processes restarted after dying.
  CounterFamily& worker_restarts_total;
  /// Controller state writes committed to the store (sampled from
  /// Store::commit_counts).
  CounterFamily& store_state_writes_total;
  /// The commits that carried them: fewer commits than writes is group
  /// commit sharing transactions (and, with --durability power, fsyncs).
  CounterFamily& store_state_commits_total;
  /// Controllers in the store.
  GaugeFamily& controllers;
  /// Adaptive controllers' steps by the source of their scenarios
  /// ("model", "mixed", "residuals") (ControllerRegistry).
  CounterFamily& adaptive_steps_total;
  /// The radius an adaptive step used, the mean over its constraints that
  /// have one (ControllerRegistry): how far the online radius moved.
  HistogramFamily& adaptive_radius;
  /// The shift estimate MMD_hat(model noise, residual window) of an
  /// adaptive step (ControllerRegistry).
  HistogramFamily& adaptive_shift;
  /// GET /v1/controllers/{id}/events streams open now (ControllerEventHub).
  GaugeFamily& event_streams;
};

}  // namespace drc::http
