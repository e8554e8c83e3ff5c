#include "tests/hostile/hostile_checks.h"

#include <algorithm>
#include <sstream>
#include <utility>

namespace drc::hostile {
namespace {

using json = nlohmann::json;

std::string Abridged(const std::string& text) {
  constexpr size_t kMax = 300;
  std::string out = text.size() > kMax ? text.substr(0, kMax) + "..." : text;
  std::replace(out.begin(), out.end(), '\n', ' ');
  return out;
}

std::string Describe(const RawResponse& response) {
  return "HTTP " + std::to_string(response.status) + " " + Abridged(response.body);
}

bool StartsWith(const std::string& text, const std::string& prefix) { return text.rfind(prefix, 0) == 0; }

// Whether `pointer` (or, for a missing member, its parent) exists in `document`.
bool PointsInto(const json& document, const std::string& pointer) {
  if (StartsWith(pointer, "/headers/")) return true;
  try {
    const json::json_pointer parsed(pointer);
    if (document.contains(parsed)) return true;
    return !parsed.empty() && document.contains(parsed.parent_pointer());
  } catch (const std::exception&) {
    return false;
  }
}

// Whether any value in `value` is null.
bool HasNull(const json& value) {
  if (value.is_null()) return true;
  if (value.is_structured()) {
    for (const json& item : value) {
      if (HasNull(item)) return true;
    }
  }
  return false;
}

}  // namespace

Status Broken(std::string why, std::string field) {
  return Status(StatusCode::kInternal, "contract broken: " + why, std::move(field));
}

json ParseBody(const RawResponse& response) { return json::parse(response.body, nullptr, false); }

Status CheckSuccess(const RawResponse& response) {
  if (!response.transport.ok()) return Broken("no answer: " + response.transport.ToString());
  if (response.status < 200 || response.status > 299) return Broken("expected a 2xx, got " + Describe(response));
  if (response.body.empty()) return Status();
  const json body = ParseBody(response);
  if (body.is_discarded()) return Broken("a 2xx whose body is not JSON: " + Describe(response));
  // A solve that failed may report a NaN objective as null (its status says
  // so); an answer claiming success may not: a number it cannot give
  // finitely (/v1/radius with alpha = 5e-324 once answered null) is a 422.
  const bool reports_failure =
      body.is_object() && body.contains("status") && body["status"].is_string() && body["status"] != "optimal";
  if (!reports_failure && HasNull(body)) return Broken("a 2xx with a null number: " + Describe(response));
  return Status();
}

Check ExpectSuccess() { return CheckSuccess; }

Check ExpectProblem(std::vector<int> statuses, FieldRule rule, std::string pointer, json document,
                    std::vector<std::string> headers) {
  return [statuses = std::move(statuses), rule, pointer = std::move(pointer), document = std::move(document),
          headers = std::move(headers)](const RawResponse& response) -> Status {
    if (!response.transport.ok()) return Broken("no answer: " + response.transport.ToString());
    if (statuses.empty()) {
      if (response.status < 400 || response.status > 499) return Broken("expected a 4xx, got " + Describe(response));
    } else if (std::find(statuses.begin(), statuses.end(), response.status) == statuses.end()) {
      std::ostringstream wanted;
      for (int status : statuses) wanted << (wanted.tellp() > 0 ? "/" : "") << status;
      return Broken("expected " + wanted.str() + ", got " + Describe(response));
    }
    const std::string type = response.Header("Content-Type").value_or("");
    if (!StartsWith(type, "application/problem+json")) {
      return Broken("HTTP " + std::to_string(response.status) + " with Content-Type '" + type +
                    "', not application/problem+json: " + Abridged(response.body));
    }
    const json body = ParseBody(response);
    if (!body.is_object() || !body.contains("type") || !body.contains("title") ||
        body.value("status", 0) != response.status) {
      return Broken("not a problem document of status " + std::to_string(response.status) + ": " +
                    Abridged(response.body));
    }
    for (const std::string& header : headers) {
      if (!response.Header(header)) return Broken("HTTP " + std::to_string(response.status) + " without " + header);
    }
    if (rule == FieldRule::kAny) return Status();
    if (!body.contains("field") || !body["field"].is_string()) {
      return Broken("a problem without `field` (wanted " + (pointer.empty() ? "a field" : pointer) +
                    "): " + Describe(response));
    }
    const std::string field = body["field"];
    switch (rule) {
      case FieldRule::kExact:
        if (field != pointer) {
          return Broken("field " + field + ", expected " + pointer + ": " + Describe(response), field);
        }
        break;
      case FieldRule::kUnder:
        if (field != pointer && !StartsWith(field, pointer + "/")) {
          return Broken("field '" + field + "', expected " + pointer + " or inside it: " + Describe(response), field);
        }
        break;
      case FieldRule::kInDocument:
        if (!PointsInto(document, field)) {
          return Broken("field '" + field + "' does not name a field of the request: " + Describe(response), field);
        }
        break;
      case FieldRule::kAny:
        break;
    }
    return Status();
  };
}

Check SuccessOr(Check otherwise) {
  return [otherwise = std::move(otherwise)](const RawResponse& response) -> Status {
    if (response.transport.ok() && response.status >= 200 && response.status <= 299) return CheckSuccess(response);
    return otherwise(response);
  };
}

Check Within(double seconds, Check check) {
  return [seconds, check = std::move(check)](const RawResponse& response) -> Status {
    DRC_RETURN_IF_ERROR(check(response));
    if (response.seconds > seconds) {
      return Broken("answered after " + std::to_string(response.seconds) + " s, more than " + std::to_string(seconds) +
                    " s");
    }
    return Status();
  };
}

}  // namespace drc::hostile
