#include "server/http/router.h"

#include <algorithm>
#include <set>
#include <utility>

namespace drc::http {
namespace {

// "/a/b" -> {"a", "b"}; "/" -> {""}; "/a/" -> {"a", ""}.
std::vector<std::string_view> SplitPath(std::string_view path) {
  std::vector<std::string_view> parts;
  if (path.empty() || path.front() != '/') return parts;
  path.remove_prefix(1);
  while (true) {
    size_t slash = path.find('/');
    parts.push_back(path.substr(0, slash));
    if (slash == std::string_view::npos) break;
    path.remove_prefix(slash + 1);
  }
  return parts;
}

}  // namespace

Status Router::Add(std::string method, std::string path_template, RouteHandler handler,
                   RouteOptions options) {
  if (method.empty() || !handler) {
    return Status(StatusCode::kInvalidArgument, "a route needs a method and a handler");
  }
  if (path_template.empty() || path_template.front() != '/') {
    return Status(StatusCode::kInvalidArgument,
                  "route template '" + path_template + "' must start with /");
  }
  CompiledRoute compiled;
  std::set<std::string> names;
  for (std::string_view part : SplitPath(path_template)) {
    bool is_parameter = part.size() >= 2 && part.front() == '{' && part.back() == '}';
    std::string text(is_parameter ? part.substr(1, part.size() - 2) : part);
    if (text.find_first_of("{}") != std::string::npos || (is_parameter && text.empty()) ||
        (!is_parameter && text.empty() && path_template != "/")) {
      return Status(StatusCode::kInvalidArgument, "malformed route template '" + path_template + "'");
    }
    if (is_parameter && !names.insert(text).second) {
      return Status(StatusCode::kInvalidArgument,
                    "route template '" + path_template + "' repeats {" + text + "}");
    }
    compiled.literal_count += is_parameter ? 0 : 1;
    compiled.segments.push_back(std::move(text));
    compiled.is_parameter.push_back(is_parameter);
  }
  for (const Route& existing : routes_) {
    if (existing.method == method && existing.path_template == path_template) {
      return Status(StatusCode::kInvalidArgument,
                    "route " + method + " " + path_template + " is already registered");
    }
  }
  routes_.push_back(Route{std::move(method), std::move(path_template), std::move(handler), options});
  compiled_.push_back(std::move(compiled));
  return Status();
}

bool Router::MatchSegments(const CompiledRoute& compiled, const std::vector<std::string_view>& parts,
                           std::map<std::string, std::string>* params) {
  if (parts.size() != compiled.segments.size()) return false;
  for (size_t i = 0; i < parts.size(); ++i) {
    if (compiled.is_parameter[i]) {
      if (parts[i].empty()) return false;
    } else if (parts[i] != compiled.segments[i]) {
      return false;
    }
  }
  params->clear();
  for (size_t i = 0; i < parts.size(); ++i) {
    if (compiled.is_parameter[i]) (*params)[compiled.segments[i]] = std::string(parts[i]);
  }
  return true;
}

RouteMatch Router::Match(std::string_view method, std::string_view path) const {
  const std::string_view effective_method = method == "HEAD" ? std::string_view("GET") : method;
  const std::vector<std::string_view> parts = SplitPath(path);
  RouteMatch result;
  int best_literals = -1;
  int best_path_literals = -1;
  std::set<std::string> allowed;
  std::map<std::string, std::string> params;
  for (size_t i = 0; i < routes_.size(); ++i) {
    if (!MatchSegments(compiled_[i], parts, &params)) continue;
    allowed.insert(routes_[i].method);
    if (routes_[i].method == effective_method) {
      if (compiled_[i].literal_count > best_literals) {
        best_literals = compiled_[i].literal_count;
        result.route = &routes_[i];
        result.path_params = params;
      }
    } else if (best_literals < 0 && compiled_[i].literal_count > best_path_literals) {
      best_path_literals = compiled_[i].literal_count;
      result.path_params = params;
    }
  }
  if (result.route == nullptr) result.allowed_methods.assign(allowed.begin(), allowed.end());
  return result;
}

}  // namespace drc::http
