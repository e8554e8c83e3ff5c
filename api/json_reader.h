#pragma once

// The strict JSON reader behind every JSON codec of the api layer (the
// stateless requests of api/json_codec.h, the controller and experiment
// requests of api/controller_codec.h): a cursor on one JSON value and its
// JSON pointer that turns every shape problem into Status::Invalid at that
// pointer with a short lower-case message ("is required", "unknown field",
// "must be a finite number", ...).
//
// A reader for an absent field is inactive: every read on it is a no-op
// that leaves the target (the model's default) untouched, so optional
// fields need no special code. Only the first failure of a decode is kept
// (it is the one the caller can act on; later ones are often its
// consequences), and after it every reader turns inactive, so decoders need
// not test for errors between reads; they only guard code that indexes
// decoded data.

#include <climits>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "api/model.h"
#include "common/status.h"

namespace drc::api::json_reader {

/// A closed or open interval a number must lie in; the error message is
/// derived from it.
struct Range {
  double lower = -std::numeric_limits<double>::infinity();  ///< lower end
  double upper = std::numeric_limits<double>::infinity();   ///< upper end
  bool lower_open = false;  ///< excludes `lower`
  bool upper_open = false;  ///< excludes `upper`

  /// Whether `value` lies in the interval.
  bool Contains(double value) const;
  /// "must be >= 0", "must be in (0, 1)", ...
  std::string Message() const;
};
/// Any finite number.
inline constexpr Range kAnyNumber{};
/// [0, inf).
inline constexpr Range kNonNegative{0, std::numeric_limits<double>::infinity(), false, false};
/// (0, inf).
inline constexpr Range kPositive{0, std::numeric_limits<double>::infinity(), true, false};
/// (0, 1).
inline constexpr Range kOpenUnitInterval{0, 1, true, true};
/// [0, 1].
inline constexpr Range kUnitInterval{0, 1, false, false};

/// Bounds of an integer field.
struct IntegerRange {
  std::int64_t lower = INT_MIN;  ///< smallest allowed value
  std::int64_t upper = INT_MAX;  ///< largest allowed value

  /// Whether `value` is in [lower, upper].
  bool Contains(std::int64_t value) const { return value >= lower && value <= upper; }
  /// Names only the violated bound when the other one is int's limit.
  std::string Message(std::int64_t value) const;
};
/// [0, INT_MAX].
inline constexpr IntegerRange kNonNegativeInteger{0, INT_MAX};
/// [1, INT_MAX].
inline constexpr IntegerRange kPositiveInteger{1, INT_MAX};

/// Array sizes: a minimum and a maximum number of items.
struct SizeRange {
  std::size_t min = 0;                                          ///< fewest items
  std::size_t max = std::numeric_limits<std::size_t>::max();    ///< most items
};
/// Any length, empty included.
inline constexpr SizeRange kAnySize{};
/// At least one item.
inline constexpr SizeRange kNonEmpty{1};

/// How a decode treats numbers that are not finite. Requests must be finite
/// ("must be a finite number"); responses may carry them, because a
/// diverged solve can legitimately report a NaN objective, which JSON only
/// carries as null: under kAllowNonFinite a null number reads as NaN and a
/// non-finite one (built in memory) is kept, range checks skipped.
enum class NumberPolicy { kFinite, kAllowNonFinite };

/// State shared by every reader of one decode: the number policy and the
/// first failure.
class DecodeContext {
 public:
  /// A context that has not failed.
  explicit DecodeContext(NumberPolicy policy) : policy_(policy) {}

  /// Records the failure unless one is already recorded.
  void Fail(const std::string& pointer, std::string message);
  /// Records `status` (already carrying its field) unless a failure is recorded.
  void Fail(Status status);
  /// Whether a failure is recorded.
  bool failed() const { return !status_.ok(); }
  /// The policy for numbers.
  NumberPolicy policy() const { return policy_; }
  /// Ok, or the first failure.
  const Status& status() const { return status_; }

 private:
  NumberPolicy policy_;
  Status status_;
};

/// A cursor on one JSON value (or on an absent field) and its pointer.
class Reader {
 public:
  /// `value` may be null (an absent field); `context` must outlive the reader.
  Reader(const nlohmann::json* value, std::string pointer, DecodeContext* context)
      : value_(value), pointer_(std::move(pointer)), context_(context) {}

  /// Present and no failure so far.
  bool active() const { return value_ != nullptr && !context_->failed(); }
  /// Some read of this decode failed.
  bool failed() const { return context_->failed(); }
  /// The JSON pointer of this value.
  const std::string& pointer() const { return pointer_; }
  /// The value itself; only valid when active().
  const nlohmann::json& value() const { return *value_; }

  /// Fails at this pointer.
  void Fail(std::string message) const { context_->Fail(pointer_, std::move(message)); }
  /// Fails with `message` when the field is present and `condition` false.
  void Check(bool condition, std::string message) const;
  /// Fails when the field is present at all.
  void Forbid(std::string message) const { Check(false, std::move(message)); }

  /// True for an object; fails ("must be an object") otherwise.
  bool IsObject() const;
  /// Fails at the first key not in `names` ("unknown field"). Objects are
  /// strict because a misspelt optional field would otherwise be silently
  /// ignored and its default used instead.
  bool AllowOnly(std::initializer_list<std::string_view> names) const;
  /// IsObject() && AllowOnly(names).
  bool StrictObject(std::initializer_list<std::string_view> names) const;
  /// Whether the object has the key.
  bool Has(std::string_view name) const;
  /// The member `name` (inactive when absent).
  Reader Field(std::string_view name) const;
  /// The member `name`; fails ("is required") when absent.
  Reader Required(std::string_view name) const;
  /// Array element `index` (inactive when out of range).
  Reader Element(std::size_t index) const;

  /// True for an array within `size`; fails otherwise.
  bool IsArray(SizeRange size) const;
  /// Reads each element with `read_element(const Reader&, T*)`.
  template <typename T, typename ReadElement>
  void ReadArray(std::vector<T>* target, SizeRange size, ReadElement read_element) const {
    if (!IsArray(size)) return;
    std::vector<T> items(value_->size());
    for (std::size_t i = 0; i < items.size() && !failed(); ++i) read_element(Element(i), &items[i]);
    if (!failed()) *target = std::move(items);
  }
  /// Reads an array of numbers in `range`, without a Reader per element:
  /// scenario sets run to hundreds of thousands of numbers, and an
  /// element's pointer is only built for its error.
  void ReadNumbers(Vector* target, SizeRange size, Range range = kAnyNumber) const;
  /// Reads a non-ragged matrix: `rows` items, each a non-empty array of
  /// `columns` numbers, all as long as row 0.
  void ReadMatrix(Matrix* target, SizeRange rows, SizeRange columns = kNonEmpty) const;
  /// Reads an array of booleans.
  void ReadBooleans(std::vector<bool>* target, SizeRange size) const;

  /// Decodes a nested object with `decode(const Reader&, T*)`.
  template <typename T, typename DecodeFunction>
  void Decode(T* target, DecodeFunction decode) const {
    if (active()) decode(*this, target);
  }
  /// Decodes an optional nested object (emplaced when present).
  template <typename T, typename DecodeFunction>
  void Decode(std::optional<T>* target, DecodeFunction decode) const {
    if (active()) decode(*this, &target->emplace());
  }
  /// Decodes with an exported decoder `StatusOr<T>(const json&, const
  /// std::string& pointer)` (DecodeConstraint, DecodeMethod).
  template <typename T, typename ExternalDecoder>
  void DecodeExternal(T* target, ExternalDecoder decode) const {
    if (!active()) return;
    StatusOr<T> decoded = decode(*value_, pointer_);
    if (!decoded.ok()) return context_->Fail(decoded.status());
    *target = std::move(*decoded);
  }

  /// Reads a number in `range` (null is NaN under kAllowNonFinite).
  void ReadNumber(double* target, Range range = kAnyNumber) const;
  /// Reads an optional number (set only when present).
  void ReadNumber(std::optional<double>* target, Range range = kAnyNumber) const;
  /// Reads an integer in `range`. 3.0 is accepted as 3 (some encoders write
  /// every number as a double); out-of-range values saturate, so that the
  /// range check reports them ("must be <= 64").
  void ReadInteger(int* target, IntegerRange range = {}) const;
  /// Reads a 64-bit integer in `range`.
  void ReadInteger(std::int64_t* target, IntegerRange range) const;
  /// Reads an optional 64-bit integer in `range`.
  void ReadInteger(std::optional<std::int64_t>* target, IntegerRange range) const;
  /// Reads a non-negative integer up to 2^64 - 1.
  void ReadUnsigned(std::uint64_t* target) const;
  /// Reads true or false; anything else fails with `not_boolean`. The two
  /// codecs word it differently and an error message is part of what a
  /// client sees: the stateless requests say "must be a boolean", the
  /// controller and experiment requests "must be true or false".
  void ReadBoolean(bool* target, const char* not_boolean = "must be true or false") const;
  /// Reads a non-empty string: strings in the model are names or
  /// expressions, and an empty one is never meant.
  void ReadString(std::string* target) const;
  /// Reads an optional non-empty string (set only when present).
  void ReadString(std::optional<std::string>* target) const;
  /// Reads a string, empty allowed.
  void ReadText(std::string* target) const;
  /// Reads an optional string, empty allowed.
  void ReadText(std::optional<std::string>* target) const;
  /// Reads one of `names`.
  void ReadEnum(std::string* target, std::initializer_list<std::string_view> names) const;

 private:
  std::optional<std::string> ToNumber(const nlohmann::json& value, Range range, double* number) const;
  std::optional<std::string> SizeProblem(std::size_t size, SizeRange range) const;

  const nlohmann::json* value_;
  std::string pointer_;
  DecodeContext* context_;
};

/// Runs `decode(const Reader&, T*)` on `value` (found at `pointer` of the
/// document) and turns the context's verdict into a StatusOr.
template <typename T, typename DecodeFunction>
StatusOr<T> DecodeDocument(const nlohmann::json& value, const std::string& pointer, NumberPolicy policy,
                           DecodeFunction decode) {
  DecodeContext context(policy);
  T result{};
  decode(Reader(&value, pointer, &context), &result);
  if (context.failed()) return context.status();
  return result;
}

/// "has K entries".
std::string Entries(std::size_t count);

}  // namespace drc::api::json_reader
