#pragma once

// Seed inputs and libFuzzer dictionaries for the fuzz targets, built from
// the example requests in examples/ (so that the seeds follow the contract
// as it changes; nothing generated is committed) plus a few hand-made
// inputs per target for the corners the examples do not show.

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "common/status.h"

namespace drc::fuzz {

/// The fuzz targets, as fuzz/targets names them (<name>_fuzzer).
inline constexpr std::string_view kFuzzTargets[] = {"expression", "json_decoders",    "idl_codec",
                                                     "frame",      "http_application", "worker_message"};

/// One target's seeds.
struct SeedCorpus {
  /// Fuzz inputs in the target's format.
  std::vector<std::string> inputs;
  /// Tokens for libFuzzer's -dict, raw (not yet quoted).
  std::vector<std::string> dictionary;
};

/// The seeds of `target` (one of kFuzzTargets) from the *.json files of
/// `examples_dir`. Fails with kInvalidArgument for an unknown target and
/// kNotFound when an example cannot be read or decoded.
StatusOr<SeedCorpus> BuildSeedCorpus(std::string_view target, const std::filesystem::path& examples_dir);

/// `tokens` as a libFuzzer dictionary file: one "quoted" token per line,
/// with \\, \" and \xNN escapes.
std::string DictionaryText(const std::vector<std::string>& tokens);

}  // namespace drc::fuzz
