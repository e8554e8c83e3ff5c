#include "server/daemon/drcd_routes.h"

#include <cstdlib>
#include <functional>
#include <map>

#include "api/controller_codec.h"
#include "api/json_codec.h"
#include "server/http/problem.h"

namespace drc::daemon {
namespace {

using http::HttpRequest;
using http::HttpResponse;
using http::JsonOrProblem;
using http::RequestContext;
using Clock = std::chrono::steady_clock;

// Decodes a body into the request model and keeps only the verdict.
template <typename Request>
Status Validate(StatusOr<Request> (*decode)(const nlohmann::json&), const nlohmann::json& body) {
  StatusOr<Request> decoded = decode(body);
  return decoded.ok() ? Status() : decoded.status();
}

// The request model's decoder of each JSON route, by route template. The
// adapter answers every client mistake (422 naming the field) before a
// worker sees the body, so a worker's "bad worker job" is a daemon bug.
const std::map<std::string, std::function<Status(const nlohmann::json&)>>& BodyValidators() {
  using nlohmann::json;
  static const std::map<std::string, std::function<Status(const json&)>> validators = {
      {"/v1/tighten", [](const json& body) { return Validate(api::DecodeTightenRequest, body); }},
      {"/v1/solve", [](const json& body) { return Validate(api::DecodeSolveRequest, body); }},
      {"/v1/scenario-count", [](const json& body) { return Validate(api::DecodeScenarioCountRequest, body); }},
      {"/v1/mmd", [](const json& body) { return Validate(api::DecodeMmdRequest, body); }},
      {"/v1/radius", [](const json& body) { return Validate(api::DecodeRadiusRequest, body); }},
      {"/v1/controllers", [](const json& body) { return Validate(api::DecodeControllerCreateRequest, body); }},
      {"/v1/controllers/{id}/step", [](const json& body) { return Validate(api::DecodeStepRequest, body); }},
      {"/v1/controllers/{id}/reset", [](const json& body) { return Validate(api::DecodeResetRequest, body); }},
      {"/v1/experiments", [](const json& body) { return Validate(api::DecodeExperimentCreateRequest, body); }},
  };
  return validators;
}

// Validates the body, then runs `work` with the request's deadline; answers
// the body's or the header's problem instead.
template <typename Work>
HttpResponse WithDeadline(const HttpRequest& request, const RequestContext& context, const DeadlinePolicy& policy,
                          int success_status, Work work) {
  if (context.json_body != nullptr) {
    if (Status valid = ValidateRequestBody(context.route, *context.json_body); !valid.ok()) {
      return http::ProblemFromStatus(valid);
    }
  }
  StatusOr<Clock::time_point> deadline = RequestDeadline(request, context, policy);
  if (!deadline.ok()) return http::ProblemFromStatus(deadline.status());
  return JsonOrProblem(work(*deadline), success_status);
}

HttpResponse WithLocation(HttpResponse response, const std::string& collection) {
  if (response.status == 201 || response.status == 202) {
    const nlohmann::json body = nlohmann::json::parse(response.body, nullptr, false);
    if (body.is_object() && body.contains("id")) {
      response.headers.emplace_back("Location", collection + "/" + body["id"].get<std::string>());
    }
  }
  return response;
}

// A step or reset with its optional Idempotency-Key header (sent at most
// once; the registry checks its characters); a replayed stored answer is
// marked with Idempotent-Replayed: true.
template <typename Call>
HttpResponse KeyedAnswer(const HttpRequest& request, const RequestContext& context,
                         const DeadlinePolicy& policy, Call call) {
  std::optional<std::string> key;
  const auto [first, last] = request.headers.equal_range("idempotency-key");
  if (first != last) {
    if (std::next(first) != last) {
      return http::ProblemFromStatus(Status::Invalid(kIdempotencyKeyField, "Idempotency-Key must be sent once"));
    }
    key = first->second;
  }
  bool replayed = false;
  HttpResponse response = WithDeadline(request, context, policy, 200,
                                       [&](Clock::time_point until) -> StatusOr<nlohmann::json> {
                                         StatusOr<ControllerAnswer> answer = call(until, key);
                                         if (!answer.ok()) return answer.status();
                                         replayed = answer->replayed;
                                         return std::move(answer->body);
                                       });
  if (replayed) response.headers.emplace_back("Idempotent-Replayed", "true");
  return response;
}

}  // namespace

Status ValidateRequestBody(const std::string& route, const nlohmann::json& body) {
  const auto& validators = BodyValidators();
  const auto validator = validators.find(route);
  if (validator == validators.end()) return Status(StatusCode::kInternal, "no request decoder for " + route);
  return validator->second(body);
}

StatusOr<Clock::time_point> RequestDeadline(const HttpRequest& request, const RequestContext& context,
                                            const DeadlinePolicy& policy) {
  auto header = request.headers.find("drc-deadline-ms");
  if (header == request.headers.end()) return context.received_at + policy.default_deadline;
  const std::string& text = header->second;
  char* end = nullptr;
  const long long value = std::strtoll(text.c_str(), &end, 10);
  const long long max_ms = policy.max_deadline.count();
  if (text.empty() || *end != '\0' || value < 1 || value > max_ms) {
    return Status::Invalid("/headers/drc-deadline-ms",
                           "Drc-Deadline-Ms must be an integer from 1 to " + std::to_string(max_ms));
  }
  return context.received_at + std::chrono::milliseconds(value);
}

Status RegisterDrcdRoutes(http::HttpApplication& application, JobRunner& runner, ControllerRegistry& controllers,
                          ExperimentRunner& experiments, const DeadlinePolicy& policy) {
  http::Router& routes = application.router();
  const http::RouteOptions json_route{.requires_auth = true, .json_body = true};
  const DeadlinePolicy deadline = policy;
  for (const char* operation : {"tighten", "solve", "scenario-count", "mmd", "radius"}) {
    const std::string name = operation;
    DRC_RETURN_IF_ERROR(routes.Add(
        "POST", "/v1/" + name,
        [&runner, name, deadline](const HttpRequest& request, const RequestContext& context) {
          return WithDeadline(request, context, deadline, 200, [&](Clock::time_point until) {
            // The body's own text, already strict JSON: no copy of its document.
            return runner.RunRequest(name, request.body, {pool::JobPriority::kInteractive, until, ""});
          });
        },
        json_route));
  }
  DRC_RETURN_IF_ERROR(routes.Add(
      "POST", "/v1/controllers",
      [&controllers, deadline](const HttpRequest& request, const RequestContext& context) {
        return WithLocation(WithDeadline(request, context, deadline, 201, [&](Clock::time_point until) {
                              return controllers.Create(context.principal.owner_key, *context.json_body, until);
                            }),
                            "/v1/controllers");
      },
      json_route));
  DRC_RETURN_IF_ERROR(routes.Add("GET", "/v1/controllers", [&controllers](const HttpRequest&, const RequestContext& context) {
    return JsonOrProblem(controllers.List(context.principal.owner_key));
  }));
  DRC_RETURN_IF_ERROR(routes.Add("GET", "/v1/controllers/{id}", [&controllers](const HttpRequest& request, const RequestContext& context) {
    return JsonOrProblem(controllers.Get(context.principal.owner_key, request.path_params.at("id")));
  }));
  DRC_RETURN_IF_ERROR(routes.Add("DELETE", "/v1/controllers/{id}", [&controllers](const HttpRequest& request, const RequestContext& context) {
    const Status deleted = controllers.Delete(context.principal.owner_key, request.path_params.at("id"));
    return deleted.ok() ? http::NoContentResponse() : http::ProblemFromStatus(deleted);
  }));
  DRC_RETURN_IF_ERROR(routes.Add(
      "POST", "/v1/controllers/{id}/step",
      [&controllers, deadline](const HttpRequest& request, const RequestContext& context) {
        return KeyedAnswer(request, context, deadline, [&](Clock::time_point until, const std::optional<std::string>& key) {
          return controllers.IdempotentStep(context.principal.owner_key, request.path_params.at("id"),
                                            *context.json_body, until, key);
        });
      },
      json_route));
  DRC_RETURN_IF_ERROR(routes.Add(
      "POST", "/v1/controllers/{id}/reset",
      [&controllers, deadline](const HttpRequest& request, const RequestContext& context) {
        return KeyedAnswer(request, context, deadline, [&](Clock::time_point until, const std::optional<std::string>& key) {
          return controllers.IdempotentReset(context.principal.owner_key, request.path_params.at("id"),
                                             *context.json_body, until, key);
        });
      },
      json_route));
  DRC_RETURN_IF_ERROR(routes.Add(
      "POST", "/v1/experiments",
      [&experiments, deadline](const HttpRequest& request, const RequestContext& context) {
        return WithLocation(WithDeadline(request, context, deadline, 202, [&](Clock::time_point until) {
                              return experiments.Create(context.principal.owner_key, *context.json_body, until);
                            }),
                            "/v1/experiments");
      },
      json_route));
  DRC_RETURN_IF_ERROR(routes.Add("GET", "/v1/experiments", [&experiments](const HttpRequest&, const RequestContext& context) {
    return JsonOrProblem(experiments.List(context.principal.owner_key));
  }));
  DRC_RETURN_IF_ERROR(routes.Add("GET", "/v1/experiments/{id}", [&experiments](const HttpRequest& request, const RequestContext& context) {
    return JsonOrProblem(experiments.Get(context.principal.owner_key, request.path_params.at("id")));
  }));
  DRC_RETURN_IF_ERROR(routes.Add("DELETE", "/v1/experiments/{id}", [&experiments](const HttpRequest& request, const RequestContext& context) {
    return JsonOrProblem(experiments.Cancel(context.principal.owner_key, request.path_params.at("id")));
  }));
  return Status();
}

Status RegisterEventRoutes(http::HttpApplication& application, ControllerRegistry& controllers,
                           ControllerEventHub& hub) {
  return application.router().Add(
      "GET", "/v1/controllers/{id}/events", [&controllers, &hub](const HttpRequest& request, const RequestContext& context) {
        const std::string& id = request.path_params.at("id");
        StatusOr<nlohmann::json> snapshot = controllers.Describe(context.principal.owner_key, id);
        if (!snapshot.ok()) return http::ProblemFromStatus(snapshot.status());
        StatusOr<std::shared_ptr<http::ResponseStream>> stream = hub.Open(id, std::move(*snapshot));
        if (!stream.ok()) return http::OverloadedProblem(stream.status().message(), 5);
        HttpResponse response;
        response.content_type = "text/event-stream";
        // A proxy must pass each event on as it comes, not buffer the stream.
        response.headers.emplace_back("Cache-Control", "no-cache");
        response.headers.emplace_back("X-Accel-Buffering", "no");
        response.stream = std::move(*stream);
        return response;
      });
}

}  // namespace drc::daemon
