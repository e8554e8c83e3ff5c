#include "clients/drc/experiment_command.h"

#include <cmath>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "clients/drc/drc_command.h"
#include "clients/drc/figures_command.h"
#include "solvers/mpc/paper_experiment.h"

namespace drc::cli {
namespace {

constexpr const char* kUsage =
    "usage: drc experiment table1 [--json] [--seed S] [--lambda L]... [--method M]... [--runs R]\n"
    "                             [--steps T] [--gradient-epsilon E] [--kernel-epsilon E] [--noise V]\n"
    "                             [--mismatch diagonal|every-entry]\n"
    "       drc experiment figures --out DIR [--runs R] [--seed S] [--steps T]\n";

struct TableOptions {
  bool json = false;
  std::vector<double> lambdas;
  std::vector<RobustMethodKind> methods;
  PaperExperiment base;
  double gradient_epsilon = 0.1;
  double kernel_epsilon = 0.1;
};

bool ParseNumber(const std::string& text, double* value) {
  std::istringstream stream(text);
  stream >> *value;
  return stream && stream.peek() == EOF && std::isfinite(*value);
}

// Returns an error message, empty on success.
std::string ParseTableOptions(const std::vector<std::string>& arguments, TableOptions* options) {
  for (size_t i = 1; i < arguments.size(); ++i) {
    const std::string& flag = arguments[i];
    if (flag == "--json") {
      options->json = true;
      continue;
    }
    if (i + 1 >= arguments.size()) return flag + " needs a value";
    if (flag == "--mismatch") {
      const std::string& pattern = arguments[++i];
      if (pattern != "diagonal" && pattern != "every-entry") {
        return "--mismatch must be diagonal or every-entry, got '" + pattern + "'";
      }
      options->base.lambda_on_every_entry = pattern == "every-entry";
      continue;
    }
    if (flag == "--method") {
      StatusOr<RobustMethodKind> method = ParseRobustMethodName(arguments[++i]);
      if (!method.ok() || *method == RobustMethodKind::kRkhsNorm) {
        return "--method must be scenario, gradient or kernel, got '" + arguments[i] + "'";
      }
      options->methods.push_back(*method);
      continue;
    }
    double value = 0;
    if (!ParseNumber(arguments[++i], &value)) return flag + " needs a number, got '" + arguments[i] + "'";
    if (flag == "--lambda") {
      options->lambdas.push_back(value);
    } else if (flag == "--seed") {
      if (value < 0 || value != std::floor(value)) return "--seed needs a non-negative integer";
      options->base.seed = static_cast<std::uint64_t>(value);
    } else if (flag == "--runs" || flag == "--steps") {
      if (value < 1 || value > 100000 || value != std::floor(value)) return flag + " needs an integer from 1 to 100000";
      (flag == "--runs" ? options->base.runs : options->base.steps) = static_cast<int>(value);
    } else if (flag == "--gradient-epsilon" || flag == "--kernel-epsilon") {
      if (value < 0) return flag + " must not be negative";
      (flag == "--gradient-epsilon" ? options->gradient_epsilon : options->kernel_epsilon) = value;
    } else if (flag == "--noise") {
      if (!(value > 0)) return "--noise must be positive";
      options->base.noise_variance = value;
    } else {
      return "unknown option " + flag;
    }
  }
  if (options->lambdas.empty()) options->lambdas = {0.075, 0.1};
  if (options->methods.empty()) {
    options->methods = {RobustMethodKind::kScenario, RobustMethodKind::kGradient, RobustMethodKind::kKernel};
  }
  return "";
}

}  // namespace

int RunExperimentCommand(const std::vector<std::string>& arguments, std::ostream& output, std::ostream& error) {
  if (!arguments.empty() && arguments[0] == "figures") {
    return RunFiguresCommand({arguments.begin() + 1, arguments.end()}, output, error);
  }
  if (arguments.empty() || arguments[0] != "table1") {
    error << "drc: unknown experiment" << (arguments.empty() ? "" : " '" + arguments[0] + "'") << "\n" << kUsage;
    return kExitBadInput;
  }
  TableOptions options;
  const std::string problem = ParseTableOptions(arguments, &options);
  if (!problem.empty()) {
    error << "drc: " << problem << "\n" << kUsage;
    return kExitBadInput;
  }
  nlohmann::json rows = nlohmann::json::array();
  std::ostringstream table;
  table << "Table 1: closed-loop satisfaction of C_exp over (run, step) pairs, x0 = (10, 0), "
        << options.base.runs << " runs x " << options.base.steps << " steps, noise " << options.base.noise_variance
        << " I, " << options.base.scenario_count << " scenarios, seed " << options.base.seed << ", plant A + lambda "
        << (options.base.lambda_on_every_entry ? "(all entries)" : "I") << "\n"
        << "method     lambda  epsilon  satisfaction (s.e.)  paper   mean cost (s.e.)   failed  step p50/p99 ms\n";
  for (double lambda : options.lambdas) {
    for (RobustMethodKind method : options.methods) {
      PaperExperiment experiment = options.base;
      experiment.method = method;
      experiment.lambda = lambda;
      experiment.epsilon = method == RobustMethodKind::kGradient ? options.gradient_epsilon
                           : method == RobustMethodKind::kKernel ? options.kernel_epsilon
                                                                  : 0;
      StatusOr<ClosedLoopSpec> spec = BuildPaperClosedLoop(experiment);
      if (!spec.ok()) {
        error << "drc: " << spec.status().ToString() << "\n";
        return kExitBadInput;
      }
      auto progress = [&](int done, int total) {
        if (done == total || done % 50 == 0) {
          error << "table1: " << RobustMethodName(method) << " lambda " << lambda << ": " << done << "/" << total
                << " runs\n";
        }
      };
      StatusOr<ClosedLoopResult> result = EvaluateClosedLoop(*spec, progress);
      if (!result.ok()) {
        error << "drc: " << result.status().ToString() << "\n";
        return kExitFailure;
      }
      const double paper = PaperTableOneRate(method, lambda);
      char line[256];
      std::snprintf(line, sizeof line, "%-9s  %6.3f  %7.3f  %.4f (%.4f)      %-6s  %8.2f (%6.2f)  %6d  %6.2f/%.2f\n",
                    RobustMethodName(method), lambda, experiment.epsilon, result->satisfaction,
                    result->standard_error, paper < 0 ? "-" : std::to_string(paper).substr(0, 5).c_str(),
                    result->mean_cost, result->cost_standard_error, result->failed_steps, result->solve_time_p50_ms,
                    result->solve_time_p99_ms);
      table << line;
      nlohmann::json row = {{"method", RobustMethodName(method)},
                            {"lambda", lambda},
                            {"epsilon", experiment.epsilon},
                            {"satisfaction", result->satisfaction},
                            {"standard_error", result->standard_error},
                            {"mean_cost", result->mean_cost},
                            {"cost_standard_error", result->cost_standard_error},
                            {"failed_steps", result->failed_steps},
                            {"solve_time_p50_ms", result->solve_time_p50_ms},
                            {"solve_time_p99_ms", result->solve_time_p99_ms},
                            {"runs", result->runs},
                            {"steps", result->steps}};
      if (paper >= 0) row["paper"] = paper;
      rows.push_back(std::move(row));
    }
  }
  if (options.json) {
    output << nlohmann::json{{"rows", rows}}.dump(2) << "\n";
  } else {
    output << table.str();
  }
  return kExitOk;
}

}  // namespace drc::cli
