// Tests of the Prometheus registry: the text is parsed back line by line and
// the counts and cumulative bucket sums are compared with hand-computed ones.
#include "server/http/metrics.h"

#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace drc::http {
namespace {

using ::testing::HasSubstr;

// Sample lines keyed by "name{labels}", plus the HELP and TYPE lines.
struct ParsedText {
  std::map<std::string, std::string> samples;
  std::map<std::string, std::string> types;
  std::map<std::string, std::string> helps;
  std::vector<std::string> order;  // metric names of TYPE lines, in order
};

ParsedText Parse(const std::string& text) {
  ParsedText parsed;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    EXPECT_FALSE(line.empty()) << "empty line in exposition";
    if (line.rfind("# HELP ", 0) == 0) {
      std::string rest = line.substr(7);
      size_t space = rest.find(' ');
      parsed.helps[rest.substr(0, space)] = rest.substr(space + 1);
    } else if (line.rfind("# TYPE ", 0) == 0) {
      std::string rest = line.substr(7);
      size_t space = rest.find(' ');
      parsed.types[rest.substr(0, space)] = rest.substr(space + 1);
      parsed.order.push_back(rest.substr(0, space));
    } else {
      size_t space = line.rfind(' ');
      EXPECT_NE(space, std::string::npos) << line;
      EXPECT_TRUE(parsed.samples.emplace(line.substr(0, space), line.substr(space + 1)).second)
          << "repeated series " << line;
    }
  }
  return parsed;
}

TEST(MetricsFormatTest, Values) {
  EXPECT_EQ(FormatMetricValue(0), "0");
  EXPECT_EQ(FormatMetricValue(42), "42");
  EXPECT_EQ(FormatMetricValue(-3), "-3");
  EXPECT_EQ(FormatMetricValue(0.005), "0.005");
  EXPECT_EQ(FormatMetricValue(2.5), "2.5");
  EXPECT_EQ(FormatMetricValue(1.0 / 0.0), "+Inf");
  EXPECT_EQ(FormatMetricValue(-1.0 / 0.0), "-Inf");
  EXPECT_EQ(FormatMetricValue(std::nan("")), "NaN");
}

TEST(MetricsFormatTest, LabelEscaping) {
  EXPECT_EQ(EscapeLabelValue(R"(a"b\c)"), R"(a\"b\\c)");
  EXPECT_EQ(EscapeLabelValue("line\nbreak"), "line\\nbreak");
}

TEST(MetricsRegistryTest, CountersWithLabels) {
  MetricsRegistry registry;
  CounterFamily& requests = registry.AddCounter("test_requests_total", "Requests.", {"route", "code"});
  requests.Increment({"/v1/tighten", "200"});
  requests.Increment({"/v1/tighten", "200"}, 2);
  requests.Increment({"/v1/tighten", "422"});
  requests.Increment({"/v1/tighten", "200"}, -5);  // ignored: counters only go up
  requests.Increment({"only-one-label"});         // ignored: wrong arity
  requests.Increment({"a\"b\\c\nd", "500"});
  EXPECT_EQ(requests.Value({"/v1/tighten", "200"}), 3);

  ParsedText parsed = Parse(registry.RenderPrometheusText());
  EXPECT_EQ(parsed.types["test_requests_total"], "counter");
  EXPECT_EQ(parsed.helps["test_requests_total"], "Requests.");
  EXPECT_EQ(parsed.samples[R"(test_requests_total{route="/v1/tighten",code="200"})"], "3");
  EXPECT_EQ(parsed.samples[R"(test_requests_total{route="/v1/tighten",code="422"})"], "1");
  EXPECT_EQ(parsed.samples[R"(test_requests_total{route="a\"b\\c\nd",code="500"})"], "1");
  EXPECT_EQ(parsed.samples.size(), 3u);
}

TEST(MetricsRegistryTest, UnlabelledFamiliesStartAtZero) {
  MetricsRegistry registry;
  registry.AddCounter("test_restarts_total", "Restarts.");
  registry.AddGauge("test_alive", "Alive.");
  registry.AddHistogram("test_seconds", "Durations.", {}, {0.1, 1});
  registry.AddCounter("test_labelled_total", "Labelled.", {"x"});
  ParsedText parsed = Parse(registry.RenderPrometheusText());
  EXPECT_EQ(parsed.samples["test_restarts_total"], "0");
  EXPECT_EQ(parsed.samples["test_alive"], "0");
  EXPECT_EQ(parsed.samples[R"(test_seconds_bucket{le="+Inf"})"], "0");
  EXPECT_EQ(parsed.samples["test_seconds_count"], "0");
  EXPECT_EQ(parsed.types["test_labelled_total"], "counter");
  EXPECT_EQ(parsed.samples.count("test_labelled_total"), 0u);
  EXPECT_EQ(parsed.order, (std::vector<std::string>{"test_restarts_total", "test_alive",
                                                    "test_seconds", "test_labelled_total"}));
}

TEST(MetricsRegistryTest, GaugesSetAddAndCallback) {
  MetricsRegistry registry;
  GaugeFamily& depth = registry.AddGauge("test_queue_depth", "Depth.", {"priority"});
  depth.Set({"interactive"}, 5);
  depth.Add({"interactive"}, -2);
  depth.Add({"batch"}, 7);
  GaugeFamily& alive = registry.AddGauge("test_workers_alive", "Alive.");
  int sampled = 0;
  alive.SetCallback({}, [&sampled] { return static_cast<double>(++sampled); });

  ParsedText first = Parse(registry.RenderPrometheusText());
  EXPECT_EQ(first.types["test_queue_depth"], "gauge");
  EXPECT_EQ(first.samples[R"(test_queue_depth{priority="interactive"})"], "3");
  EXPECT_EQ(first.samples[R"(test_queue_depth{priority="batch"})"], "7");
  EXPECT_EQ(first.samples["test_workers_alive"], "1");
  ParsedText second = Parse(registry.RenderPrometheusText());
  EXPECT_EQ(second.samples["test_workers_alive"], "2");  // sampled at every render
  alive.Set(0.5);
  EXPECT_EQ(Parse(registry.RenderPrometheusText()).samples["test_workers_alive"], "0.5");
}

TEST(MetricsRegistryTest, CountersSampledFromACallback) {
  MetricsRegistry registry;
  CounterFamily& commits = registry.AddCounter("test_commits_total", "Commits.");
  commits.Increment({}, 4);
  double kept_elsewhere = 10;
  commits.SetCallback({}, [&kept_elsewhere] { return kept_elsewhere; });
  ParsedText first = Parse(registry.RenderPrometheusText());
  EXPECT_EQ(first.types["test_commits_total"], "counter");
  EXPECT_EQ(first.samples["test_commits_total"], "10");  // the callback replaced the increments
  kept_elsewhere = 25;
  EXPECT_EQ(Parse(registry.RenderPrometheusText()).samples["test_commits_total"], "25");
  EXPECT_EQ(commits.Value(), 25);
}

TEST(MetricsRegistryTest, HistogramBucketsAreCumulative) {
  MetricsRegistry registry;
  HistogramFamily& latency =
      registry.AddHistogram("test_duration_seconds", "Latency.", {"route"}, {0.01, 0.1, 1});
  // Observations: 0.005 and 0.01 (<= 0.01), 0.05 (<= 0.1), 0.5 (<= 1), 3 (+Inf).
  for (double seconds : {0.005, 0.01, 0.05, 0.5, 3.0}) latency.Observe({"/v1/solve"}, seconds);
  latency.Observe({"/healthz"}, 0.0001);
  EXPECT_EQ(latency.Count({"/v1/solve"}), 5u);

  ParsedText parsed = Parse(registry.RenderPrometheusText());
  EXPECT_EQ(parsed.types["test_duration_seconds"], "histogram");
  const std::string solve = R"(route="/v1/solve")";
  EXPECT_EQ(parsed.samples["test_duration_seconds_bucket{" + solve + R"(,le="0.01"})"], "2");
  EXPECT_EQ(parsed.samples["test_duration_seconds_bucket{" + solve + R"(,le="0.1"})"], "3");
  EXPECT_EQ(parsed.samples["test_duration_seconds_bucket{" + solve + R"(,le="1"})"], "4");
  EXPECT_EQ(parsed.samples["test_duration_seconds_bucket{" + solve + R"(,le="+Inf"})"], "5");
  EXPECT_EQ(parsed.samples["test_duration_seconds_count{" + solve + "}"], "5");
  EXPECT_DOUBLE_EQ(std::stod(parsed.samples["test_duration_seconds_sum{" + solve + "}"]),
                   0.005 + 0.01 + 0.05 + 0.5 + 3.0);
  const std::string health = R"(route="/healthz")";
  EXPECT_EQ(parsed.samples["test_duration_seconds_bucket{" + health + R"(,le="0.01"})"], "1");
  EXPECT_EQ(parsed.samples["test_duration_seconds_bucket{" + health + R"(,le="+Inf"})"], "1");
}

TEST(MetricsRegistryTest, HelpIsEscaped) {
  MetricsRegistry registry;
  registry.AddGauge("test_help", "back\\slash and\nnewline");
  std::string text = registry.RenderPrometheusText();
  EXPECT_THAT(text, HasSubstr("# HELP test_help back\\\\slash and\\nnewline\n"));
}

TEST(MetricsRegistryTest, SameNameSameKindIsShared) {
  MetricsRegistry registry;
  CounterFamily& first = registry.AddCounter("test_total", "A.");
  CounterFamily& second = registry.AddCounter("test_total", "A.");
  EXPECT_EQ(&first, &second);
}

TEST(MetricsRegistryTest, ConcurrentIncrementsAreAllCounted) {
  MetricsRegistry registry;
  CounterFamily& counter = registry.AddCounter("test_concurrent_total", "C.", {"thread"});
  HistogramFamily& histogram = registry.AddHistogram("test_concurrent_seconds", "H.", {}, {1});
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&] {
      for (int i = 0; i < 1000; ++i) {
        counter.Increment({"all"});
        histogram.Observe({}, 0.5);
        if (i % 100 == 0) (void)registry.RenderPrometheusText();
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(counter.Value({"all"}), 4000);
  EXPECT_EQ(histogram.Count(), 4000u);
}

TEST(DrcdMetricsTest, DeclaresTheIssueFamilies) {
  MetricsRegistry registry;
  DrcdMetrics metrics(registry);
  metrics.http_requests_total.Increment({"/v1/controllers/{id}/step", "POST", "200"});
  metrics.http_request_duration_seconds.Observe({"/v1/controllers/{id}/step"}, 0.02);
  metrics.solve_duration_seconds.Observe({"step"}, 0.015);
  metrics.queue_wait_seconds.Observe({"step"}, 0.0002);
  metrics.store_write_seconds.Observe({"step"}, 0.0007);
  metrics.controller_operation_duration_seconds.Observe({"step"}, 0.02);
  metrics.queue_depth.Set({"interactive"}, 1);
  metrics.workers_alive.Set(2);
  metrics.worker_restarts_total.Increment();
  metrics.controllers.SetCallback({}, [] { return 3.0; });
  metrics.store_state_writes_total.SetCallback({}, [] { return 12.0; });
  metrics.store_state_commits_total.SetCallback({}, [] { return 5.0; });
  ParsedText parsed = Parse(registry.RenderPrometheusText());
  EXPECT_EQ(parsed.types["drcd_store_state_writes_total"], "counter");
  EXPECT_EQ(parsed.types["drcd_store_state_commits_total"], "counter");
  EXPECT_EQ(parsed.types["drcd_http_requests_total"], "counter");
  EXPECT_EQ(parsed.types["drcd_http_request_duration_seconds"], "histogram");
  EXPECT_EQ(parsed.types["drcd_solve_duration_seconds"], "histogram");
  EXPECT_EQ(parsed.types["drcd_queue_wait_seconds"], "histogram");
  EXPECT_EQ(parsed.types["drcd_store_write_seconds"], "histogram");
  EXPECT_EQ(parsed.types["drcd_controller_operation_duration_seconds"], "histogram");
  EXPECT_EQ(parsed.types["drcd_queue_depth"], "gauge");
  EXPECT_EQ(parsed.types["drcd_workers_alive"], "gauge");
  EXPECT_EQ(parsed.types["drcd_worker_restarts_total"], "counter");
  EXPECT_EQ(parsed.types["drcd_controllers"], "gauge");
  EXPECT_EQ(parsed.samples[R"(drcd_http_requests_total{route="/v1/controllers/{id}/step",method="POST",code="200"})"],
            "1");
  EXPECT_EQ(parsed.samples["drcd_workers_alive"], "2");
  EXPECT_EQ(parsed.samples["drcd_worker_restarts_total"], "1");
  EXPECT_EQ(parsed.samples["drcd_controllers"], "3");
  EXPECT_EQ(parsed.samples[R"(drcd_solve_duration_seconds_bucket{operation="step",le="0.025"})"], "1");
  // The fine buckets resolve a sub-millisecond wait and write.
  EXPECT_EQ(parsed.samples[R"(drcd_queue_wait_seconds_bucket{operation="step",le="1e-04"})"], "0");
  EXPECT_EQ(parsed.samples[R"(drcd_queue_wait_seconds_bucket{operation="step",le="0.00025"})"], "1");
  EXPECT_EQ(parsed.samples[R"(drcd_store_write_seconds_bucket{operation="step",le="5e-04"})"], "0");
  EXPECT_EQ(parsed.samples[R"(drcd_store_write_seconds_bucket{operation="step",le="0.001"})"], "1");
  // A second DrcdMetrics (e.g. the pool's) shares the families.
  DrcdMetrics again(registry);
  EXPECT_EQ(&again.workers_alive, &metrics.workers_alive);
}

}  // namespace
}  // namespace drc::http
