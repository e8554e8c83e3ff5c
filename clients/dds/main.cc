// drc-dds: a DDS control client that plays the plant, and a DDS tightening
// client. Read this file first if you come from ROS 2: the loop below is a
// node that publishes its state on drc_state and waits for its action on
// drc_control (api/drc.idl), with a deadline per step.
//
//   drc-dds plant --controller FILE --server http://127.0.0.1:8080 [--steps 30] [--runs 1]
//                 [--lambda 0.1] [--seed 1] [--domain 0] [--dds-config XML|file://PATH]
//                 [--deadline-ms 10000] [--retry-ms 500] [--controller-id ID] [--first-seq 1]
//                 [--in-process]
//   drc-dds tighten FILE [--domain 0] [--dds-config ..] [--deadline-ms 10000]
//
// `plant` creates the controller of FILE (the body of POST /v1/controllers)
// over HTTP, or takes --controller-id, then runs the closed loop against a
// plant x+ = (A + lambda I) x + B u + w, w drawn from the controller's noise
// law with --seed, and prints satisfaction, cost and the round-trip
// latency percentiles as JSON. --in-process runs the same loop against the
// same controller built in this process: the DDS and in-process answers
// must agree exactly. Each run's measurements carry seq --first-seq, +1,
// ...; an answer "stale" (another participant published a newer seq for
// the controller, or drcd remembers an earlier run: an HTTP reset clears
// that) stops the loop with exit code 1 and both seqs on stderr. `tighten`
// sends FILE (a POST /v1/tighten body) as a TightenRequest and prints the
// reply as JSON.

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "api/controller_codec.h"
#include "api/json_codec.h"
#include "clients/dds/controller_backends.h"
#include "clients/dds/dds_control_client.h"
#include "clients/dds/plant_loop.h"
#include "clients/http/server_client.h"
#include "operations/controller_operations.h"
#include "common/percentile.h"

namespace {

using namespace drc;

struct Arguments {
  std::string command;
  std::string file;
  std::map<std::string, std::string> options;
  bool in_process = false;
};

int Fail(const Status& status) {
  std::cerr << "drc-dds: " << status.ToString() << "\n";
  return status.code() == StatusCode::kInvalidArgument ? 2 : 1;
}

StatusOr<Arguments> Parse(int argc, char** argv) {
  Arguments arguments;
  if (argc < 2) return Status::Invalid("command", "usage: drc-dds plant --controller FILE ... | drc-dds tighten FILE");
  arguments.command = argv[1];
  for (int i = 2; i < argc; ++i) {
    const std::string word = argv[i];
    if (word == "--in-process") {
      arguments.in_process = true;
    } else if (word.rfind("--", 0) == 0) {
      if (i + 1 >= argc) return Status::Invalid(word, word + " needs a value");
      arguments.options[word] = argv[++i];
    } else if (arguments.file.empty()) {
      arguments.file = word;
    } else {
      return Status::Invalid(word, "unexpected argument " + word);
    }
  }
  return arguments;
}

std::string Option(const Arguments& arguments, const std::string& name, const std::string& fallback) {
  auto found = arguments.options.find(name);
  return found == arguments.options.end() ? fallback : found->second;
}

StatusOr<double> Number(const Arguments& arguments, const std::string& name, double fallback) {
  const std::string text = Option(arguments, name, "");
  if (text.empty()) return fallback;
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (*end != '\0' || !std::isfinite(value)) return Status::Invalid(name, name + " must be a number, got '" + text + "'");
  return value;
}

// A seq is a 64-bit counter: a double would round the largest ones.
StatusOr<std::uint64_t> Seq(const Arguments& arguments, const std::string& name, std::uint64_t fallback) {
  const std::string text = Option(arguments, name, "");
  if (text.empty()) return fallback;
  if (text.find_first_not_of("0123456789") != std::string::npos || text.size() > 20) {
    return Status::Invalid(name, name + " must be an integer from 0 to 18446744073709551615, got '" + text + "'");
  }
  errno = 0;
  const unsigned long long value = std::strtoull(text.c_str(), nullptr, 10);
  if (errno == ERANGE) return Status::Invalid(name, name + " is above 18446744073709551615");
  return static_cast<std::uint64_t>(value);
}

// The DDS settings shared by both commands; a republish every 0 ms would
// flood the domain.
Status CheckRanges(double domain, double deadline_ms, double retry_ms) {
  if (domain < 0 || domain > 230 || domain != std::floor(domain)) {
    return Status::Invalid("--domain", "--domain must be an integer from 0 to 230");
  }
  if (deadline_ms < 1) return Status::Invalid("--deadline-ms", "--deadline-ms must be at least 1");
  if (retry_ms < 10) return Status::Invalid("--retry-ms", "--retry-ms must be at least 10");
  return Status();
}

StatusOr<nlohmann::json> ReadJson(const std::string& path, const std::string& flag) {
  std::ifstream in(path);
  if (!in) return Status::Invalid(flag, "cannot read " + path);
  std::stringstream text;
  text << in.rdbuf();
  return drc::ParseJson(text.str(), 64 << 20);
}


nlohmann::json Report(const dds_client::PlantLoopReport& report, const std::string& transport, const std::string& id) {
  nlohmann::json inputs = nlohmann::json::array();
  for (const ClosedLoopRun& run : report.runs) {
    std::vector<double> u(run.inputs.data(), run.inputs.data() + run.inputs.size());
    inputs.push_back(u);
  }
  nlohmann::json out = {{"transport", transport},
                        {"controller_id", id},
                        {"runs", report.result.runs},
                        {"steps", report.result.steps},
                        {"satisfaction", report.result.satisfaction},
                        {"standard_error", report.result.standard_error},
                        {"mean_cost", report.result.mean_cost},
                        {"failed_steps", report.result.failed_steps},
                        {"inputs", inputs}};
  if (transport == "dds") {
    out["round_trip_ms"] = {{"p50", Percentile(report.round_trip_ms, 0.5)},
                            {"p99", Percentile(report.round_trip_ms, 0.99)},
                            {"max", Percentile(report.round_trip_ms, 1.0)}};
    out["republished"] = report.republished;
  }
  return out;
}

int RunPlant(const Arguments& arguments) {
  // 1. The controller request, and from it the plant (same model, noise).
  StatusOr<nlohmann::json> body = ReadJson(Option(arguments, "--controller", ""), "--controller");
  if (!body.ok()) return Fail(body.status());
  StatusOr<api::ControllerCreateRequest> request = api::DecodeControllerCreateRequest(*body);
  if (!request.ok()) return Fail(request.status());
  StatusOr<double> lambda = Number(arguments, "--lambda", 0.1);
  StatusOr<double> steps = Number(arguments, "--steps", 30);
  StatusOr<double> runs = Number(arguments, "--runs", 1);
  StatusOr<double> seed = Number(arguments, "--seed", 1);
  StatusOr<double> domain = Number(arguments, "--domain", 0);
  StatusOr<double> deadline_ms = Number(arguments, "--deadline-ms", 10000);
  StatusOr<double> retry_ms = Number(arguments, "--retry-ms", 500);
  for (const StatusOr<double>* value : {&lambda, &steps, &runs, &seed, &domain, &deadline_ms, &retry_ms}) {
    if (!value->ok()) return Fail(value->status());
  }
  if (Status ranges = CheckRanges(*domain, *deadline_ms, *retry_ms); !ranges.ok()) return Fail(ranges);
  if (*steps < 1 || *runs < 1 || *seed < 0) return Fail(Status::Invalid("--steps", "--steps and --runs must be at least 1, --seed not negative"));
  StatusOr<std::uint64_t> first_seq = Seq(arguments, "--first-seq", 1);
  if (!first_seq.ok()) return Fail(first_seq.status());
  api::ExperimentCreateRequest experiment;
  experiment.controller = request->controller;
  experiment.plant.mismatch_lambda = *lambda;
  experiment.runs = static_cast<int>(*runs);
  experiment.steps = static_cast<int>(*steps);
  StatusOr<ClosedLoopSpec> plant = operations::BuildClosedLoopSpec(experiment);
  if (!plant.ok()) return Fail(plant.status());
  plant->seed = static_cast<std::uint64_t>(*seed);

  // 2. In process: the same controller here, for comparison.
  if (arguments.in_process) {
    StatusOr<std::unique_ptr<dds_client::InProcessController>> local = dds_client::InProcessController::Build(*request);
    if (!local.ok()) return Fail(local.status());
    StatusOr<dds_client::PlantLoopReport> report = dds_client::RunPlantLoop(*plant, **local);
    if (!report.ok()) return Fail(report.status());
    std::cout << Report(*report, "in_process", "").dump(2) << "\n";
    return 0;
  }

  // 3. Over DDS: create the controller over HTTP (or take its id), join
  // the domain, wait for drcd's subscription, then run the loop.
  const std::string server = Option(arguments, "--server", "http://127.0.0.1:8080");
  std::string id = Option(arguments, "--controller-id", "");
  if (id.empty()) {
    StatusOr<nlohmann::json> created = http_client::PostToServer(server, "controllers", *body, 120);
    if (!created.ok()) return Fail(created.status());
    if (!created->contains("id") || !(*created)["id"].is_string()) {
      return Fail(Status(StatusCode::kInternal, "drcd's answer to POST /v1/controllers has no id"));
    }
    id = (*created)["id"].get<std::string>();
  }
  StatusOr<std::unique_ptr<dds_client::DdsControlClient>> client =
      dds_client::DdsControlClient::Connect(static_cast<std::uint32_t>(*domain), Option(arguments, "--dds-config", ""));
  if (!client.ok()) return Fail(client.status());
  if (Status found = (*client)->WaitForServer(std::chrono::seconds(30)); !found.ok()) return Fail(found);
  dds_client::DdsController remote(**client, id, server, std::chrono::milliseconds(static_cast<long long>(*retry_ms)),
                                   std::chrono::milliseconds(static_cast<long long>(*deadline_ms)), *first_seq);
  StatusOr<dds_client::PlantLoopReport> report =
      dds_client::RunPlantLoop(*plant, remote, [](int run, int step) {
        std::cerr << "\rdrc-dds: run " << run + 1 << " step " << step + 1 << std::flush;
      });
  std::cerr << "\n";
  if (!report.ok()) return Fail(report.status());
  std::cout << Report(*report, "dds", id).dump(2) << "\n";
  return 0;
}

int RunTighten(const Arguments& arguments) {
  StatusOr<nlohmann::json> body = ReadJson(arguments.file, "FILE");
  if (!body.ok()) return Fail(body.status());
  StatusOr<api::TightenRequest> request = api::DecodeTightenRequest(*body);
  if (!request.ok()) return Fail(request.status());
  StatusOr<double> domain = Number(arguments, "--domain", 0);
  StatusOr<double> deadline_ms = Number(arguments, "--deadline-ms", 10000);
  if (!domain.ok()) return Fail(domain.status());
  if (!deadline_ms.ok()) return Fail(deadline_ms.status());
  if (Status ranges = CheckRanges(*domain, *deadline_ms, 1000); !ranges.ok()) return Fail(ranges);
  StatusOr<std::unique_ptr<dds_client::DdsControlClient>> client =
      dds_client::DdsControlClient::Connect(static_cast<std::uint32_t>(*domain), Option(arguments, "--dds-config", ""));
  if (!client.ok()) return Fail(client.status());
  if (Status found = (*client)->WaitForServer(std::chrono::seconds(30)); !found.ok()) return Fail(found);
  const std::string client_id = "drc-dds-" + std::to_string(getpid());
  StatusOr<api::dds::TightenReplyValues> reply =
      (*client)->Tighten(*request, client_id, 1, std::chrono::seconds(5),
                         std::chrono::milliseconds(static_cast<long long>(*deadline_ms)));
  if (!reply.ok()) return Fail(reply.status());
  nlohmann::json out = {{"status", reply->status},
                        {"epsilon", reply->epsilon},
                        {"scenario_count", reply->scenario_count},
                        {"scenario_values", reply->scenario_values},
                        {"regularizers", reply->regularizers},
                        {"robust_values", reply->robust_values},
                        {"satisfied", reply->satisfied}};
  if (reply->has_linear) out["b_tightened"] = reply->b_tightened;
  if (reply->status != "ok") out["error"] = {{"message", reply->error_message}, {"field", reply->error_field}};
  std::cout << out.dump(2) << "\n";
  return reply->status == "ok" ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  StatusOr<Arguments> arguments = Parse(argc, argv);
  if (!arguments.ok()) return Fail(arguments.status());
  if (arguments->command == "plant") return RunPlant(*arguments);
  if (arguments->command == "tighten") return RunTighten(*arguments);
  return Fail(Status::Invalid("command", "unknown command " + arguments->command + " (plant | tighten)"));
}
