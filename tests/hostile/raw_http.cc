#include "tests/hostile/raw_http.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <strings.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace drc::hostile {
namespace {

using Clock = std::chrono::steady_clock;

std::string Trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t' || text.back() == '\r')) text.remove_suffix(1);
  return std::string(text);
}

// Parses the head in `data` (up to the blank line) into `response`; false
// when it is not a well-formed status line and header block.
bool ParseHead(std::string_view head, RawResponse* response) {
  const size_t line_end = head.find("\r\n");
  const std::string_view status_line = head.substr(0, line_end);
  if (status_line.substr(0, 5) != "HTTP/" || status_line.size() < 12) return false;
  const size_t space = status_line.find(' ');
  if (space == std::string_view::npos || space + 4 > status_line.size()) return false;
  int status = 0;
  for (size_t i = space + 1; i < space + 4; ++i) {
    if (status_line[i] < '0' || status_line[i] > '9') return false;
    status = status * 10 + (status_line[i] - '0');
  }
  response->status = status;
  size_t at = line_end == std::string_view::npos ? head.size() : line_end + 2;
  while (at < head.size()) {
    size_t end = head.find("\r\n", at);
    if (end == std::string_view::npos) end = head.size();
    const std::string_view line = head.substr(at, end - at);
    const size_t colon = line.find(':');
    if (colon != std::string_view::npos) {
      response->headers.emplace_back(std::string(line.substr(0, colon)), Trim(line.substr(colon + 1)));
    }
    at = end + 2;
  }
  return true;
}

}  // namespace

std::optional<std::string> RawResponse::Header(std::string_view name) const {
  for (const auto& [key, value] : headers) {
    if (key.size() == name.size() && strncasecmp(key.data(), name.data(), name.size()) == 0) return value;
  }
  return std::nullopt;
}

RawResponse SendRaw(int port, std::string_view request, std::chrono::milliseconds deadline) {
  RawResponse response;
  const Clock::time_point start = Clock::now();
  const Clock::time_point until = start + deadline;
  auto finish = [&](Status transport) {
    response.transport = std::move(transport);
    response.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    return response;
  };

  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) return finish(Status(StatusCode::kUnavailable, std::string("socket: ") + std::strerror(errno)));
  struct Closer {
    int fd;
    ~Closer() { close(fd); }
  } closer{fd};
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0 && errno != EINPROGRESS) {
    return finish(Status(StatusCode::kUnavailable, std::string("connect: ") + std::strerror(errno)));
  }

  size_t written = 0;
  bool write_failed = false;
  std::string received;
  size_t head_end = std::string::npos;
  std::optional<size_t> content_length;
  while (true) {
    if (head_end != std::string::npos && content_length && received.size() >= head_end + 4 + *content_length) break;
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now());
    if (left.count() <= 0) {
      const std::string why = "timed out after " + std::to_string(deadline.count()) + " ms (" +
                              std::to_string(received.size()) + " bytes received, " + std::to_string(written) +
                              " of " + std::to_string(request.size()) + " sent)";
      return finish(Status(StatusCode::kDeadlineExceeded, why));
    }
    pollfd poller{fd, POLLIN, 0};
    if (!write_failed && written < request.size()) poller.events |= POLLOUT;
    const int ready = poll(&poller, 1, static_cast<int>(left.count()));
    if (ready < 0 && errno == EINTR) continue;
    if (ready < 0) return finish(Status(StatusCode::kUnavailable, std::string("poll: ") + std::strerror(errno)));
    if (ready == 0) continue;
    if ((poller.revents & POLLOUT) != 0) {
      const ssize_t sent = send(fd, request.data() + written, request.size() - written, MSG_NOSIGNAL);
      if (sent > 0) {
        written += static_cast<size_t>(sent);
      } else if (sent < 0 && errno != EAGAIN && errno != EINTR) {
        write_failed = true;  // the server closed early; its answer may still be readable
      }
    }
    if ((poller.revents & (POLLIN | POLLHUP | POLLERR)) != 0) {
      char buffer[65536];
      const ssize_t got = recv(fd, buffer, sizeof(buffer), 0);
      if (got < 0 && (errno == EAGAIN || errno == EINTR)) continue;
      if (got < 0) {
        if (head_end != std::string::npos && !content_length) break;  // a body up to the close
        return finish(Status(StatusCode::kUnavailable, std::string("recv: ") + std::strerror(errno) + " after " +
                                                           std::to_string(received.size()) + " bytes"));
      }
      if (got == 0) {
        if (head_end != std::string::npos && !content_length) break;
        return finish(
            Status(StatusCode::kUnavailable, "connection closed after " + std::to_string(received.size()) + " bytes"));
      }
      received.append(buffer, static_cast<size_t>(got));
      if (head_end == std::string::npos) {
        head_end = received.find("\r\n\r\n");
        if (head_end != std::string::npos) {
          if (!ParseHead(std::string_view(received).substr(0, head_end), &response)) {
            return finish(Status(StatusCode::kInternal, "malformed response head: " + received.substr(0, 200)));
          }
          if (std::optional<std::string> length = response.Header("Content-Length")) {
            content_length = std::strtoull(length->c_str(), nullptr, 10);
          } else if (response.status == 204 || response.status == 304) {
            content_length = 0;
          }
        }
      }
    }
  }
  response.body = received.substr(head_end + 4, content_length.value_or(std::string::npos));
  return finish(Status());
}

std::string BuildRequest(std::string_view method, std::string_view target,
                         const std::vector<std::string>& extra_headers, std::string_view body, bool with_length) {
  std::string out;
  out.reserve(body.size() + 256);
  out.append(method).append(" ").append(target).append(" HTTP/1.1\r\nHost: 127.0.0.1\r\n");
  for (const std::string& header : extra_headers) out.append(header).append("\r\n");
  if (with_length && (!body.empty() || method == "POST")) {
    out.append("Content-Length: ").append(std::to_string(body.size())).append("\r\n");
  }
  out.append("Connection: close\r\n\r\n").append(body);
  return out;
}

}  // namespace drc::hostile
