#pragma once

// Strict, bounded JSON parsing: the one entry point through which every
// JSON text from outside (HTTP bodies, command-line files, worker jobs)
// becomes a document. It streams the text and refuses, at the value that
// breaks them, what would make a document cost memory out of proportion to
// the text, and it names the field of every failure. No request model here:
// the HTTP layer and the clients use it without linking the solvers.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "common/status.h"

namespace drc {

/// Default cap on JSON text size: large enough for tens of thousands of
/// scenarios, small enough that one request cannot exhaust the daemon.
inline constexpr size_t kDefaultMaxJsonBytes = size_t{8} << 20;

/// Deepest array/object nesting ParseJson accepts. Real requests nest under
/// ten levels; the cap keeps recursive code downstream (copy, dump, compare)
/// away from stack exhaustion on hostile input.
inline constexpr int kMaxJsonDepth = 128;

/// What ParseJson refuses while it streams, before the document costs
/// memory: nlohmann's DOM spends about 16 bytes per value and 60 more per
/// array, object or member, so "[0]," (4 bytes of text) costs 80 bytes;
/// the counts below keep a document within a small multiple of its text.
struct JsonLimits {
  /// Longest text (checked before any parsing work).
  size_t max_bytes = kDefaultMaxJsonBytes;
  /// Deepest array/object nesting.
  int max_depth = kMaxJsonDepth;
  /// Most items of any one array.
  size_t max_array_items = SIZE_MAX;
  /// Most arrays, objects and object members in the whole document.
  size_t max_nodes = SIZE_MAX;
};

/// Parses `text` as one strict JSON document within `limits` (see the
/// overload below for the rules and its failures).
StatusOr<nlohmann::json> ParseJson(std::string_view text, const JsonLimits& limits);

/// Parses `text` as one strict JSON document (no comments, no trailing data,
/// no duplicate keys, valid UTF-8). Failures: kResourceExhausted when `text`
/// is longer than `max_bytes` (checked before any parsing work); otherwise
/// invalid-argument, either at the field holding an out-of-range number
/// ("must be a finite number", e.g. 1e999), at a repeated key ("duplicate
/// field"), at an over-deep container, or with field "" and
/// "malformed JSON at byte K: ..." for syntax errors.
StatusOr<nlohmann::json> ParseJson(std::string_view text,
                                   size_t max_bytes = kDefaultMaxJsonBytes);

/// `key` as one RFC 6901 JSON pointer token ('~' -> "~0", '/' -> "~1"), so
/// that a key holding either cannot change a pointer's meaning.
std::string JsonPointerToken(std::string_view key);

}  // namespace drc
