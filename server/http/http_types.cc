#include "server/http/http_types.h"

#include <strings.h>

#include "server/http/problem.h"

namespace drc::http {

std::optional<std::string_view> FindHeader(const HttpRequest& request,
                                           std::string_view lower_case_name) {
  auto found = request.headers.find(std::string(lower_case_name));
  if (found == request.headers.end()) return std::nullopt;
  return std::string_view(found->second);
}

std::optional<std::string_view> FindHeader(const HttpResponse& response, std::string_view name) {
  for (const auto& [field, value] : response.headers) {
    if (field.size() == name.size() &&
        strncasecmp(field.data(), name.data(), name.size()) == 0) {
      return std::string_view(value);
    }
  }
  return std::nullopt;
}

std::string DumpJson(const nlohmann::json& value) {
  return value.dump(-1, ' ', /*ensure_ascii=*/false, nlohmann::json::error_handler_t::replace);
}

HttpResponse JsonResponse(int status, const nlohmann::json& body) {
  HttpResponse response;
  response.status = status;
  response.content_type = std::string(kJsonContentType);
  response.body = DumpJson(body);
  return response;
}

HttpResponse NoContentResponse() {
  HttpResponse response;
  response.status = 204;
  return response;
}

HttpResponse JsonOrProblem(const StatusOr<nlohmann::json>& result, int success_status) {
  if (!result.ok()) return ProblemFromStatus(result.status());
  return JsonResponse(success_status, *result);
}

}  // namespace drc::http
