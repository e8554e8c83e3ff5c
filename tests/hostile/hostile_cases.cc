#include "tests/hostile/hostile_cases.h"

#include <fstream>
#include <memory>
#include <set>
#include <sstream>

#include "tests/hostile/hostile_checks.h"
#include "tests/hostile/hostile_limits.h"
#include "tests/hostile/hostile_mutations.h"

namespace drc::hostile {
namespace {

using json = nlohmann::json;

constexpr const char* kDeadlineField = "/headers/drc-deadline-ms";
constexpr const char* kIdempotencyField = "/headers/idempotency-key";

// The routes that take a JSON body, with a valid body for each.
struct JsonRoute {
  std::string route;
  std::string valid_body;
};

std::string Nested(int depth) { return std::string(depth, '[') + std::string(depth, ']'); }

void AddNonObjectCases(const std::vector<JsonRoute>& routes, std::vector<HostileCase>* cases) {
  // Valid JSON that is not an object, and nesting at the parser's bound of
  // 128 levels and one past it.
  for (const JsonRoute& route : routes) {
    const std::vector<std::string> bodies = {"null", "42", "\"s\"", "[]", "true", "{}x", "", "[1,]", "\xff\xfe"};
    for (const std::string& body : bodies) {
      Check check = body == "{}x" || body.empty() || body == "[1,]" || body == "\xff\xfe"
                        ? ExpectProblem({400}, FieldRule::kExact, "")
                        : ExpectProblem({400, 422}, FieldRule::kExact, "");
      const std::string label = body.empty() ? std::string("(empty)") : body;
      cases->push_back({route.route + " body " + label, "non-object",
                        JsonPost(route.route, body), std::move(check)});
    }
    cases->push_back({route.route + " body nested 128 deep", "non-object", JsonPost(route.route, Nested(128)),
                      ExpectProblem({400, 422}, FieldRule::kExact, "")});
    cases->push_back({route.route + " body nested 129 deep", "non-object", JsonPost(route.route, Nested(129)),
                      ExpectProblem({400}, FieldRule::kUnder, "")});
  }
}

void AddHeaderCases(const CaseContext& context, const std::string& radius, const std::string& step_route,
                    const std::string& reset_route, std::vector<HostileCase>* cases) {
  const std::string max = std::to_string(context.max_deadline_ms);
  const std::string over = std::to_string(context.max_deadline_ms + 1);
  cases->push_back({"Drc-Deadline-Ms: " + max + " (the cap)", "header",
                    JsonPost("/v1/radius", radius, {"Drc-Deadline-Ms: " + max}), ExpectSuccess()});
  // An empty value may be dropped as absent on the way (then the default applies).
  cases->push_back({"Drc-Deadline-Ms: ''", "header", JsonPost("/v1/radius", radius, {"Drc-Deadline-Ms: "}),
                    SuccessOr(ExpectProblem({422}, FieldRule::kExact, kDeadlineField))});
  for (const std::string& value : {over, std::string("3600000"), std::string("0"), std::string("-1"),
                                   std::string("abc"), std::string("1e3"), std::string("10 s"),
                                   std::string("99999999999999999999")}) {
    cases->push_back({"Drc-Deadline-Ms: '" + value + "'", "header",
                      JsonPost("/v1/radius", radius, {"Drc-Deadline-Ms: " + value}),
                      ExpectProblem({422}, FieldRule::kExact, kDeadlineField)});
  }
  cases->push_back({"Drc-Deadline-Ms: 1", "header", JsonPost("/v1/radius", radius, {"Drc-Deadline-Ms: 1"}),
                    SuccessOr(ExpectProblem({504}, FieldRule::kAny))});

  // Content-Type.
  cases->push_back({"no Content-Type", "header", BuildRequest("POST", "/v1/radius", {}, radius),
                    ExpectProblem({415}, FieldRule::kAny)});
  cases->push_back({"Content-Type: text/plain", "header",
                    BuildRequest("POST", "/v1/radius", {"Content-Type: text/plain"}, radius),
                    ExpectProblem({415}, FieldRule::kAny)});
  cases->push_back({"Content-Type: application/jsonx", "header",
                    BuildRequest("POST", "/v1/radius", {"Content-Type: application/jsonx"}, radius),
                    ExpectProblem({415}, FieldRule::kAny)});
  cases->push_back({"Content-Type with charset", "header",
                    BuildRequest("POST", "/v1/radius", {"Content-Type: application/json; charset=utf-8"}, radius),
                    ExpectSuccess()});
  cases->push_back({"X-Request-Id of 1000 bytes", "header",
                    JsonPost("/v1/radius", radius, {"X-Request-Id: " + std::string(1000, 'a')}),
                    [](const RawResponse& response) -> Status {
                      DRC_RETURN_IF_ERROR(CheckSuccess(response));
                      if (response.Header("X-Request-Id").value_or("").size() > 64) {
                        return Broken("the long id was echoed");
                      }
                      return Status();
                    }});

  // Idempotency-Key on a step (defaults.md): bad keys, a replay, a conflict;
  // first a reset, since the generated step and reset cases left the
  // controller anywhere.
  const std::string x0 = R"({"x": [10, 0]})";
  cases->push_back({"reset before the Idempotency-Key cases", "header",
                    JsonPost(reset_route, R"({"initial_state": [10, 0]})"), ExpectSuccess()});
  cases->push_back({"Idempotency-Key ''", "header", JsonPost(step_route, x0, {"Idempotency-Key: "}),
                    SuccessOr(ExpectProblem({422}, FieldRule::kExact, kIdempotencyField))});
  for (const std::string& key : {std::string(65, 'k'), std::string("two words"), std::string("k\xc3\xa4y")}) {
    cases->push_back({"Idempotency-Key '" + key.substr(0, 12) + "' (" + std::to_string(key.size()) + " bytes)",
                      "header", JsonPost(step_route, x0, {"Idempotency-Key: " + key}),
                      ExpectProblem({422}, FieldRule::kExact, kIdempotencyField)});
  }
  auto first_answer = std::make_shared<std::string>();
  const std::string key = "hostile-replay-1";
  cases->push_back({"Idempotency-Key first step", "header", JsonPost(step_route, x0, {"Idempotency-Key: " + key}),
                    [first_answer](const RawResponse& response) -> Status {
                      *first_answer = response.body;
                      return CheckSuccess(response);
                    }});
  cases->push_back({"Idempotency-Key repeated step", "header", JsonPost(step_route, x0, {"Idempotency-Key: " + key}),
                    [first_answer](const RawResponse& response) -> Status {
                      DRC_RETURN_IF_ERROR(CheckSuccess(response));
                      if (response.Header("Idempotent-Replayed").value_or("") != "true") {
                        return Broken("a repeat without Idempotent-Replayed: true");
                      }
                      if (response.body != *first_answer) {
                        return Broken("the repeat's answer differs: " + response.body);
                      }
                      return Status();
                    }});
  cases->push_back({"Idempotency-Key reused for another body", "header",
                    JsonPost(step_route, R"({"x": [9, 0]})", {"Idempotency-Key: " + key}),
                    ExpectProblem({422}, FieldRule::kExact, kIdempotencyField)});
}

void AddHttpCases(const CaseContext& context, const std::string& radius, std::vector<HostileCase>* cases) {
  const auto problem = [](std::vector<int> statuses, std::vector<std::string> headers = {}) {
    return ExpectProblem(std::move(statuses), FieldRule::kAny, "", nullptr, std::move(headers));
  };
  auto raw = [&](std::string name, std::string request, Check check) {
    cases->push_back({std::move(name), "http", std::move(request), std::move(check)});
  };
  const std::string length = std::to_string(radius.size());
  const std::string json_type = "Content-Type: application/json";
  // Methods a route does not take: 405 with Allow.
  raw("TRACE /v1/tighten", BuildRequest("TRACE", "/v1/tighten", {}, ""), problem({405}, {"Allow"}));
  raw("TRACE /healthz", BuildRequest("TRACE", "/healthz", {}, ""), problem({405}, {"Allow"}));
  raw("CONNECT /v1/tighten", BuildRequest("CONNECT", "/v1/tighten", {}, ""), problem({405}, {"Allow"}));
  raw("CONNECT authority-form", BuildRequest("CONNECT", "127.0.0.1:80", {}, ""), problem({400, 404, 405}));
  raw("method BREW", BuildRequest("BREW", "/healthz", {}, ""), problem({400, 405}));
  raw("method in lower case", BuildRequest("get", "/healthz", {}, ""), problem({400, 404, 405}));
  raw("DELETE /v1/tighten", BuildRequest("DELETE", "/v1/tighten", {}, ""), problem({405}, {"Allow"}));
  // A request line over the limit: 414 with a problem body.
  const std::string long_path = std::string("/").append(9000, 'a');  // not "/" + string: GCC 12 -Wrestrict
  raw("path of 9000 bytes", BuildRequest("GET", long_path, {}, ""), problem({414}));
  raw("query of 9000 bytes", BuildRequest("GET", "/healthz?q=" + std::string(9000, 'a'), {}, ""), problem({414}));
  // Framing that two parsers could read differently (request smuggling).
  raw("two conflicting Content-Length",
      "POST /v1/radius HTTP/1.1\r\nHost: 127.0.0.1\r\n" + json_type + "\r\nContent-Length: " + length +
          "\r\nContent-Length: " + std::to_string(radius.size() - 1) + "\r\nConnection: close\r\n\r\n" + radius,
      problem({400}));
  raw("two equal Content-Length",
      "POST /v1/radius HTTP/1.1\r\nHost: 127.0.0.1\r\n" + json_type + "\r\nContent-Length: " + length +
          "\r\nContent-Length: " + length + "\r\nConnection: close\r\n\r\n" + radius,
      SuccessOr(problem({400})));
  raw("Content-Length list '5, 6'",
      BuildRequest("POST", "/v1/radius", {json_type, "Content-Length: " + length + ", " + length}, radius, false),
      problem({400}));
  std::ostringstream chunked;
  chunked << std::hex << radius.size() << "\r\n" << radius << "\r\n0\r\n\r\n";
  raw("Transfer-Encoding chunked and Content-Length",
      BuildRequest("POST", "/v1/radius", {json_type, "Transfer-Encoding: chunked", "Content-Length: " + length},
                   chunked.str(), false),
      problem({400}));
  raw("Transfer-Encoding: gzip", BuildRequest("POST", "/v1/radius", {json_type, "Transfer-Encoding: gzip"}, radius),
      problem({}));
  raw("Transfer-Encoding: gzip, chunked",
      BuildRequest("POST", "/v1/radius", {json_type, "Transfer-Encoding: gzip, chunked"}, chunked.str(), false),
      problem({}));
  raw("TE: gzip", BuildRequest("POST", "/v1/radius", {json_type, "TE: gzip"}, radius), problem({400}));
  raw("chunked body (valid)",
      BuildRequest("POST", "/v1/radius", {json_type, "Transfer-Encoding: chunked"}, chunked.str(), false),
      ExpectSuccess());
  raw("chunk size 'zz'",
      BuildRequest("POST", "/v1/radius", {json_type, "Transfer-Encoding: chunked"}, "zz\r\n{}\r\n0\r\n\r\n", false),
      problem({400}));
  for (const std::string value : {"-1", "abc", "1e3", "18446744073709551616"}) {
    raw("Content-Length: " + value,
        BuildRequest("POST", "/v1/radius", {json_type, "Content-Length: " + value}, radius, false),
        problem({400, 413}));
  }
  // An oversized declared body is refused at once, before any of it.
  for (const std::string& value : {std::string("99999999999"), std::to_string(context.max_body_bytes + 1)}) {
    raw("Content-Length: " + value + " (no body sent)",
        "POST /v1/radius HTTP/1.1\r\nHost: 127.0.0.1\r\n" + json_type + "\r\nContent-Length: " + value + "\r\n\r\n",
        Within(2.0, problem({413})));
  }
  // Broken heads.
  raw("request line 'GARBAGE'", "GARBAGE\r\n\r\n", problem({400}));
  raw("header without a colon", "GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nNoColonHere\r\nConnection: close\r\n\r\n",
      SuccessOr(problem({400})));
  raw("obsolete line folding",
      "GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Folded: a\r\n b\r\nConnection: close\r\n\r\n",
      SuccessOr(problem({400})));
  raw("header of 9000 bytes", BuildRequest("GET", "/healthz", {"X-Big: " + std::string(9000, 'b')}, ""),
      problem({400, 431}));
  std::vector<std::string> many_headers;
  for (int i = 0; i < 200; ++i) many_headers.push_back("X-Many-" + std::to_string(i) + ": 1");
  raw("200 headers", BuildRequest("GET", "/healthz", many_headers, ""), SuccessOr(problem({400, 431})));
  raw("HTTP/1.0 without Host", "GET /healthz HTTP/1.0\r\n\r\n", ExpectSuccess());
  raw("absolute-form target", BuildRequest("GET", "http://127.0.0.1/healthz", {}, ""), SuccessOr(problem({})));
  raw("bare LF line ends", "GET /healthz HTTP/1.1\nHost: 127.0.0.1\nConnection: close\n\n",
      SuccessOr(problem({400})));
  raw("GET with a body", BuildRequest("GET", "/healthz", {json_type}, radius), SuccessOr(problem({400})));
  // Paths and ids.
  raw("controller id of 1000 bytes", BuildRequest("GET", "/v1/controllers/" + std::string(1000, 'c'), {}, ""),
      problem({404}));
  raw("controller id with encoded slashes", BuildRequest("GET", "/v1/controllers/..%2f..%2fetc%2fpasswd", {}, ""),
      problem({404}));
  raw("NUL in the path", BuildRequest("GET", "/v1/controllers/%00", {}, ""), problem({400, 404}));
  raw("step of an unknown controller", JsonPost("/v1/controllers/no-such-id/step", R"({"x": [10, 0]})"),
      problem({404}));
  raw("DELETE of an unknown experiment", BuildRequest("DELETE", "/v1/experiments/no-such-id", {}, ""),
      problem({404}));
}

}  // namespace

StatusOr<std::vector<ExampleRequest>> LoadExampleRequests(const CaseContext& context) {
  const std::vector<std::pair<std::string, std::string>> files = {
      {"tighten-kernel", "/v1/tighten"},   {"tighten-linear", "/v1/tighten"}, {"solve", "/v1/solve"},
      {"scenario-count", "/v1/scenario-count"}, {"mmd", "/v1/mmd"},         {"radius", "/v1/radius"},
      {"radius-bootstrap", "/v1/radius"},
      {"controller-pexp", "/v1/controllers"},   {"controller-pbox", "/v1/controllers"},
      {"controller-adaptive", "/v1/controllers"},
      {"experiment-small", "/v1/experiments"},
  };
  std::vector<ExampleRequest> out;
  for (const auto& [name, route] : files) {
    const std::string path = context.examples_dir + "/" + name + ".json";
    std::ifstream file(path);
    json body = json::parse(file, nullptr, /*allow_exceptions=*/false);
    if (!file.good() && !file.eof()) body = json(json::value_t::discarded);
    if (body.is_discarded()) return Status(StatusCode::kNotFound, "cannot read " + path + " as JSON");
    out.push_back({name, route, std::move(body)});
  }
  out.push_back({"step", "/v1/controllers/" + context.controller_id + "/step", json{{"x", {10, 0}}}});
  out.push_back({"reset", "/v1/controllers/" + context.controller_id + "/reset", json{{"initial_state", {10, 0}}}});
  return out;
}

StatusOr<std::vector<HostileCase>> BuildHostileCases(const CaseContext& context) {
  StatusOr<std::vector<ExampleRequest>> loaded = LoadExampleRequests(context);
  if (!loaded.ok()) return loaded.status();
  const std::vector<ExampleRequest>& examples = *loaded;
  std::vector<HostileCase> cases;
  std::set<std::string> seen;
  for (const ExampleRequest& example : examples) AddMutationCases(example, &seen, &cases);

  std::vector<JsonRoute> routes;
  std::set<std::string> seen_routes;
  for (const ExampleRequest& example : examples) {
    if (seen_routes.insert(example.route).second) routes.push_back({example.route, example.body.dump()});
  }
  AddNonObjectCases(routes, &cases);
  const auto find = [&](const std::string& name) -> const ExampleRequest& {
    for (const ExampleRequest& example : examples) {
      if (example.name == name) return example;
    }
    return examples.front();
  };
  const std::string step_route = find("step").route;
  AddHeaderCases(context, find("radius").body.dump(), step_route, find("reset").route, &cases);
  AddHttpCases(context, find("radius").body.dump(), &cases);
  AddLimitCases(context, examples, &cases);
  return cases;
}

}  // namespace drc::hostile
