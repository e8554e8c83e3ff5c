#include "fuzz/json_decoder_contract.h"

#include <exception>
#include <optional>
#include <utility>

#include <nlohmann/json.hpp>

#include "common/json_parse.h"
#include "fuzz/json_codecs.h"
#include "server/http/problem.h"

namespace drc::fuzz {
namespace {

using nlohmann::json;

// Re-encoded documents carry defaults the input left out; room for them.
constexpr size_t kReparseLimitBytes = drc::kDefaultMaxJsonBytes * 4;

bool IsClientFailure(StatusCode code) {
  return code == StatusCode::kInvalidArgument || code == StatusCode::kResourceExhausted;
}

// Whether `pointer` (a valid RFC 6901 pointer) resolves in `document`, or
// its parent does (a required member or an element that is absent).
bool NamesValueOrAbsentChild(const json& document, const std::string& pointer) {
  if (pointer.empty()) return true;
  try {
    const json::json_pointer path(pointer);
    return document.contains(path) || document.contains(path.parent_pointer());
  } catch (const std::exception&) {
    // nlohmann refuses e.g. "/a/01" as an array index: not resolvable.
    return false;
  }
}

Status CheckFailure(std::string_view what, const Status& status, const json* document) {
  if (!IsClientFailure(status.code())) {
    return ContractBroken(std::string(what) + " failed with " + status.ToString() + ": a client's input is a 4xx",
                          status.field());
  }
  if (!http::IsJsonPointer(status.field())) {
    return ContractBroken(std::string(what) + " names '" + status.field() + "', which is not a JSON pointer",
                          status.field());
  }
  if (document != nullptr && !NamesValueOrAbsentChild(*document, status.field())) {
    return ContractBroken(std::string(what) + " names " + status.field() +
                              ", which is neither in the document nor a member of it: " + status.ToString(),
                          status.field());
  }
  return Status();
}

std::optional<std::string> Dump(const json& value) {
  try {
    return value.dump();
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

Status CheckCodec(const JsonCodec& codec, const json& document, std::vector<std::string>* accepted) {
  const std::string name(codec.name);
  const StatusOr<json> encoded = codec.decode_then_encode(document);
  if (!encoded.ok()) return CheckFailure(name + " decoder", encoded.status(), &document);
  if (accepted != nullptr) accepted->push_back(name);

  const std::optional<std::string> text = Dump(*encoded);
  if (!text) return ContractBroken(name + ": Encode produced a string that is not UTF-8");
  const StatusOr<json> reparsed = drc::ParseJson(*text, kReparseLimitBytes);
  if (!reparsed.ok()) {
    return ContractBroken(name + ": ParseJson refuses Encode's text: " + reparsed.status().ToString(),
                          reparsed.status().field());
  }
  const StatusOr<json> again = codec.decode_then_encode(*reparsed);
  if (!again.ok()) {
    return ContractBroken(
        name + " decoder refuses what Encode wrote: " + again.status().ToString() + " in " + text->substr(0, 300),
        again.status().field());
  }
  const std::optional<std::string> text_again = Dump(*again);
  if (text_again != text) {
    return ContractBroken(name + ": decode(encode(x)) encodes differently:\n  " + text->substr(0, 300) + "\n  " +
                          text_again.value_or("<not UTF-8>").substr(0, 300));
  }
  return Status();
}

}  // namespace

Status CheckJsonDecoderContract(std::string_view text, std::vector<std::string>* accepted) {
  const StatusOr<json> parsed = drc::ParseJson(text);
  if (!parsed.ok()) return CheckFailure("ParseJson", parsed.status(), nullptr);
  const json& document = *parsed;
  // Every codec sees the document, also after one broke its contract, so
  // that `accepted` names every decoder that accepts it.
  Status first_broken;
  for (const JsonCodec& codec : JsonCodecs()) {
    Status status = CheckCodec(codec, document, accepted);
    if (first_broken.ok()) first_broken = std::move(status);
  }
  return first_broken;
}

}  // namespace drc::fuzz
