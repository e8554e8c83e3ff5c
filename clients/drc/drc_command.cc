#include "clients/drc/drc_command.h"

#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <sstream>

#include "api/json_codec.h"
#include "clients/drc/experiment_command.h"
#include "clients/http/server_client.h"
#include "operations/json_operations.h"

namespace drc::cli {
namespace {

constexpr const char* kUsage =
    "usage: drc [--server http://HOST:PORT] tighten|solve|scenario-count|mmd|radius [FILE]\n"
    "  Reads a request as JSON from FILE (or standard input) and prints the response JSON;\n"
    "  with --server a drcd computes it (bearer token from DRC_TOKEN).\n"
    "       drc experiment table1 [--json] [--seed S] [--lambda L]... [--runs R] [--steps T] ...\n"
    "  Runs the paper's closed-loop Table 1 and prints it beside the paper's numbers.\n"
    "       drc experiment small-samples [--json] [--count N]... ...\n"
    "  Scenario method against Kernel DRC with the Lemma 1 radius for small scenario counts.\n"
    "       drc experiment figures --out DIR ...\n"
    "  Writes the paper's Figure 2 and the appendix grids as CSV and PNG (gnuplot).\n";

int Fail(std::ostream& error, const Status& status) {
  error << "drc: " << status.ToString() << "\n";
  return status.code() == StatusCode::kInvalidArgument || status.code() == StatusCode::kResourceExhausted ||
                 status.code() == StatusCode::kNotFound
             ? kExitBadInput
             : kExitFailure;
}


// Where a JSON operation runs: in this process, or on a drcd.
using OperationRunner = std::function<StatusOr<nlohmann::json>(const std::string& operation,
                                                                const nlohmann::json& request)>;

// `operation [FILE]`: reads the request, runs it with `run`, prints the answer.
int RunJsonCommand(const std::vector<std::string>& arguments, std::istream& input, std::ostream& output,
                   std::ostream& error, const OperationRunner& run) {
  const std::string& operation = arguments[0];
  if (!operations::IsJsonOperation(operation)) {
    error << "drc: unknown command '" << operation << "'\n" << kUsage;
    return kExitBadInput;
  }
  if (arguments.size() > 2) {
    error << "drc: too many arguments\n" << kUsage;
    return kExitBadInput;
  }
  std::string text;
  if (arguments.size() == 2 && arguments[1] != "-") {
    std::ifstream file(arguments[1], std::ios::binary);
    if (!file) {
      error << "drc: cannot read " << arguments[1] << "\n";
      return kExitBadInput;
    }
    text.assign(std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>());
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
  if (arguments.empty() || arguments[0] == "--help" || arguments[0] == "-h") {
    (arguments.empty() ? error : output) << kUsage;
    return arguments.empty() ? kExitBadInput : kExitOk;
  }
  if (arguments[0] == "--server") {
    if (arguments.size() < 3) {
      error << "drc: --server needs a URL and an operation\n" << kUsage;
      return kExitBadInput;
    }
    const std::string& url = arguments[1];
    return RunJsonCommand(std::vector<std::string>(arguments.begin() + 2, arguments.end()), input, output, error,
                          [&url](const std::string& operation, const nlohmann::json& request) {
                            return http_client::PostToServer(url, operation, request);
                          });
  }
  const std::string& operation = arguments[0];
  if (operation == "experiment") {
    return RunExperimentCommand(std::vector<std::string>(arguments.begin() + 1, arguments.end()), output, error);
  }
  return RunJsonCommand(arguments, input, output, error,
                        [](const std::string& name, const nlohmann::json& request) {
                          operations::DrcService service;
                          return operations::RunJsonOperation(service, name, request);
                        });
}

}  // namespace drc::cli
