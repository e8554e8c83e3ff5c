#include "fuzz/worker_message_contract.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

#include "fuzz/contract_status.h"
#include "operations/worker_message.h"

namespace drc::fuzz {
namespace {

using operations::WorkerMessage;

constexpr std::string_view kMalformed = "malformed worker message: ";

bool IsMalformed(const Status& status) {
  return status.code() == StatusCode::kInternal && status.message().rfind(kMalformed, 0) == 0;
}

bool SameNumbers(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

// ReadNumbers on `reference` against what its offset and count promise.
Status CheckReference(const nlohmann::json& reference, const std::vector<double>& numbers) {
  const StatusOr<std::vector<double>> values = operations::ReadNumbers(reference, numbers, "/x");
  if (!values.ok()) {
    if (!IsMalformed(values.status()) || values.status().message().find("/x") == std::string::npos) {
      return ContractBroken("ReadNumbers failed with " + values.status().ToString() +
                            ", not internal \"malformed worker message: ...\" naming what it read");
    }
    return Status();
  }
  const std::uint64_t offset = reference.at("offset").get<std::uint64_t>();
  const std::uint64_t count = reference.at("count").get<std::uint64_t>();
  if (values->size() != count || offset + count > numbers.size()) {
    return ContractBroken("ReadNumbers returned " + std::to_string(values->size()) + " numbers for count " +
                          std::to_string(count));
  }
  for (std::uint64_t i = 0; i < count; ++i) {
    const double value = (*values)[static_cast<size_t>(i)];
    if (!std::isfinite(value) || std::memcmp(&value, &numbers[static_cast<size_t>(offset + i)], sizeof value) != 0) {
      return ContractBroken("ReadNumbers returned another number than entry " + std::to_string(offset + i));
    }
  }
  return Status();
}

}  // namespace

Status CheckWorkerMessageContract(std::string_view payload) {
  const StatusOr<WorkerMessage> message = operations::DecodeWorkerMessage(payload, operations::WorkerMessageLimits(payload));
  if (!message.ok()) {
    if (!IsMalformed(message.status())) {
      return ContractBroken("DecodeWorkerMessage failed with " + message.status().ToString() +
                            ", not internal \"malformed worker message: ...\"");
    }
    return Status();
  }
  const std::string encoded = operations::EncodeWorkerMessage(*message);
  const StatusOr<WorkerMessage> again = operations::DecodeWorkerMessage(encoded, operations::WorkerMessageLimits(encoded));
  if (!again.ok()) {
    return ContractBroken("DecodeWorkerMessage refuses what EncodeWorkerMessage wrote: " + again.status().ToString());
  }
  if (again->body != message->body || !SameNumbers(again->numbers, message->numbers)) {
    return ContractBroken("DecodeWorkerMessage(EncodeWorkerMessage(message)) is another message");
  }
  if (Status held = CheckReference(message->body, message->numbers); !held.ok()) return held;
  if (!message->body.is_structured()) return Status();
  for (const nlohmann::json& member : message->body) {
    if (Status held = CheckReference(member, message->numbers); !held.ok()) return held;
    if (!member.is_structured()) continue;
    for (const nlohmann::json& inner : member) {
      if (Status held = CheckReference(inner, message->numbers); !held.ok()) return held;
    }
  }
  return Status();
}

}  // namespace drc::fuzz
