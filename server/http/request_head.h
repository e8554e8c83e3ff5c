#pragma once

// The transport's own check of an HTTP/1.1 request head (request line and
// header fields) before cpp-httplib parses it. httplib 0.11 is lenient where
// leniency lets a front proxy and drcd disagree about where a request ends
// (request smuggling: two Content-Length fields, Transfer-Encoding beside
// Content-Length, codings other than chunked, lines ending in a bare LF that
// httplib silently skips), drains an oversized declared body for up to its
// read timeout before answering 413, and answers 414 and 400 without a
// body. InspectRequestHead refuses those shapes up front with a problem
// response, after which the transport closes the connection. Plain code on
// bytes: no socket, tested on its own.

#include <cstddef>
#include <map>
#include <string>
#include <string_view>

#include "server/http/http_types.h"

namespace drc::http {

/// Size limits of a request head, in bytes.
struct RequestHeadLimits {
  /// The request line without its CRLF; longer: 414. (httplib's own limit,
  /// CPPHTTPLIB_REQUEST_URI_MAX_LENGTH.)
  size_t max_request_line_bytes = 8192;
  /// One header line without its CRLF; longer: 431 (httplib's
  /// CPPHTTPLIB_HEADER_MAX_LENGTH).
  size_t max_field_line_bytes = 8192;
  /// The whole head including the empty line; longer: 431.
  size_t max_head_bytes = 64 * 1024;
  /// A declared Content-Length above this is answered 413 at once.
  size_t max_body_bytes = size_t{8} << 20;
};

/// A complete, accepted request head.
struct RequestHead {
  /// The method token as sent ("GET").
  std::string method;
  /// The request target as sent ("/v1/tighten?x=1").
  std::string target;
  /// The target up to '?' or '#' (not percent-decoded).
  std::string path;
  /// "HTTP/1.1" or "HTTP/1.0".
  std::string version;
  /// Header fields with lower-case names, values without surrounding
  /// blanks; repeated fields stay repeated.
  std::multimap<std::string, std::string> headers;
  /// Bytes of the head in the inspected buffer, the empty line included.
  size_t head_bytes = 0;
  /// The head to hand to httplib in place of the first `head_bytes`: the
  /// same lines without Range and If-Range (drcd serves no partial
  /// content, and httplib would answer an unparsable Range 416 without a
  /// problem body).
  std::string forwarded_head;
};

/// What InspectRequestHead found.
enum class HeadVerdict {
  kIncomplete,  ///< No empty line yet and no limit passed: read more.
  kAccepted,    ///< `head` is complete and may be served.
  kRefused,     ///< Answer `refusal` and close the connection.
};

/// The result of InspectRequestHead.
struct HeadInspection {
  /// The verdict.
  HeadVerdict verdict = HeadVerdict::kIncomplete;
  /// kAccepted: the head. kRefused: whatever was parsed before the fault
  /// (method and path when the request line was read), for the log line.
  RequestHead head;
  /// kRefused: the problem response (400 malformed-request with the field
  /// "/headers/<name>" where one header is at fault, 413 payload-too-large,
  /// 414 uri-too-long, 431 header-fields-too-large).
  HttpResponse refusal;
};

/// Inspects the bytes received so far on a connection, `buffered`, which
/// start with a request head (possibly followed by body bytes or further
/// requests). Refuses: a request line over its limit (414) or not of the
/// form "METHOD SP target SP HTTP/1.x" (400); a header line or the head over
/// its limit (431); a bare LF, a stray CR or other control character, a
/// folded line, a field name that is not a token (400); more than one
/// Content-Length, a Content-Length that is not digits, Transfer-Encoding
/// beside Content-Length, more than one Transfer-Encoding or any value but
/// "chunked", a TE field other than "trailers" (400); a Content-Length
/// above limits.max_body_bytes (413). Pure function; never throws except
/// std::bad_alloc.
HeadInspection InspectRequestHead(std::string_view buffered, const RequestHeadLimits& limits);

/// An HttpRequest with the head's method, path and headers and no body (for
/// HttpApplication::Reject and for methods answered from the head alone).
HttpRequest RequestFromHead(const RequestHead& head);

}  // namespace drc::http
