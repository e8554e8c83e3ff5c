#include "server/http/request_head.h"

#include <cctype>
#include <limits>
#include <optional>
#include <utility>

#include "common/status.h"
#include "server/http/problem.h"

namespace drc::http {
namespace {

constexpr std::string_view kCrlf = "\r\n";

// RFC 9110 tchar: the characters of a method or a field name.
bool IsTokenChar(char c) {
  const auto u = static_cast<unsigned char>(c);
  if (std::isalnum(u)) return true;
  return std::string_view("!#$%&'*+-.^_`|~").find(c) != std::string_view::npos;
}

bool IsToken(std::string_view text) {
  if (text.empty()) return false;
  for (char c : text) {
    if (!IsTokenChar(c)) return false;
  }
  return true;
}

// Control characters other than HT (CR, LF, NUL, DEL, ...) end or corrupt a
// line in some parser; none belongs inside a field value or a target.
bool HasControlChar(std::string_view text, bool tab_allowed) {
  for (char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if ((u < 0x20 && !(tab_allowed && c == '\t')) || u == 0x7f) return true;
  }
  return false;
}

std::string_view TrimBlanks(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  return text;
}

std::string LowerCase(std::string_view text) {
  std::string lower(text);
  for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return lower;
}

bool EqualsIgnoringCase(std::string_view a, std::string_view b) {
  return a.size() == b.size() && LowerCase(a) == LowerCase(b);
}

HeadInspection Refuse(RequestHead head, HttpResponse refusal) {
  HeadInspection inspection;
  inspection.verdict = HeadVerdict::kRefused;
  inspection.head = std::move(head);
  inspection.refusal = std::move(refusal);
  return inspection;
}

HeadInspection Malformed(RequestHead head, std::string detail, std::optional<std::string> field = {}) {
  return Refuse(std::move(head),
                MakeProblemResponse({ProblemType::kMalformedRequest, std::move(detail), std::move(field), {}}));
}

HeadInspection HeadersTooLarge(RequestHead head, std::string detail, std::optional<std::string> field = {}) {
  return Refuse(std::move(head),
                MakeProblemResponse({ProblemType::kHeaderFieldsTooLarge, std::move(detail), std::move(field), {}}));
}

// The field of a problem about header `lower_case_name`, in the form drcd
// uses for headers everywhere ("/headers/content-length"). Token characters
// need no escaping in a JSON pointer except '~'; '/' is no token character.
std::string HeaderField(std::string_view lower_case_name) {
  std::string field = "/headers/";
  for (char c : lower_case_name) {
    if (c == '~') {
      field += "~0";
    } else {
      field += c;
    }
  }
  return field;
}

// Parses "METHOD SP target SP version" into `head`; kInvalidArgument with
// the detail of the fault when the line is refused.
Status ParseRequestLine(std::string_view line, RequestHead& head) {
  const size_t first_space = line.find(' ');
  const size_t last_space = line.rfind(' ');
  if (first_space == std::string_view::npos || first_space == last_space) {
    return Status(StatusCode::kInvalidArgument, "the request line must be METHOD SP target SP HTTP-version");
  }
  head.method = std::string(line.substr(0, first_space));
  head.target = std::string(line.substr(first_space + 1, last_space - first_space - 1));
  head.version = std::string(line.substr(last_space + 1));
  head.path = head.target.substr(0, head.target.find_first_of("?#"));
  if (!IsToken(head.method)) return Status(StatusCode::kInvalidArgument, "the request method is not a token");
  if (head.target.empty() || head.target.find(' ') != std::string::npos ||
      HasControlChar(head.target, /*tab_allowed=*/false)) {
    return Status(StatusCode::kInvalidArgument, "the request target must be one word of visible characters");
  }
  if (head.version != "HTTP/1.1" && head.version != "HTTP/1.0") {
    return Status(StatusCode::kInvalidArgument, "the HTTP version must be HTTP/1.1 or HTTP/1.0");
  }
  return Status();
}

// The framing rules; nullopt when the head may be served.
std::optional<HeadInspection> CheckFraming(RequestHead& head, const RequestHeadLimits& limits) {
  const size_t content_lengths = head.headers.count("content-length");
  const size_t transfer_encodings = head.headers.count("transfer-encoding");
  if (content_lengths > 1) {
    return Malformed(std::move(head), "more than one Content-Length field", HeaderField("content-length"));
  }
  if (transfer_encodings > 1) {
    return Malformed(std::move(head), "more than one Transfer-Encoding field",
                     HeaderField("transfer-encoding"));
  }
  if (transfer_encodings == 1 && content_lengths == 1) {
    return Malformed(std::move(head), "Transfer-Encoding and Content-Length must not both be sent",
                     HeaderField("transfer-encoding"));
  }
  if (transfer_encodings == 1 && !EqualsIgnoringCase(head.headers.find("transfer-encoding")->second, "chunked")) {
    return Malformed(std::move(head), "the only Transfer-Encoding accepted is chunked",
                     HeaderField("transfer-encoding"));
  }
  for (auto [it, end] = head.headers.equal_range("te"); it != end; ++it) {
    if (!EqualsIgnoringCase(it->second, "trailers")) {
      return Malformed(std::move(head), "the only TE accepted is trailers", HeaderField("te"));
    }
  }
  if (content_lengths == 1) {
    const std::string& text = head.headers.find("content-length")->second;
    if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos) {
      return Malformed(std::move(head), "Content-Length must be a decimal number of bytes",
                       HeaderField("content-length"));
    }
    constexpr size_t kMaxDigits = std::numeric_limits<size_t>::digits10;
    const std::string_view digits = std::string_view(text).substr(text.find_first_not_of('0') == std::string::npos
                                                                      ? text.size()
                                                                      : text.find_first_not_of('0'));
    if (digits.size() > kMaxDigits) {
      return Refuse(std::move(head),
                    MakeProblemResponse({ProblemType::kPayloadTooLarge,
                                         "a Content-Length of " + std::to_string(digits.size()) +
                                             " digits exceeds the limit of " +
                                             std::to_string(limits.max_body_bytes) + " bytes",
                                         {},
                                         {}}));
    }
    size_t length = 0;
    for (char c : digits) length = length * 10 + static_cast<size_t>(c - '0');
    if (length > limits.max_body_bytes) {
      return Refuse(std::move(head), PayloadTooLargeProblem(length, limits.max_body_bytes));
    }
  }
  return std::nullopt;
}

bool IsPartialContentField(std::string_view lower_case_name) {
  return lower_case_name == "range" || lower_case_name == "if-range";
}

}  // namespace

HeadInspection InspectRequestHead(std::string_view buffered, const RequestHeadLimits& limits) {
  RequestHead head;
  size_t line_start = 0;
  bool request_line = true;
  for (;;) {
    const size_t newline = buffered.find('\n', line_start);
    if (newline == std::string_view::npos) {
      const size_t partial = buffered.size() - line_start;
      if (request_line && partial > limits.max_request_line_bytes + 1) {
        return Refuse(std::move(head),
                      MakeProblemResponse({ProblemType::kUriTooLong,
                                           "the request line exceeds the limit of " +
                                               std::to_string(limits.max_request_line_bytes) + " bytes",
                                           {},
                                           {}}));
      }
      if (!request_line && partial > limits.max_field_line_bytes + 1) {
        return HeadersTooLarge(std::move(head), "a header line exceeds the limit of " +
                                                    std::to_string(limits.max_field_line_bytes) + " bytes");
      }
      if (buffered.size() > limits.max_head_bytes) {
        return HeadersTooLarge(std::move(head), "the request head exceeds the limit of " +
                                                    std::to_string(limits.max_head_bytes) + " bytes");
      }
      HeadInspection incomplete;
      incomplete.verdict = HeadVerdict::kIncomplete;
      return incomplete;
    }
    if (newline + 1 > limits.max_head_bytes) {
      return HeadersTooLarge(std::move(head), "the request head exceeds the limit of " +
                                                  std::to_string(limits.max_head_bytes) + " bytes");
    }
    if (newline == line_start || buffered[newline - 1] != '\r') {
      return Malformed(std::move(head), "every line of the request head must end with CRLF");
    }
    const std::string_view line = buffered.substr(line_start, newline - 1 - line_start);
    const size_t next_line = newline + 1;

    if (request_line) {
      if (line.size() > limits.max_request_line_bytes) {
        return Refuse(std::move(head),
                      MakeProblemResponse({ProblemType::kUriTooLong,
                                           "the request line exceeds the limit of " +
                                               std::to_string(limits.max_request_line_bytes) + " bytes",
                                           {},
                                           {}}));
      }
      if (Status parsed = ParseRequestLine(line, head); !parsed.ok()) {
        return Malformed(std::move(head), parsed.message());
      }
      head.forwarded_head.append(line).append(kCrlf);
      request_line = false;
      line_start = next_line;
      continue;
    }

    if (line.empty()) {
      head.forwarded_head.append(kCrlf);
      head.head_bytes = next_line;
      if (std::optional<HeadInspection> refused = CheckFraming(head, limits)) return std::move(*refused);
      HeadInspection accepted;
      accepted.verdict = HeadVerdict::kAccepted;
      accepted.head = std::move(head);
      return accepted;
    }
    if (line.size() > limits.max_field_line_bytes) {
      const size_t colon = line.find(':');
      std::optional<std::string> field;
      if (colon != std::string_view::npos && IsToken(line.substr(0, colon))) {
        field = HeaderField(LowerCase(line.substr(0, colon)));
      }
      return HeadersTooLarge(std::move(head),
                             "a header line exceeds the limit of " +
                                 std::to_string(limits.max_field_line_bytes) + " bytes",
                             std::move(field));
    }
    if (line.front() == ' ' || line.front() == '\t') {
      return Malformed(std::move(head), "folded header lines (obs-fold) are not accepted");
    }
    const size_t colon = line.find(':');
    if (colon == std::string_view::npos || !IsToken(line.substr(0, colon))) {
      return Malformed(std::move(head), "a header line must be a token name, ':' and a value");
    }
    std::string name = LowerCase(line.substr(0, colon));
    const std::string_view value = TrimBlanks(line.substr(colon + 1));
    if (HasControlChar(value, /*tab_allowed=*/true)) {
      return Malformed(std::move(head), "a header value holds a control character", HeaderField(name));
    }
    if (!IsPartialContentField(name)) head.forwarded_head.append(line).append(kCrlf);
    head.headers.emplace(std::move(name), std::string(value));
    line_start = next_line;
  }
}

HttpRequest RequestFromHead(const RequestHead& head) {
  HttpRequest request;
  request.method = head.method;
  request.path = head.path;
  request.headers = head.headers;
  return request;
}

}  // namespace drc::http
