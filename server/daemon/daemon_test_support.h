#pragma once

// What the daemon's tests share: a temporary data dir and real solver
// workers (drcd --worker, DRC_DRCD) behind a JobRunner, and the P-exp
// controller body they run. Header-only, for tests.

#include <stdlib.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "server/daemon/job_runner.h"
#include "server/http/metrics.h"
#include "server/pool/worker_pool.h"

namespace drc::daemon::testing {

/// The paper's double integrator with C_exp by the scenario method, input
/// bounds +-10 and noise 0.1 I, from x0 = (10, 0), seed 1.
inline nlohmann::json ControllerBody(int horizon, int scenario_count) {
  nlohmann::json body = nlohmann::json::parse(R"({
    "system": {"A": [[1, 1], [0, 1]], "B": [[0.5], [1]]},
    "cost": {"Q": [[1, 0], [0, 1]], "R": [[1]]},
    "constraints": [{"constraint": {"type": "expression", "expr": "-5 + exp(0.1*(x1 + xi1)) - x2 - xi2"},
                     "method": {"name": "scenario"}}],
    "input_bounds": {"lower": [-10], "upper": [10]},
    "noise": {"covariance": [[0.1, 0], [0, 0.1]]},
    "initial_state": [10, 0],
    "seed": 1})");
  body["horizon"] = horizon;
  body["scenarios"] = {{"count", scenario_count}};
  return body;
}

/// A deadline far enough for any test job.
inline std::chrono::steady_clock::time_point Soon() {
  return std::chrono::steady_clock::now() + std::chrono::seconds(60);
}

/// A fresh data dir (removed with the object) and `workers` solver workers
/// with their JobRunner and metrics. Start fails the test on error.
class WorkersAndDataDir {
 public:
  WorkersAndDataDir() = default;
  WorkersAndDataDir(const WorkersAndDataDir&) = delete;
  WorkersAndDataDir& operator=(const WorkersAndDataDir&) = delete;
  ~WorkersAndDataDir() {
    runner_.reset();
    if (pool_) pool_->Shutdown(std::chrono::seconds(5));
    std::error_code ignored;
    if (!data_dir_.empty()) std::filesystem::remove_all(data_dir_, ignored);
  }

  /// Makes the data dir (under the test temp dir, named after `name`) and
  /// starts the workers.
  void Start(const std::string& name, int workers) {
    std::string pattern = ::testing::TempDir() + name + "_XXXXXX";
    ASSERT_NE(mkdtemp(pattern.data()), nullptr);
    data_dir_ = pattern;
    pool::WorkerPoolOptions options;
    options.workers = workers;
    options.worker_argv = {DRC_DRCD, "--worker"};
    StatusOr<std::unique_ptr<pool::WorkerPool>> started = pool::WorkerPool::Start(options);
    ASSERT_TRUE(started.ok()) << started.status().ToString();
    pool_ = std::move(*started);
    runner_ = std::make_unique<JobRunner>(*pool_, metrics_);
  }

  const std::string& data_dir() const { return data_dir_; }
  JobRunner& runner() { return *runner_; }
  http::DrcdMetrics& metrics() { return metrics_; }

 private:
  std::string data_dir_;
  http::MetricsRegistry metrics_registry_;
  http::DrcdMetrics metrics_{metrics_registry_};
  std::unique_ptr<pool::WorkerPool> pool_;
  std::unique_ptr<JobRunner> runner_;
};

}  // namespace drc::daemon::testing
