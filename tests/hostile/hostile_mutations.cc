#include "tests/hostile/hostile_mutations.h"

#include <functional>
#include <set>
#include <utility>

#include "tests/hostile/hostile_checks.h"

namespace drc::hostile {
namespace {

using json = nlohmann::json;

// A marker string replaced in the dumped text by a number JSON can write but
// a double cannot hold (1e999): nlohmann would dump infinity as null.
constexpr const char* kOverflowMarker = "\x01overflow\x01";

// What a replacement value is, relative to the original.
enum class Kind {
  kWrongType,  // another JSON type: 4xx at the field (or inside it)
  kShape,      // same type, emptied or odd: 2xx, or 4xx at the field (or inside it)
  kValue,      // same type, extreme value: 2xx, or 4xx naming some field of the request
  kOverflow,   // a number no double holds: 4xx exactly at the field
  kInvalid,    // same type, a value the field never takes: 4xx exactly at the field
};

struct Replacement {
  std::string label;
  json value;
  Kind kind;
};

std::string TypeName(const json& value) {
  if (value.is_number()) return "number";
  return value.type_name();
}

std::vector<Replacement> ReplacementsFor(const json& original, const std::string& key) {
  std::vector<Replacement> out;
  // One value of every JSON type; those of the original's own type are
  // covered by the type-specific values below.
  const std::vector<std::pair<std::string, json>> one_of_each = {
      {"null", nullptr},
      {"a string", "hostile"},
      {"true", true},
      {"a number", 7},
      {"an object", json::object({{"hostile", 1}})},
      {"an array", json::array({"hostile"})},
  };
  for (const auto& [label, value] : one_of_each) {
    if (TypeName(value) != TypeName(original)) out.push_back({label, value, Kind::kWrongType});
  }
  if (original.is_number()) {
    for (const auto& [label, value] : std::vector<std::pair<std::string, json>>{
             {"0", 0},
             {"-1", -1},
             {"0.5", 0.5},
             {"1e308", 1e308},
             {"-1e308", -1e308},
             {"5e-324", 5e-324},
             {"2^31", 2147483648LL},
             {"2^64-1", 18446744073709551615ULL},
         }) {
      out.push_back({label, value, Kind::kValue});
    }
    if (key == "real_time_iterations") {
      // Real-time mode at its bounds: a few fixed SQP iterations are a valid request.
      out.push_back({"1", 1, Kind::kValue});
      out.push_back({"100", 100, Kind::kValue});
      out.push_back({"101", 101, Kind::kInvalid});
    }
    out.push_back({"1e999", kOverflowMarker, Kind::kOverflow});
    out.push_back({"[number]", json::array({original}), Kind::kWrongType});
  } else if (original.is_string()) {
    out.push_back({"\"\"", "", Kind::kShape});
    out.push_back({"100 kB string", std::string(100000, 'x'), Kind::kShape});
    out.push_back({"a NUL", std::string("x\0y", 3), Kind::kShape});
    if (key == "expr") {
      // A parser that recurses per parenthesis must stop, not overflow its stack.
      out.push_back({"100000 nested parentheses", std::string(100000, '(') + "x1" + std::string(100000, ')'),
                     Kind::kShape});
      out.push_back({"100000 terms", [] {
                       std::string sum = "x1";
                       for (int i = 0; i < 100000; ++i) sum += "+x1";
                       return sum;
                     }(),
                     Kind::kShape});
      out.push_back({"unknown variable", "x1 + y9", Kind::kShape});
      out.push_back({"x99", "x99 + xi99", Kind::kShape});
    }
    if (key == "solver") {
      // Every backend is valid; a name in the wrong case or of another solver is not.
      for (const char* name : {"auto", "sqp", "ipopt"}) {
        if (original != name) out.push_back({std::string("\"") + name + "\"", name, Kind::kShape});
      }
      out.push_back({"\"SQP\"", "SQP", Kind::kInvalid});
      out.push_back({"\"osqp\"", "osqp", Kind::kInvalid});
    }
  } else if (original.is_array()) {
    out.push_back({"[]", json::array(), Kind::kValue});
    out.push_back({"[null]", json::array({nullptr}), Kind::kWrongType});
    if (!original.empty()) {
      json longer = original;
      longer.push_back(original.back());
      out.push_back({"one more item", longer, Kind::kValue});
      if (original.size() > 1) {
        json shorter = original;
        shorter.erase(shorter.size() - 1);
        out.push_back({"one item less", shorter, Kind::kValue});
      }
    }
  } else if (original.is_object()) {
    out.push_back({"{}", json::object(), Kind::kShape});
  } else if (original.is_boolean()) {
    out.push_back({"negated", !original.get<bool>(), Kind::kValue});
  }
  return out;
}

// `pointer` extended by the member `key`, escaped (~0, ~1) by nlohmann.
std::string Member(const std::string& pointer, const std::string& key) {
  return (json::json_pointer(pointer) / key).to_string();
}

// Calls visit(pointer, key, value) for every member of every object and the
// first item of every array below `value` (not `value` itself): the other
// items of the examples' arrays have the same type and meaning.
void Walk(const json& value, const std::string& pointer,
          const std::function<void(const std::string&, const std::string&, const json&)>& visit) {
  if (value.is_object()) {
    for (const auto& [key, child] : value.items()) {
      const std::string child_pointer = Member(pointer, key);
      visit(child_pointer, key, child);
      Walk(child, child_pointer, visit);
    }
  } else if (value.is_array() && !value.empty()) {
    const std::string child_pointer = pointer + "/0";
    visit(child_pointer, "", value[0]);
    Walk(value[0], child_pointer, visit);
  }
}

std::string Dump(const json& document) {
  std::string text = document.dump(-1, ' ', /*ensure_ascii=*/false, json::error_handler_t::replace);
  const std::string marker = json(kOverflowMarker).dump();
  if (size_t at = text.find(marker); at != std::string::npos) text.replace(at, marker.size(), "1e999");
  return text;
}

}  // namespace

std::string JsonPost(const std::string& route, const std::string& body, const std::vector<std::string>& extra_headers) {
  std::vector<std::string> headers = {"Content-Type: application/json"};
  headers.insert(headers.end(), extra_headers.begin(), extra_headers.end());
  return BuildRequest("POST", route, headers, body);
}

void AddMutationCases(const ExampleRequest& example, std::set<std::string>* seen,
                      std::vector<HostileCase>* cases) {
  // `key` names the mutation independently of the example, so that a field
  // two examples of one route share (the same value at the same pointer) is
  // mutated once.
  auto add = [&](std::string name, std::string group, const json& document, Check check,
                 const std::string& key) {
    // An experiment's controller fields go through the controllers' decoder.
    const std::string family = example.route == "/v1/experiments" ? "/v1/controllers" : example.route;
    if (!seen->insert(family + " " + key).second) return;
    cases->push_back({example.name + " " + std::move(name), std::move(group),
                      JsonPost(example.route, Dump(document), {kCaseDeadlineHeader}), std::move(check)});
  };
  Walk(example.body, "", [&](const std::string& pointer, const std::string& key, const json& original) {
    const json::json_pointer where(pointer);
    for (const Replacement& replacement : ReplacementsFor(original, key)) {
      json document = example.body;
      document[where] = replacement.value;
      const std::string name = pointer + " = " + replacement.label;
      const std::string key = pointer + "=" + Dump(original) + " <- " + replacement.label;
      switch (replacement.kind) {
        case Kind::kWrongType:
          add(name, "wrong-type", document, ExpectProblem({400, 422}, FieldRule::kUnder, pointer), key);
          break;
        case Kind::kShape:
          add(name, "shape", document, SuccessOr(ExpectProblem({400, 413, 422}, FieldRule::kUnder, pointer)), key);
          break;
        case Kind::kValue:
          add(name, "value", document,
              SuccessOr(ExpectProblem({400, 413, 422, 429}, FieldRule::kInDocument, "", document)), key);
          break;
        case Kind::kOverflow:
        case Kind::kInvalid:
          add(name, "value", document, ExpectProblem({400, 422}, FieldRule::kExact, pointer), key);
          break;
      }
    }
    // A member removed: a required one is reported at its own pointer, or
    // at the field its absence makes wrong (a method without scenarios).
    if (!key.empty()) {
      json document = example.body;
      document[where.parent_pointer()].erase(key);
      add(pointer + " removed", "shape", document,
          SuccessOr(ExpectProblem({400, 422}, FieldRule::kInDocument, "", example.body)),
          pointer + "=" + Dump(original) + " removed");
    }
    if (original.is_object()) {
      json document = example.body;
      document[where]["zz_unknown"] = 1;
      add(pointer + "/zz_unknown added", "unknown-field", document,
          ExpectProblem({400, 422}, FieldRule::kExact, pointer + "/zz_unknown"), pointer + " zz_unknown");
    }
  });
  // The root: an unknown member, and its first member twice (strict JSON
  // refuses duplicate keys at the repeated key).
  json document = example.body;
  document["zz_unknown"] = 1;
  add("/zz_unknown added", "unknown-field", document, ExpectProblem({400, 422}, FieldRule::kExact, "/zz_unknown"),
      example.name + " zz_unknown");
  if (example.body.is_object() && !example.body.empty()) {
    const auto first = example.body.items().begin();
    const std::string text = Dump(example.body);
    std::string duplicated = "{";  // built by appending: GCC 12 misreads "{" + string (-Wrestrict)
    duplicated.append(json(first.key()).dump()).append(":").append(Dump(first.value())).append(",");
    duplicated.append(text, 1);
    if (seen->insert(duplicated).second) {
      cases->push_back({example.name + " /" + first.key() + " twice", "unknown-field",
                        JsonPost(example.route, duplicated),
                        ExpectProblem({400, 422}, FieldRule::kExact, Member("", first.key()))});
    }
  }
}

}  // namespace drc::hostile
