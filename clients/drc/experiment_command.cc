#include "clients/drc/experiment_command.h"

#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>
#include <utility>

#include <nlohmann/json.hpp>

#include "clients/drc/drc_command.h"
#include "clients/drc/figures_command.h"
#include "clients/drc/progress_meter.h"
#include "common/command_line.h"
#include "solvers/backend/nlp_backend.h"
#include "solvers/kernel/gaussian_kernel.h"
#include "solvers/mpc/paper_experiment.h"

namespace drc::cli {
namespace {

// What both tables take from the command line; which flags a table accepts
// is decided by the table (`gradient_epsilons` etc. stay empty otherwise).
struct TableOptions {
  bool json = false;
  std::vector<double> lambdas;
  std::vector<RobustMethodKind> methods;
  PaperExperiment base;
  std::vector<double> gradient_epsilons;
  std::vector<double> kernel_epsilons;
  std::vector<int> counts;
  double alpha = 0.15;
  std::vector<AdaptationMode> adaptations;  ///< one row per mode; default off
};

enum class Table { kTableOne, kSmallSamples };

bool ParseNumber(const std::string& text, double* value) {
  std::istringstream stream(text);
  stream >> *value;
  return stream && stream.peek() == EOF && std::isfinite(*value);
}

bool IsInteger(double value, double low, double high) {
  return value >= low && value <= high && value == std::floor(value);
}

// The words of `drc experiment table1|small-samples ...` as the command
// line gave them (CLI11 binds them as text; ConvertTableFlags checks them).
struct TableFlags {
  bool json = false;
  std::vector<std::string> lambdas, methods, gradient_epsilons, kernel_epsilons, counts;
  std::string seed, runs, steps, noise, mismatch, alpha, solver;
  std::vector<std::string> adaptations;
  std::string adaptation_window, radius_concentration, radius_floor, radius_ceiling, refresh_min_window;
};

// `drc experiment`'s command line (CLI11, see common/command_line.h): one
// subcommand per table, each with only the flags that table takes; figures
// is listed for --help, and RunFiguresCommand parses its words.
struct ExperimentCommandLine {
  std::unique_ptr<CLI::App> app;
  CLI::App* table_one = nullptr;
  CLI::App* small_samples = nullptr;
  TableFlags flags;
};

std::unique_ptr<ExperimentCommandLine> MakeExperimentCommandLine() {
  auto line = std::make_unique<ExperimentCommandLine>();
  line->app = MakeCommandLine("drc experiment", "");
  line->app->require_subcommand(0, 1);
  TableFlags& flags = line->flags;
  auto common_flags = [&flags](CLI::App* table) {
    table->add_flag("--json", flags.json, "print the rows as JSON instead of the table");
    table->add_option("--seed", flags.seed, "the seed of every run's noise; default 1")->type_name("S");
    table->add_option("--lambda", flags.lambdas, "model mismatch A + lambda, repeatable")->type_name("L");
    table->add_option("--runs", flags.runs, "closed-loop runs per row, 1..100000")->type_name("R");
    table->add_option("--steps", flags.steps, "steps per run, 1..100000")->type_name("T");
    table->add_option("--noise", flags.noise, "noise variance V (V I), > 0")->type_name("V");
    table->add_option("--solver", flags.solver, "the NLP backend of every step; default auto (SQP, then Ipopt)")
        ->type_name("auto|sqp|ipopt");
    table->add_option("--adaptation", flags.adaptations,
                      "online adaptation of every controller, repeatable (one row each); default off")
        ->type_name("off|auto|radius|refresh|radius_and_refresh");
    table->add_option("--adaptation-window", flags.adaptation_window, "residuals the adaptation keeps; default 50")
        ->type_name("W");
    table->add_option("--radius-concentration", flags.radius_concentration,
                      "the online radius's concentration term; default bootstrap")
        ->type_name("lemma1|bootstrap");
    table->add_option("--radius-floor", flags.radius_floor, "the online radius's floor; default 0.001")->type_name("F");
    table->add_option("--radius-ceiling", flags.radius_ceiling, "the online radius's ceiling; default 1")
        ->type_name("C");
    table->add_option("--refresh-min-window", flags.refresh_min_window,
                      "residuals below which the refresh pads with model draws; default 10")
        ->type_name("M");
  };
  line->table_one = line->app->add_subcommand(
      "table1", "the paper's closed-loop Table 1 beside the paper's numbers (default lambda 0.075 and 0.1)");
  common_flags(line->table_one);
  line->table_one->add_option("--method", flags.methods, "scenario, gradient or kernel, repeatable; default all")
      ->type_name("M");
  line->table_one->add_option("--gradient-epsilon", flags.gradient_epsilons, "gradient radius, repeatable; default 0.1")
      ->type_name("E");
  line->table_one->add_option("--kernel-epsilon", flags.kernel_epsilons, "Kernel DRC radius, repeatable; default 0.1")
      ->type_name("E");
  line->table_one->add_option("--mismatch", flags.mismatch, "lambda on the diagonal (default) or on every entry of A")
      ->type_name("diagonal|every-entry");
  line->small_samples = line->app->add_subcommand(
      "small-samples",
      "the scenario method against Kernel DRC with the Lemma 1 radius for small scenario counts (noise 0.2 I)");
  common_flags(line->small_samples);
  line->small_samples->add_option("--method", flags.methods, "scenario or kernel, repeatable; default both")
      ->type_name("M");
  line->small_samples->add_option("--count", flags.counts, "scenario count N, repeatable; default 5 10 20 34")
      ->type_name("N");
  line->small_samples->add_option("--alpha", flags.alpha, "the Lemma 1 confidence, in (0, 1); default 0.15")
      ->type_name("A");
  line->app->add_subcommand("figures", "the paper's Figure 2 and the appendix grids as CSV and PNG (gnuplot)");
  return line;
}

Status NumberFlag(const std::string& flag, const std::string& text, double* value) {
  if (!ParseNumber(text, value)) return Status::Invalid(flag, flag + " needs a number, got '" + text + "'");
  return Status();
}

// Checks and converts the table's flags into `options`, then fills the
// table's defaults for what was not given.
Status ConvertTableFlags(Table table, const TableFlags& flags, TableOptions* options) {
  options->json = flags.json;
  if (!flags.mismatch.empty()) {
    if (flags.mismatch != "diagonal" && flags.mismatch != "every-entry") {
      return Status::Invalid("--mismatch", "--mismatch must be diagonal or every-entry, got '" + flags.mismatch + "'");
    }
    options->base.lambda_on_every_entry = flags.mismatch == "every-entry";
  }
  if (!flags.solver.empty()) {
    StatusOr<SolverChoice> solver = ParseSolverChoice(flags.solver);
    if (!solver.ok()) {
      return Status::Invalid("--solver", "--solver must be auto, sqp or ipopt, got '" + flags.solver + "'");
    }
    options->base.solver = *solver;
  }
  for (const std::string& name : flags.methods) {
    StatusOr<RobustMethodKind> method = ParseRobustMethodName(name);
    const bool allowed = method.ok() && *method != RobustMethodKind::kRkhsNorm &&
                         (table == Table::kTableOne || *method != RobustMethodKind::kGradient);
    if (!allowed) {
      return Status::Invalid("--method", std::string("--method must be scenario") +
                                             (table == Table::kTableOne ? ", gradient" : "") + " or kernel, got '" +
                                             name + "'");
    }
    options->methods.push_back(*method);
  }
  double value = 0;
  for (const std::string& text : flags.lambdas) {
    DRC_RETURN_IF_ERROR(NumberFlag("--lambda", text, &value));
    options->lambdas.push_back(value);
  }
  if (!flags.seed.empty()) {
    DRC_RETURN_IF_ERROR(NumberFlag("--seed", flags.seed, &value));
    if (value < 0 || value != std::floor(value)) return Status::Invalid("--seed", "--seed needs a non-negative integer");
    options->base.seed = static_cast<std::uint64_t>(value);
  }
  for (const auto& [flag, text, target] : {std::tuple{"--runs", &flags.runs, &options->base.runs},
                                            std::tuple{"--steps", &flags.steps, &options->base.steps}}) {
    if (text->empty()) continue;
    DRC_RETURN_IF_ERROR(NumberFlag(flag, *text, &value));
    if (!IsInteger(value, 1, 100000)) return Status::Invalid(flag, std::string(flag) + " needs an integer from 1 to 100000");
    *target = static_cast<int>(value);
  }
  for (const auto& [flag, texts, target] :
       {std::tuple{"--gradient-epsilon", &flags.gradient_epsilons, &options->gradient_epsilons},
        std::tuple{"--kernel-epsilon", &flags.kernel_epsilons, &options->kernel_epsilons}}) {
    for (const std::string& text : *texts) {
      DRC_RETURN_IF_ERROR(NumberFlag(flag, text, &value));
      if (value < 0) return Status::Invalid(flag, std::string(flag) + " must not be negative");
      target->push_back(value);
    }
  }
  if (!flags.noise.empty()) {
    DRC_RETURN_IF_ERROR(NumberFlag("--noise", flags.noise, &value));
    if (!(value > 0)) return Status::Invalid("--noise", "--noise must be positive");
    options->base.noise_variance = value;
  }
  for (const std::string& text : flags.counts) {
    DRC_RETURN_IF_ERROR(NumberFlag("--count", text, &value));
    if (!IsInteger(value, 1, 10000)) return Status::Invalid("--count", "--count needs an integer from 1 to 10000");
    options->counts.push_back(static_cast<int>(value));
  }
  if (!flags.alpha.empty()) {
    DRC_RETURN_IF_ERROR(NumberFlag("--alpha", flags.alpha, &value));
    if (!(value > 0 && value < 1)) return Status::Invalid("--alpha", "--alpha must be in (0, 1)");
    options->alpha = value;
  }
  for (const std::string& name : flags.adaptations) {
    StatusOr<AdaptationMode> mode = ParseAdaptationMode(name);
    if (!mode.ok()) return Status::Invalid("--adaptation", "--adaptation " + mode.status().message());
    options->adaptations.push_back(*mode);
  }
  if (options->adaptations.empty()) options->adaptations = {AdaptationMode::kOff};
  AdaptationOptions& adaptation = options->base.adaptation;
  if (!flags.radius_concentration.empty()) {
    StatusOr<RadiusConcentration> concentration = ParseRadiusConcentration(flags.radius_concentration);
    if (!concentration.ok()) {
      return Status::Invalid("--radius-concentration", "--radius-concentration " + concentration.status().message());
    }
    adaptation.radius.concentration = *concentration;
  }
  for (const auto& [flag, text, target] :
       {std::tuple{"--radius-floor", &flags.radius_floor, &adaptation.radius.floor},
        std::tuple{"--radius-ceiling", &flags.radius_ceiling, &adaptation.radius.ceiling}}) {
    if (text->empty()) continue;
    DRC_RETURN_IF_ERROR(NumberFlag(flag, *text, target));
  }
  for (const auto& [flag, text, target] :
       {std::tuple{"--adaptation-window", &flags.adaptation_window, &adaptation.window},
        std::tuple{"--refresh-min-window", &flags.refresh_min_window, &adaptation.refresh.min_window}}) {
    if (text->empty()) continue;
    DRC_RETURN_IF_ERROR(NumberFlag(flag, *text, &value));
    if (!IsInteger(value, 1, 5000)) return Status::Invalid(flag, std::string(flag) + " needs an integer from 1 to 5000");
    *target = static_cast<int>(value);
  }
  {
    AdaptationOptions checked = adaptation;
    checked.mode = AdaptationMode::kRadiusAndRefresh;
    if (Status valid = checked.Validate(); !valid.ok()) {
      return Status::Invalid("--adaptation", "the adaptation flags: " + valid.field() + " " + valid.message());
    }
  }
  if (table == Table::kTableOne) {
    if (options->lambdas.empty()) options->lambdas = {0.075, 0.1};
    if (options->methods.empty()) {
      options->methods = {RobustMethodKind::kScenario, RobustMethodKind::kGradient, RobustMethodKind::kKernel};
    }
    if (options->gradient_epsilons.empty()) options->gradient_epsilons = {0.1};
    if (options->kernel_epsilons.empty()) options->kernel_epsilons = {0.1};
  } else {
    if (options->lambdas.empty()) options->lambdas = {0};
    if (options->methods.empty()) options->methods = {RobustMethodKind::kScenario, RobustMethodKind::kKernel};
    if (options->counts.empty()) options->counts = {5, 10, 20, 34};
  }
  return Status();
}

// Runs one row's closed loop; the row's JSON, or an error already reported.
// `meter` (null with --json) counts the row's runs toward the whole table's.
bool EvaluateRow(const PaperExperiment& experiment, int runs_before, ProgressMeter* meter, std::ostream& error,
                 nlohmann::json* row) {
  StatusOr<ClosedLoopSpec> spec = BuildPaperClosedLoop(experiment);
  if (!spec.ok()) {
    error << "drc: " << spec.status().ToString() << "\n";
    return false;
  }
  auto progress = [&](int done, int total) {
    if (meter == nullptr) return;
    std::ostringstream context;
    context << "experiment: " << RobustMethodName(experiment.method) << " lambda " << experiment.lambda << " eps "
            << experiment.epsilon << " N " << experiment.scenario_count;
    if (experiment.adaptation.active()) context << " adaptation " << AdaptationModeName(experiment.adaptation.mode);
    context << ", run " << done << "/" << total;
    if (std::optional<std::string> line = meter->Update(context.str(), runs_before + done, MonotonicSeconds())) {
      error << *line << "\n" << std::flush;
    }
  };
  StatusOr<ClosedLoopResult> result = EvaluateClosedLoop(*spec, progress);
  if (!result.ok()) {
    error << "drc: " << result.status().ToString() << "\n";
    return false;
  }
  *row = {{"method", RobustMethodName(experiment.method)},
          {"adaptation", AdaptationModeName(experiment.adaptation.mode)},
          {"lambda", experiment.lambda},
          {"epsilon", experiment.epsilon},
          {"scenario_count", experiment.scenario_count},
          {"satisfaction", result->satisfaction},
          {"standard_error", result->standard_error},
          {"mean_cost", result->mean_cost},
          {"cost_standard_error", result->cost_standard_error},
          {"failed_steps", result->failed_steps},
          {"solve_time_p50_ms", result->solve_time_p50_ms},
          {"solve_time_p99_ms", result->solve_time_p99_ms},
          {"runs", result->runs},
          {"steps", result->steps}};
  (*row)["satisfaction_by_step"] = result->satisfaction_by_step;
  if (!result->radius_by_step.empty()) {
    (*row)["radius_by_step"] = result->radius_by_step;
    (*row)["refreshed_by_step"] = result->refreshed_by_step;
  }
  return true;
}

// The paper's Table 1 has one rate per (method, lambda) and does not say at
// which radius. A row gets it as its "paper" cell when it is the only row of
// its (method, lambda) at the paper's scenario count; the rates of methods
// swept over several radii are listed once under the table instead of
// beside every radius. Returns those listed rates (method, lambda, rate).
nlohmann::json AttachPaperRates(nlohmann::json* rows) {
  const int paper_count = PaperExperiment{}.scenario_count;
  std::map<std::pair<std::string, double>, int> rows_per_setting;
  // The paper's rates are of its offline controllers: adaptive rows get none.
  auto offline = [](const nlohmann::json& row) { return row["adaptation"].get<std::string>() == "off"; };
  for (const nlohmann::json& row : *rows) {
    if (!offline(row)) continue;
    ++rows_per_setting[{row["method"].get<std::string>(), row["lambda"].get<double>()}];
  }
  nlohmann::json listed = nlohmann::json::array();
  std::set<std::pair<std::string, double>> seen;
  for (nlohmann::json& row : *rows) {
    if (row["scenario_count"].get<int>() != paper_count || !offline(row)) continue;
    const std::string method = row["method"].get<std::string>();
    const double lambda = row["lambda"].get<double>();
    StatusOr<RobustMethodKind> kind = ParseRobustMethodName(method);
    const double paper = kind.ok() ? PaperTableOneRate(*kind, lambda) : -1;
    if (paper < 0) continue;
    if (rows_per_setting[{method, lambda}] == 1) {
      row["paper"] = paper;
    } else if (seen.insert({method, lambda}).second) {
      listed.push_back({{"method", method}, {"lambda", lambda}, {"paper", paper}});
    }
  }
  return listed;
}

std::string FormatRow(const nlohmann::json& row) {
  const std::string paper = row.contains("paper") ? std::to_string(row["paper"].get<double>()).substr(0, 5) : "-";
  char line[256];
  std::snprintf(line, sizeof line,
                "%-9s  %-18s  %6.3f  %7.3f  %4d  %.4f (%.4f)      %-6s  %8.2f (%6.2f)  %6d  %6.2f/%.2f\n",
                row["method"].get<std::string>().c_str(), row["adaptation"].get<std::string>().c_str(),
                row["lambda"].get<double>(), row["epsilon"].get<double>(),
                row["scenario_count"].get<int>(), row["satisfaction"].get<double>(),
                row["standard_error"].get<double>(), paper.c_str(), row["mean_cost"].get<double>(),
                row["cost_standard_error"].get<double>(), row["failed_steps"].get<int>(),
                row["solve_time_p50_ms"].get<double>(), row["solve_time_p99_ms"].get<double>());
  return line;
}

// Every row of `table` in order: lambda, then scenario count, then method,
// then the method's radii.
StatusOr<std::vector<PaperExperiment>> TableRows(Table table, const TableOptions& options) {
  std::vector<PaperExperiment> rows;
  const std::vector<int> counts = table == Table::kTableOne ? std::vector<int>{options.base.scenario_count}
                                                            : options.counts;
  for (double lambda : options.lambdas) {
    for (int count : counts) {
      for (RobustMethodKind method : options.methods) {
        PaperExperiment experiment = options.base;
        experiment.method = method;
        experiment.lambda = lambda;
        experiment.scenario_count = count;
        std::vector<double> radii = {0};
        if (table == Table::kSmallSamples && method == RobustMethodKind::kKernel) {
          // Lemma 1 with the Gaussian kernel's bound sup k(x, x) = 1.
          StatusOr<double> radius = MmdBallRadius(count, options.alpha, 1.0);
          if (!radius.ok()) return radius.status();
          radii = {*radius};
        } else if (table == Table::kTableOne && method == RobustMethodKind::kGradient) {
          radii = options.gradient_epsilons;
        } else if (table == Table::kTableOne && method == RobustMethodKind::kKernel) {
          radii = options.kernel_epsilons;
        }
        for (double radius : radii) {
          experiment.epsilon = radius;
          for (AdaptationMode mode : options.adaptations) {
            experiment.adaptation.mode = mode;
            rows.push_back(experiment);
          }
        }
      }
    }
  }
  return rows;
}

std::string TableHeading(Table table, const TableOptions& options) {
  std::ostringstream heading;
  const PaperExperiment& base = options.base;
  if (table == Table::kTableOne) {
    heading << "Table 1: closed-loop satisfaction of C_exp over (run, step) pairs";
  } else {
    heading << "Small samples: closed-loop satisfaction of C_exp, Kernel DRC with the Lemma 1 radius "
               "sqrt(1/N) + sqrt(2 ln(1/alpha) / N), alpha "
            << options.alpha;
  }
  heading << ", x0 = (10, 0), " << base.runs << " runs x " << base.steps << " steps, noise " << base.noise_variance
          << " I, seed " << base.seed << ", plant A + lambda " << (base.lambda_on_every_entry ? "(all entries)" : "I")
          << "\n"
          << "method     adaptation          lambda  epsilon     N  satisfaction (s.e.)  paper   mean cost (s.e.)   failed  step p50/p99 ms\n";
  return heading.str();
}

}  // namespace

int RunExperimentCommand(const std::vector<std::string>& arguments, std::ostream& output, std::ostream& error) {
  if (!arguments.empty() && arguments[0] == "figures") {
    return RunFiguresCommand({arguments.begin() + 1, arguments.end()}, output, error);
  }
  std::unique_ptr<ExperimentCommandLine> line = MakeExperimentCommandLine();
  if (!arguments.empty() && arguments[0].rfind("-", 0) != 0 && arguments[0] != "table1" &&
      arguments[0] != "small-samples") {
    error << "drc: unknown experiment '" << arguments[0] << "'\n" << line->app->help();
    return kExitBadInput;
  }
  StatusOr<CommandLineOutcome> parsed = ParseCommandLine(*line->app, arguments);
  if (!parsed.ok()) {
    error << "drc: " << parsed.status().message() << "\n" << line->app->help();
    return kExitBadInput;
  }
  if (*parsed == CommandLineOutcome::kShowHelp) {
    output << line->app->help();
    return kExitOk;
  }
  if (!line->table_one->parsed() && !line->small_samples->parsed()) {
    error << "drc: an experiment is required\n" << line->app->help();
    return kExitBadInput;
  }
  const Table table = line->table_one->parsed() ? Table::kTableOne : Table::kSmallSamples;
  TableOptions options;
  if (table == Table::kSmallSamples) {
    options.base.noise_variance = 0.2;  // the paper's Figure 2(c)
    // The Lemma 1 radii make many steps infeasible; Ipopt's restoration
    // phase would spend thousands of iterations proving each of them.
    options.base.max_iterations = 300;
  }
  if (Status converted = ConvertTableFlags(table, line->flags, &options); !converted.ok()) {
    error << "drc: " << converted.message() << "\n" << line->app->help();
    return kExitBadInput;
  }
  StatusOr<std::vector<PaperExperiment>> experiments = TableRows(table, options);
  if (!experiments.ok()) {
    error << "drc: " << experiments.status().ToString() << "\n";
    return kExitBadInput;
  }
  // One meter over the whole table; quiet with --json.
  int total_runs = 0;
  for (const PaperExperiment& experiment : *experiments) total_runs += experiment.runs;
  ProgressMeter meter(total_runs, MonotonicSeconds(), {.terminal = IsTerminal(error)});
  nlohmann::json rows = nlohmann::json::array();
  int runs_before = 0;
  for (const PaperExperiment& experiment : *experiments) {
    nlohmann::json row;
    if (!EvaluateRow(experiment, runs_before, options.json ? nullptr : &meter, error, &row)) return kExitFailure;
    runs_before += experiment.runs;
    rows.push_back(std::move(row));
  }
  const nlohmann::json listed = AttachPaperRates(&rows);
  if (options.json) {
    nlohmann::json document = {{"rows", rows}};
    if (!listed.empty()) document["paper_rates_without_epsilon"] = listed;
    output << document.dump(2) << "\n";
    return kExitOk;
  }
  std::string text = TableHeading(table, options);
  for (const nlohmann::json& row : rows) text += FormatRow(row);
  for (const nlohmann::json& rate : listed) {
    char line[160];
    std::snprintf(line, sizeof line, "paper, %s at lambda %g (its epsilon not given): %.3f\n",
                  rate["method"].get<std::string>().c_str(), rate["lambda"].get<double>(),
                  rate["paper"].get<double>());
    text += line;
  }
  output << text;
  return kExitOk;
}

}  // namespace drc::cli
