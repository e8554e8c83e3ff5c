#pragma once

// The rules a hostile case's answer is held to (tests/hostile/hostile_cases.h).
// Each returns a function that answers "" when the response obeys the rule
// and one line saying why not otherwise.

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/hostile/raw_http.h"

namespace drc::hostile {

/// A check of one response: "" when it passes.
using Check = std::function<std::string(const RawResponse& response)>;

/// How a problem's `field` must relate to the request.
enum class FieldRule {
  kAny,         ///< no requirement on `field`
  kExact,       ///< `field` equals the pointer
  kUnder,       ///< `field` is the pointer or a pointer inside it
  kInDocument,  ///< `field` points into the request: it or its parent resolves
                ///< in the sent JSON, or it is a /headers/... pointer
};

/// A 4xx application/problem+json whose body's `status` equals the HTTP
/// status. `statuses` empty: any 4xx; otherwise one of them. `pointer` is
/// the field for kExact and kUnder, `document` the sent JSON for kInDocument.
/// `headers` must be present in the answer (e.g. "Allow").
Check ExpectProblem(std::vector<int> statuses, FieldRule rule, std::string pointer = "",
                    nlohmann::json document = nullptr, std::vector<std::string> headers = {});

/// A success (CheckSuccess in hostile_cases.h) or, failing that, what
/// `otherwise` accepts.
Check SuccessOr(Check otherwise);

/// Exactly a success.
Check ExpectSuccess();

/// `check`, and the answer must have come within `seconds` of the connect.
Check Within(double seconds, Check check);

/// The answer's JSON body, or null when it is not JSON.
nlohmann::json ParseBody(const RawResponse& response);

}  // namespace drc::hostile
