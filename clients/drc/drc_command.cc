#include "clients/drc/drc_command.h"

#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <memory>
#include <sstream>

#include "api/json_codec.h"
#include "clients/drc/experiment_command.h"
#include "clients/http/server_client.h"
#include "common/command_line.h"
#include "operations/json_operations.h"

namespace drc::cli {
namespace {

// The operations `drc OPERATION [FILE]` runs, as drcd's routes name them.
struct OperationCommand {
  const char* name;
  const char* help;
};
constexpr OperationCommand kOperations[] = {
    {"tighten", "tighten a constraint over scenarios (scenario, gradient, kernel or rkhs_norm)"},
    {"solve", "solve a robust program under tightened constraints"},
    {"scenario-count", "the scenario count for a level and confidence"},
    {"mmd", "the maximum mean discrepancy of two samples"},
    {"radius", "the MMD ball radius of Lemma 1 for n samples"},
};

// drc's command line (CLI11, see common/command_line.h): --server, and one
// subcommand per operation taking [FILE]. `experiment` is listed here for
// --help; its words go to RunExperimentCommand, which parses them.
struct DrcCommandLine {
  std::unique_ptr<CLI::App> app;
  std::string server;
  std::string file;
};

std::unique_ptr<DrcCommandLine> MakeDrcCommandLine() {
  auto line = std::make_unique<DrcCommandLine>();
  line->app = MakeCommandLine("drc", "");
  line->app->fallthrough();  // --server also after the operation
  line->app->require_subcommand(0, 1);
  line->app->add_option("--server", line->server, "send the request to the drcd at this address instead of solving it here")
      ->type_name("http://HOST:PORT");
  for (const OperationCommand& operation : kOperations) {
    line->app->add_subcommand(operation.name, operation.help)
        ->add_option("FILE", line->file, "the request JSON; default (or -): standard input");
  }
  line->app->add_subcommand("experiment", "the paper's experiments: table1, small-samples, figures (see drc experiment --help)")
      ->prefix_command();
  line->app->footer(
      "An operation reads its request as JSON from FILE (or standard input) and prints the response JSON;\n"
      "with --server a drcd computes it (bearer token from DRC_TOKEN). drc OPERATION --help for one.");
  return line;
}

int Fail(std::ostream& error, const Status& status) {
  error << "drc: " << status.ToString() << "\n";
  return status.code() == StatusCode::kInvalidArgument || status.code() == StatusCode::kResourceExhausted ||
                 status.code() == StatusCode::kNotFound || status.code() == StatusCode::kUnauthenticated
             ? kExitBadInput
             : kExitFailure;
}


// Where a JSON operation runs: in this process, or on a drcd.
using OperationRunner = std::function<StatusOr<nlohmann::json>(const std::string& operation,
                                                                const nlohmann::json& request)>;

// `operation [FILE]`: reads the request, runs it with `run`, prints the answer.
int RunJsonCommand(const std::string& operation, const std::string& file, std::istream& input, std::ostream& output,
                   std::ostream& error, const OperationRunner& run) {
  std::string text;
  if (!file.empty() && file != "-") {
    std::ifstream stream(file, std::ios::binary);
    if (!stream) {
      error << "drc: cannot read " << file << "\n";
      return kExitBadInput;
    }
    text.assign(std::istreambuf_iterator<char>(stream), std::istreambuf_iterator<char>());
  } else {
    text.assign(std::istreambuf_iterator<char>(input), std::istreambuf_iterator<char>());
  }
  StatusOr<nlohmann::json> request = drc::ParseJson(text);
  if (!request.ok()) return Fail(error, request.status());
  StatusOr<nlohmann::json> response = run(operation, *request);
  if (!response.ok()) return Fail(error, response.status());
  output << response->dump(2) << "\n";
  return kExitOk;
}

}  // namespace

int RunDrcCommand(const std::vector<std::string>& arguments, std::istream& input, std::ostream& output,
                  std::ostream& error) {
  if (!arguments.empty() && arguments[0] == "experiment") {
    return RunExperimentCommand(std::vector<std::string>(arguments.begin() + 1, arguments.end()), output, error);
  }
  std::unique_ptr<DrcCommandLine> line = MakeDrcCommandLine();
  if (arguments.empty()) {
    error << line->app->help();
    return kExitBadInput;
  }
  StatusOr<CommandLineOutcome> parsed = ParseCommandLine(*line->app, arguments);
  const std::vector<CLI::App*> chosen = line->app->get_subcommands();
  if (!parsed.ok()) {
    const std::string& word = parsed.status().field();
    if (chosen.empty() && !word.empty() && word[0] != '-' && word != "command") {
      error << "drc: unknown command '" << word << "'\n" << line->app->help();
    } else {
      error << "drc: " << parsed.status().message() << "\n" << line->app->help();
    }
    return kExitBadInput;
  }
  if (*parsed == CommandLineOutcome::kShowHelp) {
    output << line->app->help();
    return kExitOk;
  }
  if (chosen.empty() || chosen[0]->get_name() == "experiment") {
    error << "drc: an operation is required\n" << line->app->help();
    return kExitBadInput;
  }
  const std::string operation = chosen[0]->get_name();
  if (!line->server.empty()) {
    const std::string url = line->server;
    return RunJsonCommand(operation, line->file, input, output, error,
                          [&url](const std::string& name, const nlohmann::json& request) {
                            return http_client::PostToServer(url, name, request);
                          });
  }
  return RunJsonCommand(operation, line->file, input, output, error,
                        [](const std::string& name, const nlohmann::json& request) {
                          operations::DrcService service;
                          return operations::RunJsonOperation(service, name, request);
                        });
}

}  // namespace drc::cli
