#pragma once

// The rules a hostile case's answer is held to (tests/hostile/hostile_cases.h).
// Each returns a function that answers an ok Status when the response obeys
// the rule and otherwise Broken's Status: one line saying why not.

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/status.h"
#include "tests/hostile/raw_http.h"

namespace drc::hostile {

/// A check of one response: ok when it passes.
using Check = std::function<Status(const RawResponse& response)>;

/// An answer that breaks its rule: kInternal (drcd's fault, not the
/// suite's), message "contract broken: `why`", and the problem's `field`
/// when the rule broken is about it.
Status Broken(std::string why, std::string field = "");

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

/// The rule for an answer that must be a success: 2xx, a JSON body (when
/// there is one) with no null unless the answer reports a non-optimal solve
/// status. Also the warm-up's check of every example.
Status CheckSuccess(const RawResponse& response);

/// A success (CheckSuccess) or, failing that, what `otherwise` accepts.
Check SuccessOr(Check otherwise);

/// Exactly a success.
Check ExpectSuccess();

/// `check`, and the answer must have come within `seconds` of the connect.
Check Within(double seconds, Check check);

/// The answer's JSON body, or null when it is not JSON.
nlohmann::json ParseBody(const RawResponse& response);

}  // namespace drc::hostile
