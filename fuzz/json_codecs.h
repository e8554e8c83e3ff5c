#pragma once

// Every JSON codec of the request model (api/json_codec.h,
// api/controller_codec.h) in one table, each behind the same signature, so
// that the JSON decoder contract walks all of them and the HTTP contract
// routes drcd's JSON routes to the request codecs.

#include <functional>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/status.h"

namespace drc::fuzz {

/// Decodes a document with one type's decoder and, when it accepts it,
/// answers api::Encode of the decoded value; otherwise the decoder's Status.
using DecodeThenEncode = std::function<StatusOr<nlohmann::json>(const nlohmann::json& document)>;

/// One request or response type of the model.
struct JsonCodec {
  /// "tighten request", "controller view", ...: what the contracts report.
  std::string_view name;
  /// For a request: drcd's POST route whose body it is, "{id}" standing
  /// for one path segment ("/v1/controllers/{id}/step"). Empty for a response.
  std::string_view route;
  /// For a request: the HTTP status drcd answers a success with; 0 for a response.
  int success_status;
  /// The type's decoder followed by its encoder.
  DecodeThenEncode decode_then_encode;
};

/// Every request type (each with its route), then every response type.
/// Built once; never fails.
const std::vector<JsonCodec>& JsonCodecs();

}  // namespace drc::fuzz
