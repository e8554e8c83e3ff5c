#include "server/daemon/drcd_routes.h"

#include <cstdlib>

#include "server/http/problem.h"

namespace drc::daemon {
namespace {

using http::HttpRequest;
using http::HttpResponse;
using http::JsonOrProblem;
using http::RequestContext;
using Clock = std::chrono::steady_clock;

constexpr long long kMaxDeadlineMs = 3600000;

// Runs `work` with the request's deadline, or answers the header's problem.
template <typename Work>
HttpResponse WithDeadline(const HttpRequest& request, const RequestContext& context,
                          std::chrono::milliseconds default_deadline, int success_status, Work work) {
  StatusOr<Clock::time_point> deadline = RequestDeadline(request, context, default_deadline);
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
                         std::chrono::milliseconds default_deadline, Call call) {
  std::optional<std::string> key;
  const auto [first, last] = request.headers.equal_range("idempotency-key");
  if (first != last) {
    if (std::next(first) != last) {
      return http::ProblemFromStatus(Status::Invalid(kIdempotencyKeyField, "Idempotency-Key must be sent once"));
    }
    key = first->second;
  }
  bool replayed = false;
  HttpResponse response = WithDeadline(request, context, default_deadline, 200,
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

StatusOr<Clock::time_point> RequestDeadline(const HttpRequest& request, const RequestContext& context,
                                            std::chrono::milliseconds default_deadline) {
  auto header = request.headers.find("drc-deadline-ms");
  if (header == request.headers.end()) return context.received_at + default_deadline;
  const std::string& text = header->second;
  char* end = nullptr;
  const long long value = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || value < 1 || value > kMaxDeadlineMs) {
    return Status::Invalid("/headers/drc-deadline-ms",
                           "Drc-Deadline-Ms must be an integer from 1 to " + std::to_string(kMaxDeadlineMs));
  }
  return context.received_at + std::chrono::milliseconds(value);
}

Status RegisterDrcdRoutes(http::HttpApplication& application, JobRunner& runner, ControllerRegistry& controllers,
                          ExperimentRunner& experiments, std::chrono::milliseconds default_deadline) {
  http::Router& routes = application.router();
  const http::RouteOptions json_route{.requires_auth = true, .json_body = true};
  const std::chrono::milliseconds deadline = default_deadline;
  for (const char* operation : {"tighten", "solve", "scenario-count", "mmd", "radius"}) {
    const std::string name = operation;
    DRC_RETURN_IF_ERROR(routes.Add(
        "POST", "/v1/" + name,
        [&runner, name, deadline](const HttpRequest& request, const RequestContext& context) {
          return WithDeadline(request, context, deadline, 200, [&](Clock::time_point until) {
            return runner.Run({{"op", name}, {"request", *context.json_body}}, {pool::JobPriority::kInteractive, until, ""});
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

}  // namespace drc::daemon
