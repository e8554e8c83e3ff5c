// End-to-end tests of the drc command: JSON text in, JSON text (or one error
// line and an exit code) out. Expected numbers are computed here by hand or
// in closed form, never read back from the library.
#include "clients/drc/drc_command.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace drc::cli {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;
using nlohmann::json;

constexpr const char* kUsageLine = "usage: drc [OPTIONS] [COMMAND]";

struct CommandRun {
  int code = -1;
  std::string out;
  std::string err;
  json parsed;
};

CommandRun RunCommand(const std::vector<std::string>& arguments, const std::string& stdin_text = "") {
  std::istringstream input(stdin_text);
  std::ostringstream output, error;
  CommandRun run;
  run.code = RunDrcCommand(arguments, input, output, error);
  run.out = output.str();
  run.err = error.str();
  if (run.code == kExitOk && !run.out.empty()) run.parsed = json::parse(run.out, nullptr, false);
  return run;
}

// A successful run: exit 0, nothing on stderr, one JSON document on stdout.
json Succeed(const std::string& operation, const std::string& request) {
  CommandRun run = RunCommand({operation}, request);
  EXPECT_EQ(run.code, kExitOk) << run.err;
  EXPECT_EQ(run.err, "");
  EXPECT_FALSE(run.parsed.is_discarded()) << run.out;
  EXPECT_TRUE(run.parsed.is_object()) << run.out;
  EXPECT_FALSE(run.out.empty());
  if (!run.out.empty()) {
    EXPECT_EQ(run.out.back(), '\n');
  }
  return run.parsed;
}

double Gauss(const std::vector<double>& a, const std::vector<double>& b, double bandwidth) {
  double squared = 0;
  for (size_t i = 0; i < a.size(); ++i) squared += (a[i] - b[i]) * (a[i] - b[i]);
  return std::exp(-squared / (2 * bandwidth * bandwidth));
}

// ---- the five operations ---------------------------------------------------------

TEST(DrcCommand, TightenLinearGradient) {
  // a = [1, 2], g = [1, -1], b = 3; g.xi_j = 0.3, 1, -0.6; eps = 0.1:
  // b' = 3 - 1 - 0.1 sqrt(2); at x = (1, 1): g(x) = 3 - b'.
  const json response = Succeed("tighten", R"({
    "constraint": {"type": "linear", "a": [1, 2], "g": [1, -1], "b": 3},
    "scenarios": [[0.5, 0.2], [-1, -2], [0.2, 0.8]],
    "method": {"name": "gradient", "epsilon": 0.1},
    "points": [[1, 1]]})");
  const double b_prime = 2 - 0.1 * std::sqrt(2.0);
  EXPECT_NEAR(response.at("linear").at("b_tightened").get<double>(), b_prime, 1e-12);
  EXPECT_EQ(response.at("linear").at("a"), json({1.0, 2.0}));
  EXPECT_EQ(response.at("scenario_count"), 3);
  EXPECT_EQ(response.at("epsilon"), 0.1);
  EXPECT_EQ(response.at("method").at("name"), "gradient");
  const json& point = response.at("points").at(0);
  EXPECT_NEAR(point.at("robust_value").get<double>(), 3 - b_prime, 1e-12);
  EXPECT_NEAR(point.at("scenario_value").get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(point.at("regularizer").get<double>(), 0.1 * std::sqrt(2.0), 1e-12);
  EXPECT_EQ(point.at("argmax_scenario"), 1);
  EXPECT_EQ(point.at("satisfied"), false);
  EXPECT_EQ(point.at("gradient"), json({1.0, 2.0}));
  EXPECT_FALSE(point.contains("certificate"));
}

TEST(DrcCommand, TightenExpressionScenario) {
  // C = abs(x2 + xi2) - 3 at x = (0, -2.5): max_j |-2.5 + xi2_j| - 3 over
  // xi2 in {0.3, -0.9, 1.2}: |-3.4| - 3 = 0.4 at j = 1.
  const json response = Succeed("tighten", R"({
    "constraint": {"type": "expression", "expr": "abs(x2 + xi2) - 3"},
    "scenarios": [[0.1, 0.3], [-0.5, -0.9], [0.3, 1.2]],
    "method": {"name": "scenario"},
    "points": [[0, -2.5]]})");
  EXPECT_FALSE(response.contains("linear"));
  const json& point = response.at("points").at(0);
  EXPECT_NEAR(point.at("scenario_value").get<double>(), 0.4, 1e-12);
  EXPECT_NEAR(point.at("robust_value").get<double>(), 0.4, 1e-12);
  EXPECT_EQ(point.at("argmax_scenario"), 1);
  EXPECT_EQ(point.at("satisfied"), false);
  EXPECT_NEAR(point.at("gradient").at(1).get<double>(), -1.0, 1e-12);
}

TEST(DrcCommand, TightenKernelCertificateOnTheWire) {
  const json response = Succeed("tighten", R"({
    "constraint": {"type": "expression", "expr": "-5 + exp(0.1*(x1 + xi1)) - x2 - xi2"},
    "scenarios": [[0.1, 0.3], [-0.5, -0.9], [0.3, 1.2], [0.4, 0.05]],
    "method": {"name": "kernel", "epsilon": 0.2, "bandwidth": 0.6, "grid": {"points_per_dim": 4, "margin": 0.5}},
    "points": [[10, 0]]})");
  const json& point = response.at("points").at(0);
  const json& certificate = point.at("certificate");
  EXPECT_EQ(certificate.at("bandwidth"), 0.6);
  const auto alpha = certificate.at("alpha").get<std::vector<double>>();
  const auto support = certificate.at("support_points").get<std::vector<std::vector<double>>>();
  const std::vector<std::vector<double>> scenarios = {{0.1, 0.3}, {-0.5, -0.9}, {0.3, 1.2}, {0.4, 0.05}};
  ASSERT_EQ(alpha.size(), 4u);
  ASSERT_EQ(support.size(), 4u + 16u);
  const double f0 = certificate.at("f0").get<double>();
  auto h = [&](const std::vector<double>& z) {
    double value = f0;
    for (size_t l = 0; l < 4; ++l) value += alpha[l] * Gauss(scenarios[l], z, 0.6);
    return value;
  };
  for (const auto& z : support) {
    EXPECT_GE(h(z), -5 + std::exp(0.1 * (10 + z[0])) - 0 - z[1] - 1e-6);
  }
  double quadratic = 0, max_h = -1e300;
  for (size_t a = 0; a < 4; ++a) {
    max_h = std::max(max_h, h(scenarios[a]));
    for (size_t b = 0; b < 4; ++b) quadratic += alpha[a] * alpha[b] * Gauss(scenarios[a], scenarios[b], 0.6);
  }
  EXPECT_NEAR(max_h + 0.2 * std::sqrt(quadratic), point.at("robust_value").get<double>(), 1e-6);
  EXPECT_GE(point.at("robust_value").get<double>(), point.at("scenario_value").get<double>());
}

TEST(DrcCommand, SolveRobustQp) {
  // min (x1 - 2)^2 + (x2 - 1)^2 s.t. x1 + xi1 <= 1 for xi1 in {0.1, 0.3}:
  // x = (0.7, 1), objective (0.7 - 2)^2 = 1.69.
  const json response = Succeed("solve", R"({
    "variables": {"dimension": 2},
    "objective": {"quadratic": {"H": [[2, 0], [0, 2]], "c": [-4, -2], "constant": 5}},
    "constraints": [{"constraint": {"type": "linear", "a": [1], "g": [1], "b": 1},
                     "scenarios": [[0.1], [0.3]], "method": {"name": "scenario"}, "variables": [0]}]})");
  EXPECT_EQ(response.at("status"), "optimal");
  EXPECT_NEAR(response.at("x").at(0).get<double>(), 0.7, 1e-6);
  EXPECT_NEAR(response.at("x").at(1).get<double>(), 1.0, 1e-6);
  EXPECT_NEAR(response.at("objective").get<double>(), 1.69, 1e-6);
  ASSERT_EQ(response.at("constraints").size(), 1u);
  EXPECT_NEAR(response.at("constraints").at(0).at("robust_value").get<double>(), 0.0, 1e-6);
  EXPECT_EQ(response.at("constraints").at(0).at("satisfied"), true);
}

TEST(DrcCommand, SolveGradientExpression) {
  // Gradient method, eps = 0.2, ||grad_xi|| = 1: x1 <= 1 - 0.3 - 0.2 = 0.5.
  const json response = Succeed("solve", R"({
    "variables": {"dimension": 2},
    "objective": {"expr": "(x1 - 2)^2 + (x2 - 1)^2"},
    "constraints": [{"constraint": {"type": "expression", "expr": "x1 + xi1 - 1"},
                     "scenarios": [[0.1], [0.3]], "method": {"name": "gradient", "epsilon": 0.2},
                     "variables": [0]}]})");
  EXPECT_EQ(response.at("status"), "optimal");
  EXPECT_NEAR(response.at("x").at(0).get<double>(), 0.5, 1e-6);
  EXPECT_NEAR(response.at("x").at(1).get<double>(), 1.0, 1e-6);
  EXPECT_NEAR(response.at("objective").get<double>(), 2.25, 1e-6);
}

TEST(DrcCommand, SolveInfeasibleExitsZero) {
  const json response = Succeed("solve", R"({
    "variables": {"dimension": 1, "lower": [2]},
    "objective": {"expr": "(x1 - 2)^2"},
    "constraints": [{"constraint": {"type": "linear", "a": [1], "g": [1], "b": 1},
                     "scenarios": [[0.1], [0.3]], "method": {"name": "scenario"}}]})");
  EXPECT_EQ(response.at("status"), "infeasible");
}

TEST(DrcCommand, ScenarioCount) {
  const json response = Succeed("scenario-count", R"({"level": 0.85, "beta": 0.15, "dimension": 2})");
  const double bound = 2 / 0.15 * (std::log(2.0) - std::log(0.15));
  EXPECT_NEAR(response.at("simplified_bound").get<double>(), bound, 1e-12);
  EXPECT_NEAR(bound, 34.536895539, 1e-8);
  EXPECT_EQ(response.at("simplified"), 35);
  // Exact: the smallest N with p^N + N (1-p) p^(N-1) <= beta.
  int exact = 2;
  while (std::pow(0.85, exact) + exact * 0.15 * std::pow(0.85, exact - 1) > 0.15) ++exact;
  EXPECT_EQ(exact, 22);
  EXPECT_EQ(response.at("exact"), exact);
}

TEST(DrcCommand, Radius) {
  const json response = Succeed("radius", R"({"n": 34, "alpha": 0.05})");
  const double expected = std::sqrt(1.0 / 34) + std::sqrt(2 * std::log(20.0) / 34);
  EXPECT_NEAR(expected, 0.5912837, 1e-7);
  EXPECT_NEAR(response.at("epsilon").get<double>(), expected, 1e-12);
  EXPECT_NEAR(response.at("concentration").get<double>(), expected, 1e-12);
  EXPECT_EQ(response.at("shift_mmd"), 0.0);
}

TEST(DrcCommand, Mmd) {
  // N = M = 2: the U-statistic is k(x0,x1) + k(y0,y1) - k(x0,y1) - k(x1,y0).
  const json response = Succeed("mmd", R"({"x": [[0, 0.1], [0.5, -0.3]], "y": [[0.3, 0.4], [1.2, 0]],
                                          "bandwidth": 0.7})");
  const std::vector<double> x0 = {0, 0.1}, x1 = {0.5, -0.3}, y0 = {0.3, 0.4}, y1 = {1.2, 0};
  const double mmd2 = Gauss(x0, x1, 0.7) + Gauss(y0, y1, 0.7) - Gauss(x0, y1, 0.7) - Gauss(x1, y0, 0.7);
  EXPECT_NEAR(response.at("mmd2_unbiased").get<double>(), mmd2, 1e-12);
  EXPECT_NEAR(response.at("mmd").get<double>(), std::sqrt(std::max(0.0, mmd2)), 1e-12);
  EXPECT_EQ(response.at("bandwidth"), 0.7);
}

// ---- input sources -----------------------------------------------------------------

TEST(DrcCommand, ReadsFromFileAndFromDash) {
  const std::string request = R"({"level": 0.85, "beta": 0.15, "dimension": 2})";
  const std::string path = ::testing::TempDir() + "drc_command_test_request.json";
  {
    std::ofstream file(path, std::ios::binary);
    file << request;
  }
  // From the file: stdin is ignored (it holds garbage here).
  CommandRun from_file = RunCommand({"scenario-count", path}, "not json");
  EXPECT_EQ(from_file.code, kExitOk) << from_file.err;
  EXPECT_EQ(from_file.err, "");
  EXPECT_EQ(from_file.parsed.at("exact"), 22);
  EXPECT_EQ(from_file.parsed.at("simplified"), 35);
  // "-" reads standard input.
  CommandRun from_dash = RunCommand({"scenario-count", "-"}, request);
  EXPECT_EQ(from_dash.code, kExitOk) << from_dash.err;
  EXPECT_EQ(from_dash.err, "");
  EXPECT_EQ(from_dash.out, from_file.out);
  // No file argument reads standard input too.
  CommandRun from_stdin = RunCommand({"scenario-count"}, request);
  EXPECT_EQ(from_stdin.out, from_file.out);
  std::remove(path.c_str());
}

TEST(DrcCommand, HelpGoesToStdoutAndSucceeds) {
  CommandRun run = RunCommand({"--help"});
  EXPECT_EQ(run.code, kExitOk);
  EXPECT_THAT(run.out, StartsWith(kUsageLine));
  EXPECT_EQ(run.err, "");
  for (const char* line : {"  --server http://HOST:PORT", "  tighten ", "  solve ", "  scenario-count ", "  mmd ",
                           "  radius ", "  experiment ", "DRC_TOKEN"}) {
    EXPECT_THAT(run.out, HasSubstr(line));
  }
  const std::string help = run.out;
  run = RunCommand({"-h"});
  EXPECT_EQ(run.code, kExitOk);
  EXPECT_EQ(run.out, help);
}

// Every command and experiment answers --help with its own description and
// usage on stdout, exit 0, and runs nothing.
TEST(DrcCommand, EveryCommandHasHelp) {
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"tighten", "--help"}, "usage: drc tighten [OPTIONS] [FILE]"},
      {{"solve", "--help"}, "usage: drc solve [OPTIONS] [FILE]"},
      {{"scenario-count", "--help"}, "usage: drc scenario-count [OPTIONS] [FILE]"},
      {{"mmd", "-h"}, "usage: drc mmd [OPTIONS] [FILE]"},
      {{"radius", "--help"}, "usage: drc radius [OPTIONS] [FILE]"},
      {{"experiment", "--help"}, "usage: drc experiment [OPTIONS] [COMMAND]"},
      {{"experiment", "table1", "--help"}, "usage: drc experiment table1 [OPTIONS]"},
      {{"experiment", "small-samples", "--help"}, "usage: drc experiment small-samples [OPTIONS]"},
      {{"experiment", "figures", "--help"}, "usage: drc experiment figures [OPTIONS]"},
  };
  for (const auto& [arguments, usage] : cases) {
    CommandRun run = RunCommand(arguments, "not json");
    EXPECT_EQ(run.code, kExitOk) << usage << run.err;
    EXPECT_EQ(run.err, "") << usage;
    EXPECT_THAT(run.out, HasSubstr(usage + "\n"));
  }
  EXPECT_THAT(RunCommand({"experiment", "table1", "--help"}).out, HasSubstr("--gradient-epsilon E"));
  EXPECT_THAT(RunCommand({"experiment", "small-samples", "--help"}).out, HasSubstr("--count N"));
  EXPECT_THAT(RunCommand({"experiment", "figures", "--help"}).out, HasSubstr("--out DIR"));
}

// ---- bad requests --------------------------------------------------------------------

struct BadCase {
  const char* name;
  std::vector<std::string> arguments;
  std::string input;
  std::string first_stderr_line;
};

class DrcCommandBadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(DrcCommandBadInput, OneErrorLineAndExitTwo) {
  const BadCase& bad = GetParam();
  CommandRun run = RunCommand(bad.arguments, bad.input);
  EXPECT_EQ(run.code, kExitBadInput);
  EXPECT_EQ(run.out, "");
  const size_t newline = run.err.find('\n');
  ASSERT_NE(newline, std::string::npos) << run.err;
  EXPECT_EQ(run.err.substr(0, newline), bad.first_stderr_line);
}

const std::string kTightenPrefix =
    R"({"constraint": {"type": "linear", "a": [1, 2], "g": [1, -1], "b": 3}, "scenarios": [[0.5, 0.2]], )";

INSTANTIATE_TEST_SUITE_P(
    Table, DrcCommandBadInput,
    ::testing::Values(
        // '}' where a key must be: the 9th byte of {"n":34,}.
        BadCase{"malformed_json", {"radius"}, R"({"n":34,})",
                "drc: invalid_argument: malformed JSON at byte 9: syntax error while parsing object key - "
                "unexpected '}'; expected string literal"},
        // Trailing data: 'x' is byte 23 of {"n":34,"alpha":0.05} x.
        BadCase{"trailing_data", {"radius"}, R"({"n":34,"alpha":0.05} x)",
                "drc: invalid_argument: malformed JSON at byte 23: syntax error while parsing value - "
                "invalid literal; last read: '0.05} x'; expected end of input"},
        // Empty input: the end is byte 1.
        BadCase{"empty_input", {"radius"}, "",
                "drc: invalid_argument: malformed JSON at byte 1: syntax error while parsing value - "
                "unexpected end of input; expected '[', '{', or a literal"},
        BadCase{"duplicate_key", {"radius"}, R"({"n":34,"alpha":0.05,"n":35})",
                "drc: invalid_argument at /n: duplicate field"},
        BadCase{"unknown_field", {"radius"}, R"({"n":34,"alpha":0.05,"foo":1})",
                "drc: invalid_argument at /foo: unknown field"},
        BadCase{"wrong_type", {"radius"}, R"({"n":"34","alpha":0.05})",
                "drc: invalid_argument at /n: must be an integer"},
        BadCase{"out_of_range", {"radius"}, R"({"n":34,"alpha":1.5})",
                "drc: invalid_argument at /alpha: must be in (0, 1)"},
        BadCase{"missing_field", {"scenario-count"}, R"({"level":0.85,"beta":0.15})",
                "drc: invalid_argument at /dimension: is required"},
        // '*' is the 6th byte of "x1 + * xi1".
        BadCase{"bad_expression",
                {"tighten"},
                R"({"constraint": {"type": "expression", "expr": "x1 + * xi1"}, "scenarios": [[0]],
                    "method": {"name": "scenario"}, "points": [[1]]})",
                "drc: invalid_argument at /constraint/expr: position 6: unexpected token '*'"},
        BadCase{"point_vs_a",
                {"tighten"},
                kTightenPrefix + R"("method": {"name": "scenario"}, "points": [[1, 2, 3]]})",
                "drc: invalid_argument at /constraint/a: has 2 entries but x has 3 entries"},
        BadCase{"scenarios_vs_g",
                {"tighten"},
                R"({"constraint": {"type": "linear", "a": [1, 2], "g": [1, -1], "b": 3},
                    "scenarios": [[0.5, 0.2, 1]], "method": {"name": "scenario"}})",
                "drc: invalid_argument at /constraint/g: multiplies xi, which has 3 entries, but has 2 entries"},
        BadCase{"kernel_zero_epsilon",
                {"tighten"},
                kTightenPrefix + R"("method": {"name": "kernel", "epsilon": 0}})",
                "drc: invalid_argument at /method/epsilon: must be > 0 for the kernel method"},
        BadCase{"rkhs_norm_non_svm",
                {"tighten"},
                kTightenPrefix + R"("method": {"name": "rkhs_norm", "epsilon": 0.1}})",
                "drc: invalid_argument at /method/name: rkhs_norm applies to svm constraints only"},
        BadCase{"unknown_variable_index",
                {"solve"},
                R"({"variables": {"dimension": 2}, "objective": {"expr": "x1^2 + x2^2"},
                    "constraints": [{"constraint": {"type": "linear", "a": [1], "b": 1}, "variables": [3]}]})",
                "drc: invalid_argument at /constraints/0/variables/0: must be between 0 and 1"},
        BadCase{"unknown_command", {"frobnicate"}, "{}", "drc: unknown command 'frobnicate'"},
        BadCase{"no_arguments", {}, "", kUsageLine},
        BadCase{"missing_file", {"radius", "/nonexistent/drc/request.json"}, "",
                "drc: cannot read /nonexistent/drc/request.json"}),
    [](const ::testing::TestParamInfo<BadCase>& info) { return std::string(info.param.name); });

TEST(DrcCommand, UnknownCommandPrintsUsage) {
  CommandRun run = RunCommand({"frobnicate"}, "{}");
  EXPECT_EQ(run.code, kExitBadInput);
  EXPECT_EQ(run.err, "drc: unknown command 'frobnicate'\n" + RunCommand({"--help"}).out);
}

TEST(DrcCommand, BadCommandLinesNameTheFlagOrWord) {
  struct Case {
    std::vector<std::string> arguments;
    std::string first_line;
  };
  for (const Case& c : std::vector<Case>{{{"radius", "a.json", "b.json"}, "drc: unexpected argument b.json"},
                                         {{"--server"}, "drc: --server needs a value"},
                                         {{"radius", "--bogus"}, "drc: unknown option --bogus (see --help)"},
                                         {{"--server", "http://127.0.0.1:9"}, "drc: an operation is required"}}) {
    CommandRun run = RunCommand(c.arguments, "{}");
    EXPECT_EQ(run.code, kExitBadInput) << c.first_line;
    EXPECT_EQ(run.out, "");
    EXPECT_EQ(run.err.substr(0, run.err.find('\n')), c.first_line);
    EXPECT_THAT(run.err, HasSubstr("\nusage: drc "));  // the usage of the command named, if any
  }
}

TEST(DrcCommand, OversizedInputIsResourceExhaustedExitTwo) {
  // 9 MiB of JSON text is over the 8 MiB cap.
  const std::string text = R"({"n":34,"alpha":0.05,"pad":")" + std::string(size_t{9} << 20, 'a') + "\"}";
  CommandRun run = RunCommand({"radius"}, text);
  EXPECT_EQ(run.code, kExitBadInput);
  EXPECT_EQ(run.out, "");
  EXPECT_EQ(run.err, "drc: resource_exhausted: JSON text of " + std::to_string(text.size()) +
                         " bytes exceeds the limit of 8388608 bytes\n");
}

TEST(DrcCommand, ErrorsAreExactlyOneLine) {
  CommandRun run = RunCommand({"radius"}, R"({"n":"34","alpha":0.05})");
  EXPECT_EQ(run.code, kExitBadInput);
  EXPECT_EQ(run.err, "drc: invalid_argument at /n: must be an integer\n");
}

}  // namespace
}  // namespace drc::cli
