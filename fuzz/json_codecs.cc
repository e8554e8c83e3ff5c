#include "fuzz/json_codecs.h"

#include "api/controller_codec.h"
#include "api/json_codec.h"

namespace drc::fuzz {
namespace {

template <typename Decoder>
DecodeThenEncode Decoding(Decoder decode) {
  return [decode](const nlohmann::json& document) -> StatusOr<nlohmann::json> {
    auto decoded = decode(document);
    if (!decoded.ok()) return decoded.status();
    return api::Encode(*decoded);
  };
}

}  // namespace

const std::vector<JsonCodec>& JsonCodecs() {
  using namespace api;
  static const std::vector<JsonCodec> codecs = {
      {"tighten request", "/v1/tighten", 200, Decoding(DecodeTightenRequest)},
      {"solve request", "/v1/solve", 200, Decoding(DecodeSolveRequest)},
      {"scenario-count request", "/v1/scenario-count", 200, Decoding(DecodeScenarioCountRequest)},
      {"mmd request", "/v1/mmd", 200, Decoding(DecodeMmdRequest)},
      {"radius request", "/v1/radius", 200, Decoding(DecodeRadiusRequest)},
      {"controller create request", "/v1/controllers", 201, Decoding(DecodeControllerCreateRequest)},
      {"step request", "/v1/controllers/{id}/step", 200, Decoding(DecodeStepRequest)},
      {"reset request", "/v1/controllers/{id}/reset", 200, Decoding(DecodeResetRequest)},
      {"experiment create request", "/v1/experiments", 202, Decoding(DecodeExperimentCreateRequest)},
      {"tighten response", "", 0, Decoding(DecodeTightenResponse)},
      {"solve response", "", 0, Decoding(DecodeSolveResponse)},
      {"scenario-count response", "", 0, Decoding(DecodeScenarioCountResponse)},
      {"mmd response", "", 0, Decoding(DecodeMmdResponse)},
      {"radius response", "", 0, Decoding(DecodeRadiusResponse)},
      {"controller view", "", 0, Decoding(DecodeControllerView)},
      {"controller list", "", 0, Decoding(DecodeControllerList)},
      {"step response", "", 0, Decoding(DecodeStepResponse)},
      {"closed-loop result", "", 0, Decoding(DecodeClosedLoopResult)},
      {"experiment view", "", 0, Decoding(DecodeExperimentView)},
      {"experiment list", "", 0, Decoding(DecodeExperimentList)},
      {"closed-loop run", "", 0, Decoding(DecodeClosedLoopRun)},
  };
  return codecs;
}

}  // namespace drc::fuzz
