#pragma once

// Test support: the requests in examples/ as parsed JSON, for the decoder
// tests that check the examples stay accepted and edit them into bad ones.
// Needs DRC_SOURCE_DIR (every layer test target defines it).

#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "api/json_codec.h"

namespace drc::api::testing {

/// examples/`name` parsed by ParseJson; a test failure (and null) when it
/// does not parse.
inline nlohmann::json ExampleRequest(const std::string& name) {
  std::ifstream file(std::string(DRC_SOURCE_DIR) + "/examples/" + name);
  std::stringstream text;
  text << file.rdbuf();
  StatusOr<nlohmann::json> parsed = ParseJson(text.str());
  EXPECT_TRUE(parsed.ok()) << name;
  return parsed.ok() ? *parsed : nlohmann::json();
}

}  // namespace drc::api::testing
