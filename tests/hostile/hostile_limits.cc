#include "tests/hostile/hostile_limits.h"

#include <set>
#include <sstream>

#include "tests/hostile/hostile_checks.h"
#include "tests/hostile/hostile_mutations.h"

namespace drc::hostile {
namespace {

using json = nlohmann::json;

const json& Find(const std::vector<ExampleRequest>& examples, const std::string& name) {
  for (const ExampleRequest& example : examples) {
    if (example.name == name) return example.body;
  }
  static const json kEmpty = json::object();
  return kEmpty;
}

json Identity(int size, double scale) {
  json matrix = json::array();
  for (int i = 0; i < size; ++i) {
    json row = json::array();
    for (int j = 0; j < size; ++j) row.push_back(i == j ? scale : 0.0);
    matrix.push_back(row);
  }
  return matrix;
}

// `check`, and the problem's field must be one of `fields`.
Check FieldOneOf(std::set<std::string> fields, Check check) {
  return [fields = std::move(fields), check = std::move(check)](const RawResponse& response) -> Status {
    DRC_RETURN_IF_ERROR(check(response));
    const json body = ParseBody(response);
    if (!body.is_object() || !body.contains("field") || !body["field"].is_string() ||
        fields.count(body["field"].get<std::string>()) == 0) {
      std::string wanted;
      for (const std::string& field : fields) wanted += (wanted.empty() ? "" : ", ") + field;
      return Broken("expected the field to be one of " + wanted + ": " + response.body.substr(0, 300));
    }
    return Status();
  };
}

}  // namespace

void AddLimitCases(const CaseContext& context, const std::vector<ExampleRequest>& examples,
                   std::vector<HostileCase>* cases) {
  auto add = [&](std::string name, const std::string& route, const std::string& body, Check check) {
    cases->push_back({std::move(name), "limit", JsonPost(route, body), std::move(check)});
  };
  auto field_error = [](const std::string& pointer, std::vector<int> statuses = {422}) {
    return ExpectProblem(std::move(statuses), FieldRule::kUnder, pointer);
  };
  const std::string step = "/v1/controllers/" + context.controller_id + "/step";
  const json& kernel = Find(examples, "tighten-kernel");
  const json& linear = Find(examples, "tighten-linear");
  const json& pexp = Find(examples, "controller-pexp");
  const json& experiment = Find(examples, "experiment-small");
  const json& radius = Find(examples, "radius");

  // Nesting at the parser's bound (128 levels: the object and 127
  // arrays) is a type error at /x; one more level is refused by the parser.
  add("step x nested to depth 128", step, R"({"x": )" + std::string(127, '[') + std::string(127, ']') + "}",
      field_error("/x", {400, 422}));
  add("step x nested to depth 129", step, R"({"x": )" + std::string(128, '[') + std::string(128, ']') + "}",
      field_error("/x", {400}));
  add("step x of 1 number", step, R"({"x": [10]})", field_error("/x"));
  add("step x of 65 numbers", step, json{{"x", std::vector<double>(65, 1.0)}}.dump(), field_error("/x"));
  add("step x of huge numbers", step, R"({"x": [1e308, -1e308]})", SuccessOr(field_error("/x")));

  // Body size at and one past --max-body-bytes: a valid radius request
  // padded with spaces (insignificant whitespace), then one byte more.
  std::string at_limit = radius.dump();
  at_limit.resize(context.max_body_bytes, ' ');
  add("body of exactly max-body-bytes", "/v1/radius", at_limit, Within(10.0, ExpectSuccess()));
  add("body of max-body-bytes + 1", "/v1/radius", at_limit + " ",
      Within(10.0, ExpectProblem({413}, FieldRule::kAny)));
  {
    std::ostringstream chunked;
    const std::string piece(1 << 16, ' ');
    const size_t pieces = context.max_body_bytes / piece.size() + 2;
    chunked << "{\"n\": 34, \"alpha\": 0.05, \"kernel_bound\": 1";
    std::string head = chunked.str();
    chunked.str("");
    chunked << std::hex << head.size() << "\r\n" << head << "\r\n";
    for (size_t i = 0; i < pieces; ++i) chunked << std::hex << piece.size() << "\r\n" << piece << "\r\n";
    chunked << "1\r\n}\r\n0\r\n\r\n";
    cases->push_back({"chunked body past max-body-bytes", "limit",
                      BuildRequest("POST", "/v1/radius",
                                   {"Content-Type: application/json", "Transfer-Encoding: chunked"}, chunked.str(),
                                   false),
                      Within(10.0, ExpectProblem({413}, FieldRule::kAny))});
  }

  // A body just under the limit holding ~2 million one-column
  // scenario rows for Kernel DRC (whose working set grows with N^2): refused
  // at /scenarios, quickly, or answered; never a 5xx (the RSS is checked by
  // the runner around this case).
  {
    json request = kernel;
    request["constraint"]["expr"] = "-5 + exp(0.1*(x1 + xi1)) - x2";
    request["scenarios"] = "@rows@";
    std::string text = request.dump();
    const size_t at = text.find("\"@rows@\"");
    std::string rows = "[[0]";
    const size_t room = context.max_body_bytes - (text.size() - 8) - 1;
    rows.reserve(room);
    while (rows.size() + 4 + 1 <= room) rows += ",[0]";
    rows += "]";
    text.replace(at, 8, rows);
    add("tighten kernel with ~2e6 one-column scenarios (8 MB)", "/v1/tighten", text,
        Within(12.0, SuccessOr(field_error("/scenarios", {413, 422}))));
  }

  // Controllers: horizon and scenario count at and past their bounds.
  auto controller = [&](const std::string& name, auto edit, Check check) {
    json request = pexp;
    edit(request);
    add("controller " + name, "/v1/controllers", request.dump(), std::move(check));
  };
  controller("horizon 200 (the bound)", [](json& r) { r["horizon"] = 200; }, ExpectSuccess());
  controller("horizon 201", [](json& r) { r["horizon"] = 201; }, ExpectProblem({422}, FieldRule::kExact, "/horizon"));
  controller("scenarios.count 0", [](json& r) { r["scenarios"] = {{"count", 0}}; },
             ExpectProblem({422}, FieldRule::kExact, "/scenarios/count"));
  controller("scenarios.count 100000 (the bound)", [](json& r) { r["scenarios"] = {{"count", 100000}}; },
             SuccessOr(FieldOneOf({"/scenarios/count"}, ExpectProblem({422}, FieldRule::kAny))));
  controller("scenarios.count 100001", [](json& r) { r["scenarios"] = {{"count", 100001}}; },
             ExpectProblem({422}, FieldRule::kExact, "/scenarios/count"));
  // A problem too large for the solver: refused by the size estimate before
  // it runs, naming the field.
  controller("scenarios.count 62000, horizon 200",
             [](json& r) {
               r["scenarios"] = {{"count", 62000}};
               r["horizon"] = 200;
             },
             Within(5.0, FieldOneOf({"/scenarios/count", "/horizon"}, ExpectProblem({422}, FieldRule::kAny))));
  controller("64 states, horizon 200, 1000 scenarios",
             [](json& r) {
               json B = json::array();
               for (int i = 0; i < 64; ++i) B.push_back({i == 63 ? 1.0 : 0.0});
               r["system"] = {{"A", Identity(64, 0.9)}, {"B", B}};
               r["cost"] = {{"Q", Identity(64, 1.0)}, {"R", {{1.0}}}};
               r["noise"] = {{"covariance", Identity(64, 0.1)}};
               r["initial_state"] = std::vector<double>(64, 0.0);
               std::vector<double> a(64, 0.0);
               a[1] = 1.0;
               r["constraints"] = {{{"constraint", {{"type", "linear"}, {"a", a}, {"b", 3}}},
                                    {"method", {{"name", "gradient"}, {"epsilon", 0.1}}}}};
               r["scenarios"] = {{"count", 1000}};
               r["horizon"] = 200;
             },
             Within(5.0, FieldOneOf({"/scenarios/count", "/horizon", "/system/A"},
                                    ExpectProblem({422}, FieldRule::kAny))));
  // An indefinite covariance is refused even when error samples are given.
  controller("indefinite noise.covariance with error_samples",
             [](json& r) {
               r["noise"] = {{"covariance", {{1, 2}, {2, 1}}}};
               r["scenarios"] = {{"error_samples", {{0.1, 0.0}, {0.0, 0.1}, {-0.1, 0.05}}}};
             },
             field_error("/noise/covariance"));
  // Dimensions that disagree: B has one column, R and the input bounds two:
  // B is wrong.
  controller("B with too few columns",
             [](json& r) {
               r["cost"]["R"] = {{1, 0}, {0, 1}};
               r["input_bounds"] = {{"lower", {-10, -10}}, {"upper", {10, 10}}};
             },
             field_error("/system/B"));
  controller("error_samples of 3 columns for 2 states",
             [](json& r) { r["scenarios"] = {{"error_samples", {{0.1, 0.0, 0.0}, {0.0, 0.1, 0.0}}}}; },
             field_error("/scenarios/error_samples"));

  // Experiments: the per-token quota of runs, and every field validated at
  // submission (not when a run starts).
  auto experiment_case = [&](const std::string& name, auto edit, Check check) {
    json request = experiment;
    edit(request);
    add("experiment " + name, "/v1/experiments", request.dump(), std::move(check));
  };
  experiment_case("runs 2147483647", [](json& r) { r["runs"] = 2147483647; },
                  ExpectProblem({422, 429}, FieldRule::kExact, "/runs"));
  experiment_case("runs 100001 (past --max-experiment-runs)", [](json& r) { r["runs"] = 100001; },
                  ExpectProblem({422, 429}, FieldRule::kExact, "/runs"));
  experiment_case("runs 0", [](json& r) { r["runs"] = 0; }, ExpectProblem({422}, FieldRule::kExact, "/runs"));
  experiment_case("steps + horizon = 100000 (the bound)", [](json& r) { r["steps"] = 99990; }, ExpectSuccess());
  experiment_case("steps + horizon = 100001", [](json& r) { r["steps"] = 99991; },
                  ExpectProblem({422}, FieldRule::kExact, "/steps"));
  experiment_case("plant.B [[1,2,3]]", [](json& r) { r["plant"]["B"] = {{1, 2, 3}}; }, field_error("/plant/B"));
  experiment_case("plant.noise indefinite", [](json& r) { r["plant"]["noise"] = {{"covariance", {{1, 2}, {2, 1}}}}; },
                  field_error("/plant/noise"));

  // Extreme kernel parameters, numbers that cannot be answered finitely and
  // mismatched dimensions on the tightening and radius routes.
  auto tighten = [&](const std::string& name, const json& base, auto edit, Check check) {
    json request = base;
    edit(request);
    add("tighten " + name, "/v1/tighten", request.dump(), std::move(check));
  };
  tighten("kernel grid.margin 1e300", kernel, [](json& r) { r["method"]["grid"]["margin"] = 1e300; },
          SuccessOr(field_error("/method/grid/margin")));
  tighten("kernel bandwidth 1e-300", kernel, [](json& r) { r["method"]["bandwidth"] = 1e-300; },
          SuccessOr(field_error("/method/bandwidth")));
  tighten("kernel epsilon 1e308", kernel, [](json& r) { r["method"]["epsilon"] = 1e308; },
          SuccessOr(field_error("/method/epsilon")));
  tighten("linear a = [1e300, 1]", linear, [](json& r) { r["constraint"]["a"] = {1e300, 1}; },
          SuccessOr(field_error("/constraint/a")));
  tighten("3 scenario columns for xi1, xi2", kernel,
          [](json& r) {
            for (json& row : r["scenarios"]) row.push_back(0.0);
          },
          field_error("/scenarios"));
  // Either side of this mismatch may be named: the expression uses xi2.
  tighten("1 scenario column for xi1, xi2", kernel,
          [](json& r) {
            for (json& row : r["scenarios"]) row.erase(1);
          },
          FieldOneOf({"/scenarios", "/scenarios/0", "/constraint/expr"}, ExpectProblem({422}, FieldRule::kAny)));
  // Not in the issue: an unused x3 may be accepted; if refused, at /points.
  tighten("point of 3 coordinates for x1, x2", kernel, [](json& r) { r["points"] = {{10, 2, 0}}; },
          SuccessOr(field_error("/points")));
  tighten("ragged scenarios", kernel, [](json& r) { r["scenarios"][3].push_back(0.0); }, field_error("/scenarios"));
  tighten("grid.points_per_dim 1000000", kernel, [](json& r) { r["method"]["grid"]["points_per_dim"] = 1000000; },
          Within(5.0, SuccessOr(field_error("/method/grid/points_per_dim"))));
  {
    json request = radius;
    request["alpha"] = 5e-324;
    add("radius alpha 5e-324", "/v1/radius", request.dump(), SuccessOr(field_error("/alpha")));
    request = radius;
    request["n"] = 2147483647;
    add("radius n 2^31-1", "/v1/radius", request.dump(), SuccessOr(field_error("/n")));
  }
  // The bootstrap's work, resamples * rows^2, is bounded (2e9): the largest
  // B over the most rows would cost 2.5e12 multiply-adds and is refused at
  // once, not after minutes of a worker.
  {
    json request = Find(examples, "radius-bootstrap");
    request["samples"] = json::array();
    for (int i = 0; i < 5000; ++i) request["samples"].push_back({0.001 * i});
    request["resamples"] = 100000;
    add("radius bootstrap of 100000 resamples over 5000 rows", "/v1/radius", request.dump(),
        Within(5.0, ExpectProblem({422}, FieldRule::kExact, "/resamples")));
  }
}

}  // namespace drc::hostile
