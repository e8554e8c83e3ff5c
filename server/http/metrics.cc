#include "server/http/metrics.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <utility>

namespace drc::http {

std::string FormatMetricValue(double value) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "+Inf" : "-Inf";
  if (value == std::floor(value) && std::fabs(value) < 1e15) {
    return std::to_string(static_cast<long long>(value));
  }
  char buffer[64];
  auto [end, error] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  if (error != std::errc()) return "NaN";
  return std::string(buffer, end);
}

std::string EscapeLabelValue(std::string_view value) {
  std::string out;
  out.reserve(value.size());
  for (char c : value) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '"') {
      out += "\\\"";
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

namespace {

// HELP text escapes backslash and newline only (format 0.0.4).
std::string EscapeHelp(std::string_view help) {
  std::string out;
  for (char c : help) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

using SeriesValues = std::map<LabelValues, double>;
using SeriesCallbacks = std::map<LabelValues, std::function<double()>>;

// A family's values with its callbacks sampled. The maps are copied under
// `mutex` and the callbacks run outside it: they may take the
// application's locks.
SeriesValues SampleSeries(std::mutex& mutex, const SeriesValues& values, const SeriesCallbacks& callbacks) {
  SeriesValues sampled;
  SeriesCallbacks samplers;
  {
    std::lock_guard lock(mutex);
    sampled = values;
    samplers = callbacks;
  }
  for (const auto& [labels, sample] : samplers) sampled[labels] = sample();
  return sampled;
}

// The value of one series: its callback sampled outside `mutex`, else its
// value, else 0.
double SampleOne(std::mutex& mutex, const SeriesValues& values, const SeriesCallbacks& callbacks,
                 const LabelValues& labels) {
  std::function<double()> sample;
  {
    std::lock_guard lock(mutex);
    if (auto found = callbacks.find(labels); found != callbacks.end()) {
      sample = found->second;
    } else {
      auto value = values.find(labels);
      return value == values.end() ? 0 : value->second;
    }
  }
  return sample();
}

}  // namespace

MetricFamily::MetricFamily(std::string name, std::string help, std::vector<std::string> label_names)
    : name_(std::move(name)), help_(std::move(help)), label_names_(std::move(label_names)) {}

std::string MetricFamily::LabelText(const LabelValues& values, std::string_view extra) const {
  if (label_names_.empty() && extra.empty()) return "";
  std::string out = "{";
  for (size_t i = 0; i < label_names_.size(); ++i) {
    if (i > 0) out += ',';
    out += label_names_[i] + "=\"" + EscapeLabelValue(values[i]) + "\"";
  }
  if (!extra.empty()) {
    if (!label_names_.empty()) out += ',';
    out += extra;
  }
  out += '}';
  return out;
}

void MetricFamily::RenderHeader(std::string* out, std::string_view type) const {
  *out += "# HELP " + name_ + " " + EscapeHelp(help_) + "\n";
  *out += "# TYPE " + name_ + " " + std::string(type) + "\n";
}

void CounterFamily::Increment(const LabelValues& labels, double amount) {
  if (!HasArity(labels) || !(amount > 0)) return;
  std::lock_guard lock(mutex_);
  values_[labels] += amount;
}

void CounterFamily::SetCallback(const LabelValues& labels, std::function<double()> sample) {
  if (!HasArity(labels) || !sample) return;
  std::lock_guard lock(mutex_);
  values_.erase(labels);
  callbacks_[labels] = std::move(sample);
}

double CounterFamily::Value(const LabelValues& labels) const {
  return SampleOne(mutex_, values_, callbacks_, labels);
}

void CounterFamily::Render(std::string* out) const {
  RenderHeader(out, "counter");
  const SeriesValues values = SampleSeries(mutex_, values_, callbacks_);
  // An unlabelled family is shown from the start, so that rate() sees 0.
  if (values.empty() && label_names_.empty()) *out += name_ + " 0\n";
  for (const auto& [labels, value] : values) {
    *out += name_ + LabelText(labels) + " " + FormatMetricValue(value) + "\n";
  }
}

void GaugeFamily::Set(const LabelValues& labels, double value) {
  if (!HasArity(labels)) return;
  std::lock_guard lock(mutex_);
  callbacks_.erase(labels);
  values_[labels] = value;
}

void GaugeFamily::Add(const LabelValues& labels, double delta) {
  if (!HasArity(labels)) return;
  std::lock_guard lock(mutex_);
  callbacks_.erase(labels);
  values_[labels] += delta;
}

void GaugeFamily::SetCallback(const LabelValues& labels, std::function<double()> sample) {
  if (!HasArity(labels) || !sample) return;
  std::lock_guard lock(mutex_);
  values_.erase(labels);
  callbacks_[labels] = std::move(sample);
}

double GaugeFamily::Value(const LabelValues& labels) const {
  return SampleOne(mutex_, values_, callbacks_, labels);
}

void GaugeFamily::Render(std::string* out) const {
  RenderHeader(out, "gauge");
  const SeriesValues values = SampleSeries(mutex_, values_, callbacks_);
  // An unlabelled family is shown from the start, so that rate() sees 0.
  if (values.empty() && label_names_.empty()) *out += name_ + " 0\n";
  for (const auto& [labels, value] : values) {
    *out += name_ + LabelText(labels) + " " + FormatMetricValue(value) + "\n";
  }
}

HistogramFamily::HistogramFamily(std::string name, std::string help,
                                 std::vector<std::string> label_names,
                                 std::vector<double> upper_bounds)
    : MetricFamily(std::move(name), std::move(help), std::move(label_names)),
      upper_bounds_(std::move(upper_bounds)) {}

void HistogramFamily::Observe(const LabelValues& labels, double value) {
  if (!HasArity(labels) || std::isnan(value)) return;
  std::lock_guard lock(mutex_);
  Series& series = series_[labels];
  if (series.bucket_counts.empty()) series.bucket_counts.assign(upper_bounds_.size() + 1, 0);
  size_t bucket = 0;
  while (bucket < upper_bounds_.size() && value > upper_bounds_[bucket]) ++bucket;
  ++series.bucket_counts[bucket];
  series.sum += value;
  ++series.count;
}

size_t HistogramFamily::Count(const LabelValues& labels) const {
  std::lock_guard lock(mutex_);
  auto found = series_.find(labels);
  return found == series_.end() ? 0 : found->second.count;
}

double HistogramFamily::Sum(const LabelValues& labels) const {
  std::lock_guard lock(mutex_);
  auto found = series_.find(labels);
  return found == series_.end() ? 0 : found->second.sum;
}

void HistogramFamily::Render(std::string* out) const {
  RenderHeader(out, "histogram");
  std::lock_guard lock(mutex_);
  auto render_series = [&](const LabelValues& labels, const Series* series) {
    size_t cumulative = 0;
    for (size_t i = 0; i <= upper_bounds_.size(); ++i) {
      if (series != nullptr) cumulative += series->bucket_counts[i];
      std::string bound = i < upper_bounds_.size() ? FormatMetricValue(upper_bounds_[i]) : "+Inf";
      *out += name_ + "_bucket" + LabelText(labels, "le=\"" + bound + "\"") + " " +
              std::to_string(cumulative) + "\n";
    }
    *out += name_ + "_sum" + LabelText(labels) + " " +
            FormatMetricValue(series != nullptr ? series->sum : 0) + "\n";
    *out += name_ + "_count" + LabelText(labels) + " " +
            std::to_string(series != nullptr ? series->count : 0) + "\n";
  };
  if (series_.empty() && label_names_.empty()) render_series({}, nullptr);
  for (const auto& [labels, series] : series_) render_series(labels, &series);
}

std::vector<double> HttpLatencyBuckets() {
  return {0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10};
}

// From 50 us: a queue wait or a store write of a fast step is well under a
// millisecond.
std::vector<double> FineLatencyBuckets() {
  return {0.00005, 0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 1};
}

// Radii and MMDs of the Gaussian kernel lie in [0, sqrt(2)].
std::vector<double> AdaptationBuckets() { return {0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1, 1.5}; }

std::vector<double> SolveDurationBuckets() {
  return {0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30, 60};
}

template <typename Family, typename... Args>
Family& MetricsRegistry::AddFamily(std::string name, Args&&... args) {
  std::lock_guard lock(mutex_);
  for (const auto& family : families_) {
    if (family->name() != name) continue;
    if (auto* same_kind = dynamic_cast<Family*>(family.get())) return *same_kind;
    std::fprintf(stderr, "metric %s registered twice with different kinds\n", name.c_str());
    std::abort();
  }
  auto family = std::make_unique<Family>(std::move(name), std::forward<Args>(args)...);
  Family& reference = *family;
  families_.push_back(std::move(family));
  return reference;
}

CounterFamily& MetricsRegistry::AddCounter(std::string name, std::string help,
                                           std::vector<std::string> label_names) {
  return AddFamily<CounterFamily>(std::move(name), std::move(help), std::move(label_names));
}

GaugeFamily& MetricsRegistry::AddGauge(std::string name, std::string help,
                                       std::vector<std::string> label_names) {
  return AddFamily<GaugeFamily>(std::move(name), std::move(help), std::move(label_names));
}

HistogramFamily& MetricsRegistry::AddHistogram(std::string name, std::string help,
                                               std::vector<std::string> label_names,
                                               std::vector<double> upper_bounds) {
  return AddFamily<HistogramFamily>(std::move(name), std::move(help), std::move(label_names),
                                    std::move(upper_bounds));
}

std::string MetricsRegistry::RenderPrometheusText() const {
  std::lock_guard lock(mutex_);
  std::string out;
  for (const auto& family : families_) family->Render(&out);
  return out;
}

DrcdMetrics::DrcdMetrics(MetricsRegistry& registry)
    : http_requests_total(registry.AddCounter("drcd_http_requests_total",
                                              "HTTP requests by route template, method and status code.",
                                              {"route", "method", "code"})),
      http_request_duration_seconds(registry.AddHistogram(
          "drcd_http_request_duration_seconds", "HTTP request latency by route template, in seconds.",
          {"route"}, HttpLatencyBuckets())),
      solve_duration_seconds(registry.AddHistogram("drcd_solve_duration_seconds",
                                                   "Solve time on a worker by operation, in seconds.",
                                                   {"operation"}, SolveDurationBuckets())),
      queue_wait_seconds(registry.AddHistogram("drcd_queue_wait_seconds",
                                               "Time a job waited for a worker, by operation, in seconds.",
                                               {"operation"}, FineLatencyBuckets())),
      store_write_seconds(registry.AddHistogram(
          "drcd_store_write_seconds", "Durable write of a controller's new state, by operation, in seconds.",
          {"operation"}, FineLatencyBuckets())),
      controller_operation_duration_seconds(registry.AddHistogram(
          "drcd_controller_operation_duration_seconds",
          "A whole controller operation in drcd (store read, worker job, store write), in seconds.", {"operation"},
          SolveDurationBuckets())),
      worker_jobs_total(registry.AddCounter("drcd_worker_jobs_total", "Jobs a worker ran, by worker and priority.",
                                            {"worker", "priority"})),
      experiment_runs_total(registry.AddCounter("drcd_experiment_runs_total",
                                                "Experiment runs computed, by the chunks in flight with them.",
                                                {"in_flight"})),
      queue_depth(registry.AddGauge("drcd_queue_depth", "Requests waiting for a worker, by priority.",
                                    {"priority"})),
      workers_alive(registry.AddGauge("drcd_workers_alive", "Solver worker processes alive.")),
      worker_restarts_total(registry.AddCounter("drcd_worker_restarts_total",
                                                "Solver worker processes restarted after dying.")),
      store_state_writes_total(registry.AddCounter("drcd_store_state_writes_total",
                                                   "Controller state writes committed to the store.")),
      store_state_commits_total(registry.AddCounter(
          "drcd_store_state_commits_total",
          "Store commits that carried the state writes (fewer than writes: group commit).")),
      controllers(registry.AddGauge("drcd_controllers", "Controllers in the store.")),
      adaptive_steps_total(registry.AddCounter("drcd_adaptive_steps_total",
                                               "Adaptive controllers' steps by the source of their error scenarios.",
                                               {"scenario_source"})),
      adaptive_radius(registry.AddHistogram(
          "drcd_adaptive_radius", "The radius an adaptive step used (mean over its constraints that have one).", {},
          AdaptationBuckets())),
      adaptive_shift(registry.AddHistogram("drcd_adaptive_shift",
                                           "The shift estimate MMD_hat(model noise, residual window) of an adaptive step.",
                                           {}, AdaptationBuckets())),
      event_streams(registry.AddGauge("drcd_event_streams", "Controller event streams (server-sent events) open.")) {}

}  // namespace drc::http
