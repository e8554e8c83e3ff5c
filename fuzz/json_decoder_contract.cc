#include "fuzz/json_decoder_contract.h"

#include <exception>

#include <nlohmann/json.hpp>

#include "api/controller_codec.h"
#include "api/json_codec.h"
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

Violation CheckFailure(std::string_view what, const Status& status, const json* document) {
  if (!IsClientFailure(status.code())) {
    return std::string(what) + " failed with " + status.ToString() + ": a client's input is a 4xx";
  }
  if (!http::IsJsonPointer(status.field())) {
    return std::string(what) + " names '" + status.field() + "', which is not a JSON pointer";
  }
  if (document != nullptr && !NamesValueOrAbsentChild(*document, status.field())) {
    return std::string(what) + " names " + status.field() + ", which is neither in the document nor a member of it: " +
           status.ToString();
  }
  return std::nullopt;
}

std::optional<std::string> Dump(const json& value) {
  try {
    return value.dump();
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

template <typename T, typename Decoder>
Violation CheckDecoder(std::string_view name, const json& document, Decoder decode,
                       std::vector<std::string>* accepted) {
  const StatusOr<T> decoded = decode(document);
  if (!decoded.ok()) return CheckFailure(std::string(name) + " decoder", decoded.status(), &document);
  if (accepted != nullptr) accepted->emplace_back(name);

  const std::optional<std::string> text = Dump(api::Encode(*decoded));
  if (!text) return std::string(name) + ": Encode produced a string that is not UTF-8";
  const StatusOr<json> reparsed = drc::ParseJson(*text, kReparseLimitBytes);
  if (!reparsed.ok()) return std::string(name) + ": ParseJson refuses Encode's text: " + reparsed.status().ToString();
  const StatusOr<T> again = decode(*reparsed);
  if (!again.ok()) {
    return std::string(name) + " decoder refuses what Encode wrote: " + again.status().ToString() + " in " +
           text->substr(0, 300);
  }
  const std::optional<std::string> text_again = Dump(api::Encode(*again));
  if (text_again != text) {
    return std::string(name) + ": decode(encode(x)) encodes differently:\n  " + text->substr(0, 300) + "\n  " +
           text_again.value_or("<not UTF-8>").substr(0, 300);
  }
  return std::nullopt;
}

}  // namespace

Violation CheckJsonDecoderContract(std::string_view text, std::vector<std::string>* accepted) {
  const StatusOr<json> parsed = drc::ParseJson(text);
  if (!parsed.ok()) return CheckFailure("ParseJson", parsed.status(), nullptr);
  const json& document = *parsed;
  using namespace api;
  // Every request and response type the codecs know, in the order of
  // api/json_codec.h and api/controller_codec.h.
  const Violation violations[] = {
      CheckDecoder<TightenRequest>("tighten request", document, DecodeTightenRequest, accepted),
      CheckDecoder<SolveRequest>("solve request", document, DecodeSolveRequest, accepted),
      CheckDecoder<ScenarioCountRequest>("scenario-count request", document, DecodeScenarioCountRequest, accepted),
      CheckDecoder<MmdRequest>("mmd request", document, DecodeMmdRequest, accepted),
      CheckDecoder<RadiusRequest>("radius request", document, DecodeRadiusRequest, accepted),
      CheckDecoder<TightenResponse>("tighten response", document, DecodeTightenResponse, accepted),
      CheckDecoder<SolveResponse>("solve response", document, DecodeSolveResponse, accepted),
      CheckDecoder<ScenarioCountResponse>("scenario-count response", document, DecodeScenarioCountResponse, accepted),
      CheckDecoder<MmdResponse>("mmd response", document, DecodeMmdResponse, accepted),
      CheckDecoder<RadiusResponse>("radius response", document, DecodeRadiusResponse, accepted),
      CheckDecoder<ControllerCreateRequest>("controller create request", document, DecodeControllerCreateRequest,
                                            accepted),
      CheckDecoder<StepRequest>("step request", document, DecodeStepRequest, accepted),
      CheckDecoder<ResetRequest>("reset request", document, DecodeResetRequest, accepted),
      CheckDecoder<ExperimentCreateRequest>("experiment create request", document, DecodeExperimentCreateRequest,
                                            accepted),
      CheckDecoder<ControllerView>("controller view", document, DecodeControllerView, accepted),
      CheckDecoder<ControllerList>("controller list", document, DecodeControllerList, accepted),
      CheckDecoder<StepResponse>("step response", document, DecodeStepResponse, accepted),
      CheckDecoder<ClosedLoopResultModel>("closed-loop result", document, DecodeClosedLoopResult, accepted),
      CheckDecoder<ExperimentView>("experiment view", document, DecodeExperimentView, accepted),
      CheckDecoder<ExperimentList>("experiment list", document, DecodeExperimentList, accepted),
      CheckDecoder<ClosedLoopRunModel>("closed-loop run", document, DecodeClosedLoopRun, accepted),
  };
  for (const Violation& violation : violations) {
    if (violation) return violation;
  }
  return std::nullopt;
}

}  // namespace drc::fuzz
