#include "common/json_parse.h"

#include <new>
#include <string>
#include <utility>
#include <vector>

namespace drc {
namespace {

using nlohmann::json;

// Errors echo nlohmann's "last read" token, which for an unterminated string
// is the rest of the body; keep messages to a line.
constexpr size_t kMaxReasonLength = 160;

// nlohmann SAX handler that builds the document like nlohmann's own DOM
// parser, but knows the JSON pointer of the value being read. That turns a
// number overflow (1e999) into a field error, and lets it reject duplicate
// keys (which the DOM parser silently resolves to the last one) and
// over-deep nesting. It also counts against JsonLimits as the values come
// in, so that an oversized document is refused after the first value past a
// limit, not after it has been built.
class DocumentBuilder {
 public:
  using string_t = json::string_t;

  explicit DocumentBuilder(const JsonLimits& limits) : limits_(limits) {}

  bool null() { return Add(nullptr) != nullptr; }
  bool boolean(bool value) { return Add(value) != nullptr; }
  bool number_integer(json::number_integer_t value) { return Add(value) != nullptr; }
  bool number_unsigned(json::number_unsigned_t value) { return Add(value) != nullptr; }
  bool number_float(json::number_float_t value, const string_t&) { return Add(value) != nullptr; }
  bool string(string_t& value) { return Add(std::move(value)) != nullptr; }
  bool binary(json::binary_t& value) { return Add(std::move(value)) != nullptr; }
  bool start_object(size_t) { return Open(json::value_t::object); }
  bool start_array(size_t) { return Open(json::value_t::array); }
  bool end_object() { return Close(); }
  bool end_array() { return Close(); }
  bool key(string_t& name) {
    Frame& top = frames_.back();
    if (top.container->contains(name)) {
      top.key = name;
      failure_ = Status::Invalid(CurrentPointer(), "duplicate field");
      return false;
    }
    top.key = std::move(name);
    return CountNode();
  }
  bool parse_error(size_t position, const std::string&, const json::exception& error) {
    constexpr int kNumberOverflow = 406;  // nlohmann's out_of_range.406
    if (error.id == kNumberOverflow) {
      failure_ = Status::Invalid(CurrentPointer(), "must be a finite number");
      return false;
    }
    std::string reason = error.what();
    size_t colon = reason.find(": ");  // drop "[json.exception...] parse error at line L, column C"
    if (colon != std::string::npos) reason.erase(0, colon + 2);
    if (reason.size() > kMaxReasonLength) reason = reason.substr(0, kMaxReasonLength) + "...";
    failure_ = Status::Invalid("", "malformed JSON at byte " + std::to_string(position) + ": " + reason);
    return false;
  }

  json& root() { return root_; }
  const Status& failure() const { return failure_; }

 private:
  // An open container and, for objects, the key whose value comes next.
  struct Frame {
    json* container;
    std::string key;
  };

  template <typename Value>
  json* Add(Value&& value) {
    if (frames_.empty()) {
      root_ = json(std::forward<Value>(value));
      return &root_;
    }
    Frame& top = frames_.back();
    if (top.container->is_array()) {
      if (top.container->size() >= limits_.max_array_items) {
        failure_ = Status(StatusCode::kResourceExhausted,
                          "has more than " + std::to_string(limits_.max_array_items) + " entries",
                          PointerOfFrames(frames_.size() - 1));
        return nullptr;
      }
      top.container->push_back(json(std::forward<Value>(value)));
      return &top.container->back();
    }
    json& slot = (*top.container)[top.key];
    slot = json(std::forward<Value>(value));
    return &slot;
  }
  bool Open(json::value_t type) {
    if (frames_.size() >= static_cast<size_t>(limits_.max_depth)) {
      failure_ = Status::Invalid(CurrentPointer(),
                                 "nesting is deeper than " + std::to_string(limits_.max_depth) + " levels");
      return false;
    }
    if (!CountNode()) return false;
    json* container = Add(type);
    if (container == nullptr) return false;
    frames_.push_back(Frame{container, ""});
    return true;
  }
  bool Close() {
    // push_back leaves up to half an array's capacity unused; give it back
    // so that the document costs what it holds.
    if (json& closed = *frames_.back().container; closed.is_array()) {
      json::array_t& items = closed.get_ref<json::array_t&>();
      if (items.capacity() > items.size() + items.size() / 8 + 8) items.shrink_to_fit();
    }
    frames_.pop_back();
    return true;
  }
  bool CountNode() {
    if (++nodes_ <= limits_.max_nodes) return true;
    failure_ = Status(StatusCode::kResourceExhausted,
                      "the document has more than " + std::to_string(limits_.max_nodes) +
                          " arrays, objects and object members",
                      CurrentPointer());
    return false;
  }
  // Pointer of the value about to be added. An array's open child has
  // already been appended, so its index is size - 1; the next one is size.
  std::string CurrentPointer() const { return PointerOfFrames(frames_.size()); }
  // The pointer through the first `depth` open containers only:
  // PointerOfFrames(frames_.size() - 1) is the innermost container's own.
  std::string PointerOfFrames(size_t depth) const {
    std::string pointer;
    for (size_t i = 0; i < depth; ++i) {
      const Frame& frame = frames_[i];
      pointer += '/';
      if (frame.container->is_array()) {
        size_t index = frame.container->size() - (i + 1 < frames_.size() ? 1 : 0);
        pointer += std::to_string(index);
      } else {
        pointer += JsonPointerToken(frame.key);
      }
    }
    return pointer;
  }

  JsonLimits limits_;
  json root_;
  std::vector<Frame> frames_;
  size_t nodes_ = 0;
  Status failure_;
};

}  // namespace

StatusOr<json> ParseJson(std::string_view text, size_t max_bytes) {
  JsonLimits limits;
  limits.max_bytes = max_bytes;
  return ParseJson(text, limits);
}

StatusOr<json> ParseJson(std::string_view text, const JsonLimits& limits) {
  if (text.size() > limits.max_bytes) {
    return Status(StatusCode::kResourceExhausted, "JSON text of " + std::to_string(text.size()) +
                                                      " bytes exceeds the limit of " +
                                                      std::to_string(limits.max_bytes) + " bytes");
  }
  try {
    DocumentBuilder builder(limits);
    bool parsed = json::sax_parse(text.begin(), text.end(), &builder, json::input_format_t::json,
                                  /*strict=*/true, /*ignore_comments=*/false);
    if (!builder.failure().ok()) return builder.failure();
    if (!parsed) return Status::Invalid("", "malformed JSON");
    return std::move(builder.root());
  } catch (const std::bad_alloc&) {
    return Status(StatusCode::kResourceExhausted, "out of memory while parsing JSON");
  } catch (const std::exception& error) {
    return Status::Invalid("", std::string("malformed JSON: ") + error.what());
  }
}

// RFC 6901: '~' and '/' inside a key would otherwise change the path's meaning.
std::string JsonPointerToken(std::string_view key) {
  std::string token;
  token.reserve(key.size());
  for (char c : key) {
    if (c == '~') {
      token += "~0";
    } else if (c == '/') {
      token += "~1";
    } else {
      token += c;
    }
  }
  return token;
}


}  // namespace drc
