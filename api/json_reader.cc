#include "api/json_reader.h"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "common/json_parse.h"

namespace drc::api::json_reader {
namespace {

using nlohmann::json;

// Shortest text that reads back as `value`.
std::string NumberText(double value) {
  char buffer[32];
  auto [end, error] = std::to_chars(buffer, buffer + sizeof buffer, value);
  return error == std::errc() ? std::string(buffer, end) : std::to_string(value);
}

std::string Join(std::initializer_list<std::string_view> names) {
  std::string text;
  for (std::string_view name : names) {
    if (!text.empty()) text += ", ";
    text += name;
  }
  return text;
}

// Accepts 3 and 3.0; saturates out-of-range values so that range checks report them.
std::optional<std::int64_t> ToInteger(const json& value) {
  if (value.is_number_unsigned()) {
    auto unsigned_value = value.get<std::uint64_t>();
    return unsigned_value > std::uint64_t{INT64_MAX} ? INT64_MAX : static_cast<std::int64_t>(unsigned_value);
  }
  if (value.is_number_integer()) return value.get<std::int64_t>();
  if (!value.is_number_float()) return std::nullopt;
  double number = value.get<double>();
  if (!std::isfinite(number) || number != std::floor(number)) return std::nullopt;
  if (number >= 9.0e18) return INT64_MAX;
  if (number <= -9.0e18) return INT64_MIN;
  return static_cast<std::int64_t>(number);
}

}  // namespace

bool Range::Contains(double value) const {
  bool above = lower_open ? value > lower : value >= lower;
  bool below = upper_open ? value < upper : value <= upper;
  return above && below;
}

std::string Range::Message() const {
  if (std::isfinite(lower) && std::isfinite(upper)) {
    return std::string("must be in ") + (lower_open ? "(" : "[") + NumberText(lower) + ", " + NumberText(upper) +
           (upper_open ? ")" : "]");
  }
  if (std::isfinite(lower)) return std::string("must be ") + (lower_open ? "> " : ">= ") + NumberText(lower);
  return std::string("must be ") + (upper_open ? "< " : "<= ") + NumberText(upper);
}

std::string IntegerRange::Message(std::int64_t value) const {
  if (value < lower && upper == INT_MAX) return "must be >= " + std::to_string(lower);
  if (value > upper && lower == INT_MIN) return "must be <= " + std::to_string(upper);
  return "must be between " + std::to_string(lower) + " and " + std::to_string(upper);
}

void DecodeContext::Fail(const std::string& pointer, std::string message) {
  if (status_.ok()) status_ = Status::Invalid(pointer, std::move(message));
}

void DecodeContext::Fail(Status status) {
  if (status_.ok() && !status.ok()) status_ = std::move(status);
}

void Reader::Check(bool condition, std::string message) const {
  if (active() && !condition) Fail(std::move(message));
}

bool Reader::IsObject() const {
  if (!active()) return false;
  if (value_->is_object()) return true;
  Fail("must be an object");
  return false;
}

bool Reader::AllowOnly(std::initializer_list<std::string_view> names) const {
  if (!active()) return false;
  for (const auto& [key, unused] : value_->items()) {
    bool known = false;
    for (std::string_view name : names) known = known || key == name;
    if (!known) {
      Field(key).Fail("unknown field");
      return false;
    }
  }
  return true;
}

bool Reader::StrictObject(std::initializer_list<std::string_view> names) const {
  return IsObject() && AllowOnly(names);
}

bool Reader::Has(std::string_view name) const { return active() && value_->is_object() && value_->contains(name); }

Reader Reader::Field(std::string_view name) const {
  const json* child = nullptr;
  if (active() && value_->is_object()) {
    auto found = value_->find(name);
    if (found != value_->end()) child = &*found;
  }
  return Reader(child, pointer_ + "/" + JsonPointerToken(name), context_);
}

Reader Reader::Required(std::string_view name) const {
  Reader child = Field(name);
  if (active() && child.value_ == nullptr) child.Fail("is required");
  return child;
}

Reader Reader::Element(std::size_t index) const {
  bool inside = active() && value_->is_array() && index < value_->size();
  return Reader(inside ? &(*value_)[index] : nullptr, pointer_ + "/" + std::to_string(index), context_);
}

std::optional<std::string> Reader::SizeProblem(std::size_t size, SizeRange range) const {
  if (size < range.min) {
    return range.min == 1 ? std::string("must not be empty") : "must have at least " + std::to_string(range.min) + " entries";
  }
  if (size > range.max) return "must have at most " + std::to_string(range.max) + " entries";
  return std::nullopt;
}

bool Reader::IsArray(SizeRange size) const {
  if (!active()) return false;
  if (!value_->is_array()) {
    Fail("must be an array");
    return false;
  }
  if (std::optional<std::string> problem = SizeProblem(value_->size(), size)) {
    Fail(std::move(*problem));
    return false;
  }
  return true;
}

void Reader::ReadNumbers(Vector* target, SizeRange size, Range range) const {
  if (!IsArray(size)) return;
  Vector numbers(value_->size());
  for (std::size_t i = 0; i < numbers.size(); ++i) {
    if (std::optional<std::string> problem = ToNumber((*value_)[i], range, &numbers[i])) {
      return Element(i).Fail(std::move(*problem));
    }
  }
  *target = std::move(numbers);
}

void Reader::ReadMatrix(Matrix* target, SizeRange rows, SizeRange columns) const {
  if (!IsArray(rows)) return;
  Matrix matrix(value_->size());
  for (std::size_t i = 0; i < matrix.size(); ++i) {
    Reader row = Element(i);
    row.ReadNumbers(&matrix[i], columns);
    if (failed()) return;
    if (matrix[i].size() != matrix[0].size()) {
      return row.Fail("has " + std::to_string(matrix[i].size()) + " entries but row 0 has " +
                      std::to_string(matrix[0].size()));
    }
  }
  *target = std::move(matrix);
}

void Reader::ReadBooleans(std::vector<bool>* target, SizeRange size) const {
  if (!IsArray(size)) return;
  std::vector<bool> values(value_->size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    const json& item = (*value_)[i];
    if (!item.is_boolean()) return Element(i).Fail("must be true or false");
    values[i] = item.get<bool>();
  }
  *target = std::move(values);
}

void Reader::ReadNumber(double* target, Range range) const {
  if (!active()) return;
  double number = 0;
  if (std::optional<std::string> problem = ToNumber(*value_, range, &number)) return Fail(std::move(*problem));
  *target = number;
}

void Reader::ReadNumber(std::optional<double>* target, Range range) const {
  if (!active()) return;
  double number = 0;
  ReadNumber(&number, range);
  if (!failed()) *target = number;
}

void Reader::ReadInteger(std::int64_t* target, IntegerRange range) const {
  if (!active()) return;
  std::optional<std::int64_t> integer = ToInteger(*value_);
  if (!integer.has_value()) return Fail("must be an integer");
  if (!range.Contains(*integer)) return Fail(range.Message(*integer));
  *target = *integer;
}

void Reader::ReadInteger(int* target, IntegerRange range) const {
  std::int64_t wide = 0;
  ReadInteger(&wide, IntegerRange{std::max<std::int64_t>(range.lower, INT_MIN), std::min<std::int64_t>(range.upper, INT_MAX)});
  if (active()) *target = static_cast<int>(wide);
}

void Reader::ReadInteger(std::optional<std::int64_t>* target, IntegerRange range) const {
  if (!active()) return;
  std::int64_t wide = 0;
  ReadInteger(&wide, range);
  if (!failed()) *target = wide;
}

void Reader::ReadUnsigned(std::uint64_t* target) const {
  if (!active()) return;
  if (value_->is_number_unsigned()) {
    *target = value_->get<std::uint64_t>();
    return;
  }
  std::optional<std::int64_t> integer = ToInteger(*value_);
  if (!integer.has_value()) return Fail("must be an integer");
  if (*integer < 0) return Fail("must be >= 0");
  // A float beyond int64 saturated above; beyond 2^64 it cannot be a seed.
  if (value_->is_number_float() && value_->get<double>() >= 18446744073709551616.0) {
    return Fail("must be <= 18446744073709551615");
  }
  *target = value_->is_number_float() ? static_cast<std::uint64_t>(value_->get<double>())
                                      : static_cast<std::uint64_t>(*integer);
}

void Reader::ReadBoolean(bool* target, const char* not_boolean) const {
  if (!active()) return;
  if (!value_->is_boolean()) return Fail(not_boolean);
  *target = value_->get<bool>();
}

void Reader::ReadString(std::string* target) const {
  if (!active()) return;
  if (!value_->is_string()) return Fail("must be a string");
  const std::string& text = value_->get_ref<const std::string&>();
  if (text.empty()) return Fail("must not be empty");
  *target = text;
}

void Reader::ReadString(std::optional<std::string>* target) const {
  if (!active()) return;
  std::string text;
  ReadString(&text);
  if (!failed()) *target = std::move(text);
}

void Reader::ReadText(std::string* target) const {
  if (!active()) return;
  if (!value_->is_string()) return Fail("must be a string");
  *target = value_->get_ref<const std::string&>();
}

void Reader::ReadText(std::optional<std::string>* target) const {
  if (!active()) return;
  std::string text;
  ReadText(&text);
  if (!failed()) *target = std::move(text);
}

void Reader::ReadEnum(std::string* target, std::initializer_list<std::string_view> names) const {
  if (!active()) return;
  if (value_->is_string()) {
    const std::string& text = value_->get_ref<const std::string&>();
    for (std::string_view name : names) {
      if (text == name) {
        *target = text;
        return;
      }
    }
  }
  Fail("must be one of " + Join(names));
}

std::optional<std::string> Reader::ToNumber(const json& value, Range range, double* number) const {
  bool lenient = context_->policy() == NumberPolicy::kAllowNonFinite;
  if (lenient && value.is_null()) {
    *number = std::numeric_limits<double>::quiet_NaN();
    return std::nullopt;
  }
  if (!value.is_number()) return "must be a number";
  *number = value.get<double>();
  if (!std::isfinite(*number)) {
    if (lenient) return std::nullopt;
    return "must be a finite number";
  }
  if (!range.Contains(*number)) return range.Message();
  return std::nullopt;
}

std::string Entries(std::size_t count) { return "has " + std::to_string(count) + " entries"; }

}  // namespace drc::api::json_reader
