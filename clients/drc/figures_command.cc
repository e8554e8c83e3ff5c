#include "clients/drc/figures_command.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <tuple>

#include "clients/drc/drc_command.h"
#include "solvers/mpc/paper_experiment.h"

extern char** environ;

namespace drc::cli {
namespace {

namespace fs = std::filesystem;

constexpr const char* kUsage = "usage: drc experiment figures --out DIR [--runs R] [--seed S] [--steps T]\n";

// One evaluated (method, epsilon, lambda); kept so the trajectory figure and
// the grid share the Kernel DRC cells they have in common instead of paying
// for the expensive kernel solves twice (common random numbers make them equal).
struct Evaluation {
  ClosedLoopResult result;
  std::vector<ClosedLoopRun> runs;
};

using EvaluationKey = std::tuple<RobustMethodKind, double, double>;

std::string Number(double value) {
  char text[64];
  std::snprintf(text, sizeof text, "%.15g", value);
  return text;
}

// gnuplot single-quoted strings have no escapes but '' for a quote, so a
// quoted path cannot break out of the string; newlines are refused upstream.
std::string GnuplotQuote(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) {
    quoted += c;
    if (c == '\'') quoted += '\'';
  }
  return quoted + "'";
}

bool FindProgram(const std::string& name) {
  if (name.find('/') != std::string::npos) return access(name.c_str(), X_OK) == 0;
  const char* path = std::getenv("PATH");
  std::stringstream directories(path ? path : "");
  std::string directory;
  while (std::getline(directories, directory, ':')) {
    // An empty PATH entry means the current directory.
    const std::string candidate = directory.empty() ? name : directory + "/" + name;
    if (access(candidate.c_str(), X_OK) == 0 && !fs::is_directory(candidate)) return true;
  }
  return false;
}

// Runs `gnuplot script` with output into `log`; returns an error, empty on success.
std::string RunGnuplot(const std::string& program, const std::string& script, const std::string& log) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  std::vector<char*> argv = {const_cast<char*>(program.c_str()), const_cast<char*>(script.c_str()), nullptr};
  pid_t pid = 0;
  const int spawned = posix_spawnp(&pid, program.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) return "cannot run " + program + ": " + std::strerror(spawned);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return std::string("waitpid: ") + std::strerror(errno);
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    // gnuplot exits 0 after some plotting errors; it reports them in the log.
    std::ifstream in(log);
    std::string line;
    while (std::getline(in, line)) {
      if (line.find("rror") != std::string::npos) return "gnuplot reported: " + line + " (see " + log + ")";
    }
    return "";
  }
  if (WIFEXITED(status)) return program + " exited with status " + std::to_string(WEXITSTATUS(status)) + " (see " + log + ")";
  return program + " was killed by signal " + std::to_string(WTERMSIG(status));
}

std::string Tics(const std::vector<double>& values) {
  std::string tics = "(";
  for (size_t i = 0; i < values.size(); ++i) {
    if (i) tics += ", ";
    tics += '"';
    tics += Number(values[i]);
    tics += "\" ";
    tics += std::to_string(i);
  }
  return tics + ")";
}

}  // namespace

int WriteFigures(const FiguresOptions& options, std::ostream& output, std::ostream& error) {
  if (options.out_dir.empty() || options.out_dir.find_first_of("\n\r") != std::string::npos) {
    error << "drc: --out needs a directory name without newlines\n";
    return kExitBadInput;
  }
  std::error_code code;
  fs::create_directories(options.out_dir, code);
  if (code || !fs::is_directory(options.out_dir)) {
    error << "drc: cannot create " << options.out_dir << ": " << code.message() << "\n";
    return kExitFailure;
  }
  const fs::path dir(options.out_dir);

  std::map<EvaluationKey, Evaluation> cache;
  std::string failure;
  auto evaluate = [&](RobustMethodKind method, double epsilon, double lambda) -> const Evaluation* {
    const EvaluationKey key{method, epsilon, lambda};
    if (auto found = cache.find(key); found != cache.end()) return &found->second;
    PaperExperiment experiment;
    experiment.method = method;
    experiment.epsilon = epsilon;
    experiment.lambda = lambda;
    experiment.runs = options.runs;
    experiment.steps = options.steps;
    experiment.seed = options.seed;
    StatusOr<ClosedLoopSpec> spec = BuildPaperClosedLoop(experiment);
    if (!spec.ok()) {
      failure = spec.status().ToString();
      return nullptr;
    }
    Evaluation evaluation;
    auto progress = [&](int done, int total) {
      error << "figures: " << RobustMethodName(method) << " eps " << epsilon << " lambda " << lambda << ": " << done
            << "/" << total << " runs\n";
    };
    StatusOr<ClosedLoopResult> result = EvaluateClosedLoop(*spec, progress, &evaluation.runs);
    if (!result.ok()) {
      failure = result.status().ToString();
      return nullptr;
    }
    evaluation.result = *result;
    return &cache.emplace(key, std::move(evaluation)).first->second;
  };

  // (a) Figure 2(d): trajectories, one panel per method / radius.
  struct Panel {
    RobustMethodKind method;
    double epsilon;
  };
  std::vector<Panel> panels;
  for (double epsilon : options.trajectory_epsilons) panels.push_back({RobustMethodKind::kKernel, epsilon});
  panels.push_back({RobustMethodKind::kScenario, 0});
  const fs::path trajectories = dir / "trajectories.csv";
  {
    std::ofstream csv(trajectories);
    csv << "panel,method,epsilon,lambda,run,step,x1,x2,z1,z2\n";
    for (size_t p = 0; p < panels.size(); ++p) {
      const Evaluation* evaluation = evaluate(panels[p].method, panels[p].epsilon, options.trajectory_lambda);
      if (!evaluation) {
        error << "drc: " << failure << "\n";
        return kExitFailure;
      }
      for (size_t r = 0; r < evaluation->runs.size(); ++r) {
        const ClosedLoopRun& run = evaluation->runs[r];
        for (Eigen::Index k = 0; k < run.states.rows(); ++k) {
          csv << p << "," << RobustMethodName(panels[p].method) << "," << Number(panels[p].epsilon) << ","
              << Number(options.trajectory_lambda) << "," << r << "," << k << "," << Number(run.states(k, 0)) << ","
              << Number(run.states(k, 1)) << "," << Number(run.nominal(k, 0)) << "," << Number(run.nominal(k, 1))
              << "\n";
        }
      }
    }
    if (!csv) {
      error << "drc: cannot write " << trajectories.string() << "\n";
      return kExitFailure;
    }
  }
  output << trajectories.string() << "\n";

  // (b) the appendix grid of satisfaction rates.
  const RobustMethodKind grid_methods[] = {RobustMethodKind::kKernel, RobustMethodKind::kGradient};
  const fs::path grid = dir / "satisfaction_grid.csv";
  double lowest = 1;
  {
    std::ofstream csv(grid);
    csv << "method,lambda,epsilon,lambda_index,epsilon_index,satisfaction,standard_error,mean_cost,failed_steps,runs,"
           "steps\n";
    for (RobustMethodKind method : grid_methods) {
      for (size_t l = 0; l < options.grid_lambdas.size(); ++l) {
        for (size_t e = 0; e < options.grid_epsilons.size(); ++e) {
          const Evaluation* evaluation = evaluate(method, options.grid_epsilons[e], options.grid_lambdas[l]);
          if (!evaluation) {
            error << "drc: " << failure << "\n";
            return kExitFailure;
          }
          const ClosedLoopResult& result = evaluation->result;
          lowest = std::min(lowest, result.satisfaction);
          csv << RobustMethodName(method) << "," << Number(options.grid_lambdas[l]) << ","
              << Number(options.grid_epsilons[e]) << "," << l << "," << e << "," << Number(result.satisfaction) << ","
              << Number(result.standard_error) << "," << Number(result.mean_cost) << "," << result.failed_steps << ","
              << result.runs << "," << result.steps << "\n";
        }
      }
    }
    if (!csv) {
      error << "drc: cannot write " << grid.string() << "\n";
      return kExitFailure;
    }
  }
  output << grid.string() << "\n";

  // The gnuplot script names files by absolute path so it works from any cwd.
  const std::string trajectories_csv = GnuplotQuote(fs::absolute(trajectories).string());
  const std::string grid_csv = GnuplotQuote(fs::absolute(grid).string());
  const fs::path trajectories_png = dir / "trajectories.png";
  const fs::path grid_png = dir / "satisfaction_grid.png";
  const fs::path script = dir / "figures.gp";
  {
    const int columns = panels.size() > 1 ? 2 : 1;
    const int rows = static_cast<int>((panels.size() + columns - 1) / columns);
    const int plotted = std::min(options.plotted_runs, options.runs);
    std::ofstream gp(script);
    gp << "set datafile separator ','\n"
       << "set terminal pngcairo size " << 560 * columns << "," << 420 * rows << " font 'sans,10' noenhanced\n"
       << "set output " << GnuplotQuote(fs::absolute(trajectories_png).string()) << "\n"
       << "boundary(x) = -5 + exp(0.1 * x)\n"
       << "set multiplot layout " << rows << "," << columns << " title 'Closed-loop trajectories, lambda = "
       << Number(options.trajectory_lambda) << " (solid: realized x, dashed: nominal z; red: C_exp boundary)'\n"
       << "set xlabel 'x1'\nset ylabel 'x2'\nset grid\nset key top right\n"
       << "set xrange [-4:12]\nset yrange [-6:3]\n";
    for (size_t p = 0; p < panels.size(); ++p) {
      const std::string name = panels[p].method == RobustMethodKind::kKernel
                                   ? "Kernel DRC, eps = " + Number(panels[p].epsilon)
                                   : std::string(RobustMethodName(panels[p].method)) + " method";
      gp << "set title " << GnuplotQuote(name) << "\n"
         << "plot boundary(x) with lines lw 2 lc rgb 'red' title 'x2 = -5 + exp(0.1 x1)'";
      if (plotted > 0) {
        gp << ", \\\n  for [r=0:" << plotted - 1 << "] " << trajectories_csv << " skip 1 using (($1 == " << p
           << " && $5 == r) ? $7 : NaN):8 with linespoints pt 7 ps 0.5 lw 1.5 lc r+1 title sprintf('run %d', r)"
           << ", \\\n  for [r=0:" << plotted - 1 << "] " << trajectories_csv << " skip 1 using (($1 == " << p
           << " && $5 == r) ? $9 : NaN):10 with lines dt 2 lc r+1 notitle";
      }
      gp << "\n";
    }
    gp << "unset multiplot\n"
       << "reset\nset datafile separator ','\n"
       << "set terminal pngcairo size 1120,460 font 'sans,10' noenhanced\n"
       << "set output " << GnuplotQuote(fs::absolute(grid_png).string()) << "\n"
       << "set multiplot layout 1,2 title 'Closed-loop satisfaction rate of C_exp, " << options.runs << " runs x "
       << options.steps << " steps'\n"
       << "set xlabel 'model mismatch lambda'\nset ylabel 'radius eps'\n"
       << "set xtics " << Tics(options.grid_lambdas) << "\nset ytics " << Tics(options.grid_epsilons) << "\n"
       << "set xrange [-0.5:" << options.grid_lambdas.size() - 0.5 << "]\n"
       << "set yrange [-0.5:" << options.grid_epsilons.size() - 0.5 << "]\n"
       << "set cbrange [" << Number(std::min(lowest, 1.0 - 1e-3)) << ":1]\nset palette defined (0 '#b2182b', 1 '#fddbc7', 2 '#2166ac')\n"
       << "set style fill solid 1.0 noborder\nunset key\n";
    for (RobustMethodKind method : grid_methods) {
      const std::string name = method == RobustMethodKind::kKernel ? "Kernel DRC" : "gradient regularization";
      gp << "set title " << GnuplotQuote(name) << "\n"
         << "plot " << grid_csv << " skip 1 using (strcol(1) eq '" << RobustMethodName(method)
         << "' ? $4 : NaN):5:(0.5):(0.5):6 with boxxyerror fc palette, \\\n  " << grid_csv
         << " skip 1 using (strcol(1) eq '" << RobustMethodName(method)
         << "' ? $4 : NaN):5:(sprintf('%.3f', $6)) with labels font 'sans,12'\n";
    }
    gp << "unset multiplot\n";
    if (!gp) {
      error << "drc: cannot write " << script.string() << "\n";
      return kExitFailure;
    }
  }
  output << script.string() << "\n";

  if (!FindProgram(options.gnuplot)) {
    error << "drc: " << options.gnuplot
          << " not found on PATH; the CSVs and figures.gp are written but no PNGs (install gnuplot-nox)\n";
    return kExitFailure;
  }
  error << "figures: rendering with " << options.gnuplot << "\n";
  const std::string problem =
      RunGnuplot(options.gnuplot, fs::absolute(script).string(), fs::absolute(dir / "gnuplot.log").string());
  if (!problem.empty()) {
    error << "drc: " << problem << "\n";
    return kExitFailure;
  }
  output << trajectories_png.string() << "\n" << grid_png.string() << "\n";
  return kExitOk;
}

int RunFiguresCommand(const std::vector<std::string>& arguments, std::ostream& output, std::ostream& error) {
  FiguresOptions options;
  auto bad = [&](const std::string& problem) {
    error << "drc: " << problem << "\n" << kUsage;
    return kExitBadInput;
  };
  for (size_t i = 0; i < arguments.size(); ++i) {
    const std::string& flag = arguments[i];
    if (flag != "--out" && flag != "--runs" && flag != "--seed" && flag != "--steps") return bad("unknown option " + flag);
    if (i + 1 >= arguments.size()) return bad(flag + " needs a value");
    const std::string& text = arguments[++i];
    if (flag == "--out") {
      options.out_dir = text;
      continue;
    }
    std::istringstream stream(text);
    double value = 0;
    stream >> value;
    if (!stream || stream.peek() != EOF || !std::isfinite(value) || value < 0 || value != std::floor(value)) {
      return bad(flag + " needs a non-negative integer, got '" + text + "'");
    }
    if (flag == "--seed") {
      options.seed = static_cast<std::uint64_t>(value);
    } else {
      if (value < 1 || value > 100000) return bad(flag + " needs an integer from 1 to 100000");
      (flag == "--runs" ? options.runs : options.steps) = static_cast<int>(value);
    }
  }
  if (options.out_dir.empty()) return bad("--out DIR is required");
  if (options.out_dir.find_first_of("\n\r") != std::string::npos) return bad("--out must not contain newlines");
  return WriteFigures(options, output, error);
}

}  // namespace drc::cli
