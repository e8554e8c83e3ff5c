// drc-dds: a DDS control client that plays the plant, and a DDS tightening
// client. Read this file first if you come from ROS 2: the loop below is a
// node that publishes its state on drc_state and waits for its action on
// drc_control (api/drc.idl), with a deadline per step.
//
//   drc-dds plant --controller FILE --server http://127.0.0.1:8080 [--steps 30] [--runs 1]
//                 [--lambda 0.1] [--seed 1] [--dds-domain 0] [--dds-config XML|file://PATH]
//                 [--deadline-ms 10000] [--retry-ms 500] [--controller-id ID] [--first-seq 1]
//                 [--dds-naming dds|ros2] [--in-process] [--keep-controllers]
//   drc-dds tighten FILE [--dds-domain 0] [--dds-config ..] [--dds-naming dds|ros2] [--deadline-ms 10000]
//   drc-dds --help, drc-dds plant --help, drc-dds tighten --help
//
// The DDS flags are drcd's names for the same settings (--dds-domain,
// --dds-config, --dds-naming), so one domain number is spelled the same on
// both sides. --dds-naming ros2 uses the topics and types a ROS 2 node sees
// (rt/drc_state, drc::msg::dds_::StateMeasurement_; clients/ros2/drc).
//
// `plant` creates the controller of FILE (the body of POST /v1/controllers)
// over HTTP and deletes it again when it ends, however it ends, unless
// --keep-controllers; or it takes --controller-id (which it never deletes),
// then runs the closed loop against a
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
#include <memory>
#include <optional>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/controller_codec.h"
#include "api/json_codec.h"
#include "clients/dds/controller_backends.h"
#include "clients/dds/dds_control_client.h"
#include "clients/dds/plant_loop.h"
#include "clients/http/server_client.h"
#include "common/command_line.h"
#include "common/percentile.h"
#include "operations/controller_operations.h"

namespace {

using namespace drc;

struct Arguments {
  std::string command;
  std::string file;
  std::map<std::string, std::string> options;  ///< the value flags given, by name
  bool in_process = false;
  bool keep_controllers = false;
};

int Fail(const Status& status) {
  std::cerr << "drc-dds: " << status.ToString() << "\n";
  return status.code() == StatusCode::kInvalidArgument ? 2 : 1;
}

// drc-dds's command line (CLI11, see common/command_line.h). The value
// flags are bound as text, by name; Number and Seq convert them.
struct CommandLine {
  std::unique_ptr<CLI::App> app;
  CLI::App* plant = nullptr;
  CLI::App* tighten = nullptr;
  std::map<std::string, std::string> texts;
  Arguments arguments;
};

void AddValueFlag(CommandLine& line, CLI::App* command, const std::string& flag, const std::string& value_name,
                  const std::string& help) {
  command->add_option(flag, line.texts[flag], help)->type_name(value_name);
}

// The DDS settings both commands take, named as drcd names them; the old
// --domain is kept only to say so.
void AddDdsFlags(CommandLine& line, CLI::App* command) {
  AddValueFlag(line, command, "--dds-domain", "N", "DDS domain of the drcd (its --dds-domain), 0..230; default 0");
  AddValueFlag(line, command, "--dds-config", "CONFIG",
               "Cyclone XML or file:// URIs (drcd's --dds-config); default: loopback only");
  AddValueFlag(line, command, "--dds-naming", "dds|ros2",
               "the topics' names and types (drcd's --dds-naming): dds (drc_state ...) or ros2 (rt/drc_state ...); "
               "default dds");
  AddValueFlag(line, command, "--deadline-ms", "MS", "how long to wait for each answer; default 10000");
  command->add_option("--domain", line.texts["--domain"], "renamed --dds-domain")->group("");
}

std::unique_ptr<CommandLine> MakeDdsCommandLine() {
  auto line = std::make_unique<CommandLine>();
  line->app = MakeCommandLine("drc-dds", "drc-dds: a plant and a tightening client of drcd's DDS endpoint.");
  line->app->require_subcommand(0, 1);
  CLI::App* plant = line->plant = line->app->add_subcommand(
      "plant", "Runs the closed loop of a controller on drcd over DDS (or in this process) and prints its report.");
  AddValueFlag(*line, plant, "--controller", "FILE", "the controller, a POST /v1/controllers body (required)");
  AddValueFlag(*line, plant, "--server", "URL", "drcd's HTTP address; default http://127.0.0.1:8080");
  AddValueFlag(*line, plant, "--steps", "T", "closed-loop steps per run; default 30");
  AddValueFlag(*line, plant, "--runs", "R", "closed-loop runs; default 1");
  AddValueFlag(*line, plant, "--lambda", "L", "the plant's model mismatch A + lambda I; default 0.1");
  AddValueFlag(*line, plant, "--seed", "S", "the seed of the plant's noise; default 1");
  AddValueFlag(*line, plant, "--retry-ms", "MS", "republish a measurement unanswered this long; default 500");
  AddValueFlag(*line, plant, "--controller-id", "ID", "step this existing controller instead of creating one");
  AddValueFlag(*line, plant, "--first-seq", "SEQ", "the seq of each run's first measurement; default 1");
  AddDdsFlags(*line, plant);
  plant->add_flag("--in-process", line->arguments.in_process,
                  "run the same controller in this process instead of on drcd");
  plant->add_flag("--keep-controllers", line->arguments.keep_controllers,
                  "leave the controller this run created on drcd (default: delete it at the end)");
  CLI::App* tighten = line->tighten = line->app->add_subcommand(
      "tighten", "Sends a POST /v1/tighten body as a DDS TightenRequest and prints the reply as JSON.");
  tighten->add_option("FILE", line->arguments.file, "the request, a POST /v1/tighten body")->required();
  AddDdsFlags(*line, tighten);
  return line;
}

StatusOr<Arguments> Parse(CommandLine& line, const std::vector<std::string>& words) {
  if (!words.empty() && words[0] != "plant" && words[0] != "tighten" && words[0].rfind("-", 0) != 0) {
    return Status::Invalid("command", "unknown command " + words[0] + " (plant | tighten; see --help)");
  }
  StatusOr<CommandLineOutcome> parsed = ParseCommandLine(*line.app, words);
  if (!parsed.ok()) return parsed.status();
  Arguments arguments = line.arguments;
  if (*parsed == CommandLineOutcome::kShowHelp) {
    arguments.command = "--help";
    return arguments;
  }
  CLI::App* command = line.plant->parsed() ? line.plant : line.tighten->parsed() ? line.tighten : nullptr;
  if (command == nullptr) return Status::Invalid("command", "a command is required: plant or tighten (see --help)");
  arguments.command = command->get_name();
  if (command->count("--domain") > 0) {
    return Status::Invalid("--domain", "--domain is now --dds-domain, the name drcd gives the same setting");
  }
  for (const auto& [flag, text] : line.texts) {
    if (command->get_option_no_throw(flag) != nullptr && command->count(flag) > 0) arguments.options[flag] = text;
  }
  if (arguments.command == "plant" && arguments.options.count("--controller") == 0) {
    return Status::Invalid("--controller", "--controller FILE is required");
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
    return Status::Invalid("--dds-domain", "--dds-domain must be an integer from 0 to 230");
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
  // Each run's realized states x(0..T), a row each: what a test replays to
  // step the same controller elsewhere and compare the inputs.
  nlohmann::json states = nlohmann::json::array();
  for (const ClosedLoopRun& run : report.runs) {
    std::vector<double> u(run.inputs.data(), run.inputs.data() + run.inputs.size());
    inputs.push_back(u);
    nlohmann::json rows = nlohmann::json::array();
    for (Eigen::Index k = 0; k < run.states.rows(); ++k) {
      std::vector<double> x(static_cast<std::size_t>(run.states.cols()));
      for (Eigen::Index i = 0; i < run.states.cols(); ++i) x[static_cast<std::size_t>(i)] = run.states(k, i);
      rows.push_back(x);
    }
    states.push_back(rows);
  }
  nlohmann::json out = {{"transport", transport},
                        {"controller_id", id},
                        {"runs", report.result.runs},
                        {"steps", report.result.steps},
                        {"satisfaction", report.result.satisfaction},
                        {"standard_error", report.result.standard_error},
                        {"mean_cost", report.result.mean_cost},
                        {"failed_steps", report.result.failed_steps},
                        {"inputs", inputs},
                        {"states", states}};
  if (transport == "dds") {
    out["round_trip_ms"] = {{"p50", Percentile(report.round_trip_ms, 0.5)},
                            {"p99", Percentile(report.round_trip_ms, 0.99)},
                            {"max", Percentile(report.round_trip_ms, 1.0)}};
    out["republished"] = report.republished;
  }
  return out;
}

// A controller this run created on drcd, deleted there when the run ends,
// on success or failure, so that a plant leaves nothing in drcd's store or
// in its token's controller quota. A failed delete is reported, not fatal.
class CreatedController {
 public:
  CreatedController(std::string server, std::string id) : server_(std::move(server)), id_(std::move(id)) {}
  CreatedController(const CreatedController&) = delete;
  CreatedController& operator=(const CreatedController&) = delete;
  ~CreatedController() {
    const Status deleted = http_client::DeleteOnServer(server_, "controllers/" + id_);
    if (!deleted.ok()) std::cerr << "drc-dds: controller " << id_ << " not deleted: " << deleted.ToString() << "\n";
  }

 private:
  std::string server_;
  std::string id_;
};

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
  StatusOr<double> domain = Number(arguments, "--dds-domain", 0);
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
  std::optional<CreatedController> created_here;
  if (id.empty()) {
    StatusOr<nlohmann::json> created = http_client::PostToServer(server, "controllers", *body, 120);
    if (!created.ok()) return Fail(created.status());
    if (!created->contains("id") || !(*created)["id"].is_string()) {
      return Fail(Status(StatusCode::kInternal, "drcd's answer to POST /v1/controllers has no id"));
    }
    id = (*created)["id"].get<std::string>();
    if (!arguments.keep_controllers) created_here.emplace(server, id);
  }
  StatusOr<api::dds::DdsNaming> naming = api::dds::ParseDdsNaming(Option(arguments, "--dds-naming", "dds"), "--dds-naming");
  if (!naming.ok()) return Fail(naming.status());
  StatusOr<std::unique_ptr<dds_client::DdsControlClient>> client = dds_client::DdsControlClient::Connect(
      static_cast<std::uint32_t>(*domain), Option(arguments, "--dds-config", ""), *naming);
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
  StatusOr<double> domain = Number(arguments, "--dds-domain", 0);
  StatusOr<double> deadline_ms = Number(arguments, "--deadline-ms", 10000);
  if (!domain.ok()) return Fail(domain.status());
  if (!deadline_ms.ok()) return Fail(deadline_ms.status());
  if (Status ranges = CheckRanges(*domain, *deadline_ms, 1000); !ranges.ok()) return Fail(ranges);
  StatusOr<api::dds::DdsNaming> naming = api::dds::ParseDdsNaming(Option(arguments, "--dds-naming", "dds"), "--dds-naming");
  if (!naming.ok()) return Fail(naming.status());
  StatusOr<std::unique_ptr<dds_client::DdsControlClient>> client = dds_client::DdsControlClient::Connect(
      static_cast<std::uint32_t>(*domain), Option(arguments, "--dds-config", ""), *naming);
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
  std::unique_ptr<CommandLine> line = MakeDdsCommandLine();
  StatusOr<Arguments> arguments = Parse(*line, std::vector<std::string>(argv + 1, argv + argc));
  if (!arguments.ok()) return Fail(arguments.status());
  if (arguments->command == "--help") {
    std::cout << line->app->help();
    return 0;
  }
  if (arguments->command == "plant") return RunPlant(*arguments);
  return RunTighten(*arguments);
}
