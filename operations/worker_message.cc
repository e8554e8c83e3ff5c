#include "operations/worker_message.h"

#include <cmath>
#include <cstring>

namespace drc::operations {

static_assert(sizeof(double) == 8, "the binary part holds 8-byte doubles");

std::string EncodeWorkerMessage(const WorkerMessage& message) {
  std::string payload = message.body.dump();
  if (message.numbers.empty()) return payload;
  const size_t text = payload.size();
  payload.resize(text + 1 + message.numbers.size() * sizeof(double));
  payload[text] = '\0';
  std::memcpy(payload.data() + text + 1, message.numbers.data(), message.numbers.size() * sizeof(double));
  return payload;
}

JsonLimits WorkerMessageLimits(std::string_view payload) {
  JsonLimits limits;
  limits.max_bytes = payload.size() + 1;
  limits.max_depth = kMaxJsonDepth + 1;
  return limits;
}

StatusOr<WorkerMessage> DecodeWorkerMessage(std::string_view payload, const JsonLimits& limits) {
  const size_t end = payload.find('\0');
  const std::string_view text = payload.substr(0, end);
  StatusOr<nlohmann::json> body = ParseJson(text, limits);
  if (!body.ok()) return Status(StatusCode::kInternal, "malformed worker message: " + body.status().ToString());
  WorkerMessage message;
  message.body = std::move(*body);
  if (end == std::string_view::npos) return message;
  const std::string_view binary = payload.substr(end + 1);
  if (binary.empty() || binary.size() % sizeof(double) != 0) {
    return Status(StatusCode::kInternal, "malformed worker message: its binary part has " +
                                             std::to_string(binary.size()) + " bytes, not a positive multiple of 8");
  }
  message.numbers.resize(binary.size() / sizeof(double));
  std::memcpy(message.numbers.data(), binary.data(), binary.size());
  return message;
}

nlohmann::json AppendNumbers(std::span<const double> values, std::vector<double>* numbers) {
  nlohmann::json reference = {{"offset", numbers->size()}, {"count", values.size()}};
  numbers->insert(numbers->end(), values.begin(), values.end());
  return reference;
}

StatusOr<std::vector<double>> ReadNumbers(const nlohmann::json& reference, const std::vector<double>& numbers,
                                          const std::string& what) {
  auto bad = [&what](const std::string& why) {
    return Status(StatusCode::kInternal, "malformed worker message: " + what + " " + why);
  };
  if (!reference.is_object() || reference.size() != 2) return bad("is not a reference {\"offset\", \"count\"}");
  auto offset = reference.find("offset");
  auto count = reference.find("count");
  if (offset == reference.end() || count == reference.end() || !offset->is_number_unsigned() ||
      !count->is_number_unsigned()) {
    return bad("is not a reference {\"offset\", \"count\"} of non-negative integers");
  }
  const std::uint64_t first = offset->get<std::uint64_t>(), length = count->get<std::uint64_t>();
  if (first > numbers.size() || length > numbers.size() - first) {
    return bad("points past the message's " + std::to_string(numbers.size()) + " numbers");
  }
  std::vector<double> values(numbers.begin() + static_cast<std::ptrdiff_t>(first),
                             numbers.begin() + static_cast<std::ptrdiff_t>(first + length));
  for (double value : values) {
    if (!std::isfinite(value)) return bad("holds a number that is not finite");
  }
  return values;
}

}  // namespace drc::operations
