#include "solvers/mpc/argument_path.h"

#include <algorithm>
#include <cctype>

namespace drc {
namespace {

bool AllDigits(std::string_view text) {
  return !text.empty() && std::all_of(text.begin(), text.end(), [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
}

}  // namespace

std::string ArgumentMember(std::string_view path, std::string_view member) {
  if (path.empty()) return std::string(member);
  std::string joined(path);
  joined += '.';
  joined += member;
  return joined;
}

std::string ArgumentElement(std::string_view path, std::size_t index) {
  return std::string(path) + "[" + std::to_string(index) + "]";
}

Status NestedArgument(const Status& status, std::string_view path) {
  if (status.ok()) return status;
  const std::string& field = status.field();
  std::string nested(path);
  if (!field.empty() && field[0] != '/') {
    nested = field[0] == '[' ? nested + field : ArgumentMember(nested, field);
  } else {
    std::string_view rest(field);
    while (!rest.empty()) {
      rest.remove_prefix(1);  // the '/'
      const std::size_t end = rest.find('/');
      const std::string_view segment = rest.substr(0, end);
      nested = AllDigits(segment) ? nested + "[" + std::string(segment) + "]" : ArgumentMember(nested, segment);
      rest = end == std::string_view::npos ? std::string_view() : rest.substr(end);
    }
  }
  return Status(status.code(), status.message(), nested);
}

std::string ArgumentPointer(std::string_view path) {
  std::string pointer;
  if (path.empty()) return pointer;
  pointer += '/';
  for (char c : path) {
    if (c == '.' || c == '[') {
      pointer += '/';
    } else if (c != ']') {
      pointer += c;
    }
  }
  return pointer;
}

}  // namespace drc
