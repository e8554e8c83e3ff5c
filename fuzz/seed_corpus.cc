#include "fuzz/seed_corpus.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "api/controller_codec.h"
#include "api/dds/idl_codec.h"
#include "api/json_codec.h"
#include "fuzz/expression_contract.h"
#include "fuzz/http_contract.h"
#include "fuzz/idl_codec_contract.h"
#include "operations/worker_message.h"
#include "server/pool/frame.h"

namespace drc::fuzz {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

struct Example {
  std::string name;  // file name without .json
  std::string text;
  json document;
};

StatusOr<std::vector<Example>> ReadExamples(const fs::path& directory) {
  std::vector<fs::path> paths;
  std::error_code error;
  for (const fs::directory_entry& entry : fs::directory_iterator(directory, error)) {
    if (entry.path().extension() == ".json") paths.push_back(entry.path());
  }
  if (error || paths.empty()) return Status(StatusCode::kNotFound, "no examples in " + directory.string());
  std::sort(paths.begin(), paths.end());
  std::vector<Example> examples;
  for (const fs::path& path : paths) {
    std::ifstream file(path, std::ios::binary);
    std::stringstream text;
    text << file.rdbuf();
    StatusOr<json> document = drc::ParseJson(text.str());
    if (!file || !document.ok()) return Status(StatusCode::kNotFound, "cannot read " + path.string());
    examples.push_back({path.stem().string(), text.str(), std::move(*document)});
  }
  return examples;
}

// Every object key and every string value under "expr" in `value`.
void CollectKeysAndExpressions(const json& value, std::set<std::string>* keys, std::set<std::string>* expressions) {
  if (value.is_object()) {
    for (const auto& [key, member] : value.items()) {
      keys->insert(key);
      if (key == "expr" && member.is_string()) expressions->insert(member.get<std::string>());
      CollectKeysAndExpressions(member, keys, expressions);
    }
  } else if (value.is_array()) {
    for (const json& element : value) CollectKeysAndExpressions(element, keys, expressions);
  }
}

// The route an example file is the body of ("tighten-kernel" -> tighten).
std::string RouteOf(const std::string& example) {
  static const std::map<std::string, std::string> kPrefixes = {
      {"tighten", "/v1/tighten"}, {"solve", "/v1/solve"}, {"scenario-count", "/v1/scenario-count"},
      {"mmd", "/v1/mmd"},         {"radius", "/v1/radius"}, {"controller", "/v1/controllers"},
      {"experiment", "/v1/experiments"}};
  for (const auto& [prefix, route] : kPrefixes) {
    if (example.rfind(prefix, 0) == 0) return route;
  }
  return "/v1/" + example;
}

SeedCorpus ExpressionSeeds(const std::vector<Example>& examples) {
  std::set<std::string> keys, expressions;
  for (const Example& example : examples) CollectKeysAndExpressions(example.document, &keys, &expressions);
  for (const char* text : {"x1^2 + sin(xi1)", "-x1^-2", "max(x1, xi2) / (1 - x2)", "pow(x1, 0.5) * log(xi1)",
                           "2^-1*pi", "abs(x1 - 1e-300) + tanh(x3)*cosh(xi3)", "min(x1, x1)", "((((x1))))",
                           "x1 * (2 + 3)", "atan(x2)/sqrt(x1)", "1e308*10", "x1^x2", "exp(exp(exp(x1)))",
                           ".5e-3*x4 - 0.e1", "sinh(x5) - tan(x6) * x7 + xi4 ^ xi5 / (xi6 - xi7)"}) {
    expressions.insert(text);
  }
  SeedCorpus corpus;
  for (const std::string& text : expressions) {
    corpus.inputs.push_back(ExpressionInput(7, 7, 0, text));
    corpus.inputs.push_back(ExpressionInput(2, 2, 3, text));
  }
  corpus.dictionary = {"exp(", "log(", "sqrt(", "abs(", "sin(", "cos(", "tan(", "tanh(", "sinh(", "cosh(",
                       "atan(", "pow(", "min(", "max(", "pi", "x1", "xi1", "x7", "xi7", "^-", "e+", "e-", ",", "1e308"};
  return corpus;
}

SeedCorpus JsonDecoderSeeds(const std::vector<Example>& examples) {
  SeedCorpus corpus;
  std::set<std::string> keys, expressions;
  for (const Example& example : examples) {
    corpus.inputs.push_back(example.text);
    CollectKeysAndExpressions(example.document, &keys, &expressions);
  }
  // The step and reset bodies, and the smallest answer of each response type.
  for (const json& body :
       {json{{"x", {10, 0}}}, json{{"initial_state", {0.5, -1}}}, api::Encode(api::TightenResponse{}),
        api::Encode(api::SolveResponse{}), api::Encode(api::ScenarioCountResponse{}), api::Encode(api::MmdResponse{}),
        api::Encode(api::RadiusResponse{}), api::Encode(api::ControllerView{}), api::Encode(api::ControllerList{}),
        api::Encode(api::StepResponse{}), api::Encode(api::ClosedLoopResultModel{}), api::Encode(api::ExperimentView{}),
        api::Encode(api::ExperimentList{}), api::Encode(api::ClosedLoopRunModel{})}) {
    corpus.inputs.push_back(body.dump());
  }
  for (const char* text : {"{}", "[]", "null", "42", "\"s\"", "{\"x\": [[[1]]]}", "{\"x\": [1e999]}",
                           "{\"x\": [1], \"x\": [2]}"}) {
    corpus.inputs.emplace_back(text);
  }
  for (const std::string& key : keys) corpus.dictionary.push_back("\"" + key + "\":");
  for (const char* token : {"true", "false", "null", "[[", "]]", "{}", "1e308", "-0", "5e-324"}) {
    corpus.dictionary.emplace_back(token);
  }
  return corpus;
}

StatusOr<SeedCorpus> IdlSeeds(const std::vector<Example>& examples) {
  SeedCorpus corpus;
  for (const Example& example : examples) {
    if (example.name.rfind("tighten", 0) != 0) continue;
    StatusOr<api::TightenRequest> request = api::DecodeTightenRequest(example.document);
    if (!request.ok()) return Status(StatusCode::kNotFound, example.name + ": " + request.status().ToString());
    StatusOr<api::dds::TightenRequestValues> values = api::dds::EncodeTightenRequest(*request, "seed-client", 1);
    if (values.ok()) corpus.inputs.push_back(IdlInput(*values));
  }
  api::dds::StateMeasurementValues measurement;
  measurement.controller_id = "70c8a1";
  measurement.seq = 7;
  measurement.x = {10, 0};
  corpus.inputs.push_back(IdlInput(measurement));
  measurement.seq = UINT64_MAX;
  measurement.x = {1e308, -5e-324};
  corpus.inputs.push_back(IdlInput(measurement));

  api::StepResponse step;
  step.step = 3;
  step.u = {-1.5711};
  step.v = {-1.2};
  step.status = "optimal";
  step.solve_time_ms = 2.5;
  step.iterations = 12;
  step.solver = "sqp";
  step.kkt_residual = 4e-9;
  corpus.inputs.push_back(IdlInput(api::dds::EncodeControlAction("70c8a1", 7, step)));
  corpus.inputs.push_back(
      IdlInput(api::dds::EncodeControlAction("70c8a1", 8, Status::Invalid("/x/1", "must be a finite number"))));

  api::TightenResponse tightening;
  tightening.epsilon = 0.1;
  tightening.scenario_count = 35;
  api::TightenPoint point;
  point.scenario_value = -4.2;
  point.regularizer = 0.3;
  point.robust_value = -3.9;
  point.satisfied = true;
  tightening.points = {point, point};
  tightening.linear = api::LinearTightening{{0, 1}, 2.66, std::nullopt};
  corpus.inputs.push_back(IdlInput(api::dds::EncodeTightenReply("seed-client", 1, tightening)));
  corpus.dictionary = {"linear", "expression", "scenario", "gradient", "kernel", "rkhs_norm"};
  return corpus;
}

std::string WithPrefix(const std::string& body) {
  std::string framed(4, '\0');
  for (int i = 0; i < 4; ++i) framed[i] = static_cast<char>((body.size() >> (8 * i)) & 0xFF);
  return framed + body;
}

SeedCorpus FrameSeeds(const std::vector<Example>& examples) {
  SeedCorpus corpus;
  pool::Frame hello;
  hello.kind = pool::FrameKind::kHello;
  corpus.inputs.push_back(pool::EncodeFrame(hello));
  for (const Example& example : examples) {
    pool::Frame job;
    job.kind = pool::FrameKind::kJob;
    job.job_id = 17;
    job.deadline_ns = 123456789;
    job.payload = json{{"op", example.name}, {"request", example.document}, {"deadline_ms", 10000}}.dump();
    corpus.inputs.push_back(pool::EncodeFrame(job));
    corpus.inputs.push_back(WithPrefix(pool::EncodeFrame(hello)) + WithPrefix(pool::EncodeFrame(job)));
  }
  pool::Frame reply;
  reply.kind = pool::FrameKind::kReply;
  reply.job_id = 17;
  reply.status = Status::Invalid("/x/1", "must be a finite number");
  reply.payload = "{}";
  corpus.inputs.push_back(pool::EncodeFrame(reply));
  corpus.inputs.push_back(WithPrefix(pool::EncodeFrame(reply)) + WithPrefix(pool::EncodeFrame(reply)).substr(0, 20));
  return corpus;
}

// Each example as a job's request with its numeric arrays moved into the
// binary part (as the step path sends plans and scenarios), and a reply.
SeedCorpus WorkerMessageSeeds(const std::vector<Example>& examples) {
  SeedCorpus corpus;
  for (const Example& example : examples) {
    operations::WorkerMessage message;
    message.body = {{"op", example.name}, {"request", example.document}, {"deadline_ms", 10000}};
    std::vector<double> values;
    for (const auto& [key, value] : example.document.items()) {
      if (!value.is_array() || value.empty() || !value[0].is_number()) continue;
      values.clear();
      for (const json& entry : value) values.push_back(entry.is_number() ? entry.get<double>() : 0.0);
      message.body[key] = operations::AppendNumbers(values, &message.numbers);
    }
    corpus.inputs.push_back(operations::EncodeWorkerMessage(message));
  }
  operations::WorkerMessage reply;
  reply.body = {{"cache_miss", true}};
  corpus.inputs.push_back(operations::EncodeWorkerMessage(reply));
  reply.body = {{"u", operations::AppendNumbers(std::vector<double>{-0.0, 1e308, 5e-324}, &reply.numbers)},
                {"status", "optimal"}};
  corpus.inputs.push_back(operations::EncodeWorkerMessage(reply));
  corpus.dictionary = {"\"offset\":", "\"count\":", std::string(1, '\0'), "\"state_digest\":", "\"cache_miss\":"};
  return corpus;
}

SeedCorpus HttpSeeds(const std::vector<Example>& examples) {
  SeedCorpus corpus;
  std::set<std::string> keys, expressions;
  for (const Example& example : examples) {
    corpus.inputs.push_back(HttpJsonInput("POST", RouteOf(example.name), example.text));
    CollectKeysAndExpressions(example.document, &keys, &expressions);
  }
  const std::string token_header = "authorization: Bearer " + std::string(kFuzzToken) + "\n";
  corpus.inputs.push_back(HttpJsonInput("POST", "/v1/controllers/70c8a1/step", "{\"x\": [10, 0]}"));
  corpus.inputs.push_back(HttpJsonInput("POST", "/v1/controllers/70c8a1/reset", "{\"initial_state\": [0, 0]}"));
  corpus.inputs.push_back(HttpJsonInput("POST", "/v1/tighten", "[]"));
  corpus.inputs.push_back(HttpJsonInput("POST", "/v1/tighten", "{\"constraint\": "));
  corpus.inputs.push_back(HttpJsonInput("POST", "/v1/tighten", std::string(kFuzzMaxBodyBytes + 1, ' ')));
  corpus.inputs.push_back(HttpJsonInput("PUT", "/v1/tighten", "{}"));
  corpus.inputs.push_back("GET /healthz\n\n");
  corpus.inputs.push_back("HEAD /readyz\nx-request-id: my-id.1\n\n");
  corpus.inputs.push_back("GET /v1/openapi.yaml\n" + token_header + "\n");
  corpus.inputs.push_back("GET /v1/openapi.yaml\nauthorization: Bearer wrong\n\n");
  corpus.inputs.push_back("TRACE /v1/tighten\n\n");
  corpus.inputs.push_back("DELETE /v1/controllers/c-1\n" + token_header + "x-request-id: bad id\n\n");
  corpus.inputs.push_back("GET /v1/experiments\n" + token_header + "\n");
  corpus.inputs.push_back("POST /v1/solve\n" + token_header + "content-type: text/plain\n\n{}");
  corpus.inputs.push_back(HttpJsonInput("POST", "/v1/mmd", "{}") + "\n--next--\nGET /nowhere\n\n\n--next--\n" +
                          "GET /metrics\n\n");
  for (const char* token : {"GET ", "POST ", "DELETE ", "HEAD ", "PUT ", "OPTIONS ", "/v1/tighten", "/v1/solve",
                            "/v1/scenario-count", "/v1/mmd", "/v1/radius", "/v1/controllers/", "/step", "/reset",
                            "/v1/experiments/", "/healthz", "/readyz", "/metrics", "/v1/openapi.yaml",
                            "authorization: Bearer ", "content-type: application/json", "x-request-id: ",
                            "\n--next--\n", "; charset=utf-8"}) {
    corpus.dictionary.emplace_back(token);
  }
  corpus.dictionary.emplace_back(kFuzzToken);
  for (const std::string& key : keys) corpus.dictionary.push_back("\"" + key + "\":");
  return corpus;
}

}  // namespace

StatusOr<SeedCorpus> BuildSeedCorpus(std::string_view target, const fs::path& examples_dir) {
  StatusOr<std::vector<Example>> examples = ReadExamples(examples_dir);
  if (!examples.ok()) return examples.status();
  if (target == "expression") return ExpressionSeeds(*examples);
  if (target == "json_decoders") return JsonDecoderSeeds(*examples);
  if (target == "idl_codec") return IdlSeeds(*examples);
  if (target == "frame") return FrameSeeds(*examples);
  if (target == "http_application") return HttpSeeds(*examples);
  if (target == "worker_message") return WorkerMessageSeeds(*examples);
  return Status::Invalid("", "unknown fuzz target '" + std::string(target) + "'");
}

std::string DictionaryText(const std::vector<std::string>& tokens) {
  std::string text;
  for (const std::string& token : tokens) {
    text += '"';
    for (char c : token) {
      const auto byte = static_cast<unsigned char>(c);
      if (c == '\\' || c == '"') {
        text += '\\';
        text += c;
      } else if (byte < 0x20 || byte >= 0x7F) {
        char escaped[8];
        std::snprintf(escaped, sizeof escaped, "\\x%02X", byte);
        text += escaped;
      } else {
        text += c;
      }
    }
    text += "\"\n";
  }
  return text;
}

}  // namespace drc::fuzz
