#include "server/http/guarded_server.h"

#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <string_view>
#include <utility>

#include "server/http/problem.h"

namespace drc::http {
namespace {

using Clock = std::chrono::steady_clock;

// The longest single wait: every wait re-checks whether the server stops.
constexpr std::chrono::milliseconds kStopCheckInterval{100};
constexpr size_t kReceiveChunkBytes = 16 * 1024;
// How long and how much a closing connection is drained (LingeringClose).
constexpr std::chrono::milliseconds kLingerTime{1000};
constexpr size_t kMaxLingerBytes = size_t{1} << 20;

thread_local bool close_after_response = false;

// The methods httplib has handlers for (HttpServer registers one catch-all
// per method; HEAD is served from GET). Others are answered from the head.
bool IsRoutedByHttplib(std::string_view method) {
  return method == "GET" || method == "HEAD" || method == "POST" || method == "PUT" || method == "PATCH" ||
         method == "DELETE" || method == "OPTIONS";
}

std::string_view ReasonPhrase(int status) {
  switch (status) {
    case 200: return "OK";
    case 400: return "Bad Request";
    case 401: return "Unauthorized";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 413: return "Payload Too Large";
    case 414: return "URI Too Long";
    case 431: return "Request Header Fields Too Large";
    case 500: return "Internal Server Error";
    case 503: return "Service Unavailable";
    default: return "Status";
  }
}

// "HTTP/1.1 <status>" + headers + body, always with Connection: close.
std::string SerializeClosingResponse(const HttpResponse& response, bool head_request) {
  std::string text = "HTTP/1.1 " + std::to_string(response.status) + " " + std::string(ReasonPhrase(response.status)) +
                     "\r\n";
  for (const auto& [name, value] : response.headers) text += name + ": " + value + "\r\n";
  if (!response.content_type.empty()) text += "Content-Type: " + response.content_type + "\r\n";
  text += "Content-Length: " + std::to_string(response.body.size()) + "\r\n";
  text += "Connection: close\r\n\r\n";
  if (!head_request) text += response.body;
  return text;
}

std::string NumericHost(const sockaddr_storage& address, socklen_t length, int* port) {
  char host[NI_MAXHOST];
  char service[NI_MAXSERV];
  if (getnameinfo(reinterpret_cast<const sockaddr*>(&address), length, host, sizeof host, service, sizeof service,
                  NI_NUMERICHOST | NI_NUMERICSERV) != 0) {
    return "";
  }
  if (port != nullptr) *port = std::atoi(service);
  return host;
}

std::string PeerHost(socket_t sock, int* port) {
  sockaddr_storage address{};
  socklen_t length = sizeof address;
  if (getpeername(sock, reinterpret_cast<sockaddr*>(&address), &length) != 0) return "";
  return NumericHost(address, length, port);
}

// "host:port" of the peer for the log line, as HttpServer writes it.
std::string PeerAddress(socket_t sock) {
  int port = 0;
  std::string host = PeerHost(sock, &port);
  return host.empty() ? host : host + ":" + std::to_string(port);
}

}  // namespace

// A httplib::Stream over the connection's socket with a buffer of received
// bytes that outlives single requests (the head reader reads ahead; those
// bytes are the body's or the next request's), a read deadline, and waits
// that end when the server stops.
class GuardedServer::ConnectionStream final : public httplib::Stream {
 public:
  ConnectionStream(socket_t sock, const std::atomic<socket_t>& listening, const HttpServerOptions& options)
      : sock_(sock), listening_(listening), options_(options) {}

  std::string_view buffered() const { return std::string_view(buffer_).substr(consumed_); }

  void ReplacePrefix(size_t count, std::string_view replacement) {
    buffer_.replace(consumed_, count, replacement);
  }

  void set_read_deadline(Clock::time_point deadline) { read_deadline_ = deadline; }

  // Receives more bytes into the buffer, waiting until `deadline` at most.
  // >0: bytes received; 0: the peer closed; -1: deadline, error or stop.
  ssize_t Receive(Clock::time_point deadline) {
    if (!WaitFor(POLLIN, deadline)) return -1;
    if (consumed_ > 0) {
      buffer_.erase(0, consumed_);
      consumed_ = 0;
    }
    const size_t old_size = buffer_.size();
    buffer_.resize(old_size + kReceiveChunkBytes);
    ssize_t received;
    do {
      received = ::recv(sock_, buffer_.data() + old_size, kReceiveChunkBytes, 0);
    } while (received < 0 && errno == EINTR);
    buffer_.resize(old_size + static_cast<size_t>(std::max<ssize_t>(received, 0)));
    return received;
  }

  // True when bytes are buffered or arrive before `deadline`.
  bool WaitReadable(Clock::time_point deadline) const {
    return !buffered().empty() || WaitFor(POLLIN, deadline);
  }

  bool is_readable() const override {
    return WaitReadable(std::min(read_deadline_, Clock::now() + options_.read_timeout));
  }

  bool is_writable() const override { return WaitFor(POLLOUT, Clock::now() + options_.write_timeout); }

  ssize_t read(char* ptr, size_t size) override {
    if (!buffered().empty()) {
      const size_t count = std::min(size, buffered().size());
      std::memcpy(ptr, buffer_.data() + consumed_, count);
      consumed_ += count;
      if (consumed_ == buffer_.size()) {
        buffer_.clear();
        consumed_ = 0;
      }
      return static_cast<ssize_t>(count);
    }
    if (!is_readable()) return -1;
    ssize_t received;
    do {
      received = ::recv(sock_, ptr, size, 0);
    } while (received < 0 && errno == EINTR);
    return received;
  }

  ssize_t write(const char* ptr, size_t size) override {
    if (!is_writable()) return -1;
    ssize_t sent;
    do {
      sent = ::send(sock_, ptr, size, MSG_NOSIGNAL);
    } while (sent < 0 && errno == EINTR);
    return sent;
  }

  void get_remote_ip_and_port(std::string& ip, int& port) const override { ip = PeerHost(sock_, &port); }

  void get_local_ip_and_port(std::string& ip, int& port) const override {
    sockaddr_storage address{};
    socklen_t length = sizeof address;
    ip.clear();
    if (getsockname(sock_, reinterpret_cast<sockaddr*>(&address), &length) == 0) {
      ip = NumericHost(address, length, &port);
    }
  }

  socket_t socket() const override { return sock_; }

 private:
  // Polls for `events` until `deadline`, in slices that notice a stop.
  bool WaitFor(short events, Clock::time_point deadline) const {
    for (;;) {
      if (listening_ == INVALID_SOCKET) return false;
      const auto now = Clock::now();
      if (now >= deadline) return false;
      const auto slice = std::min<Clock::duration>(deadline - now, kStopCheckInterval);
      pollfd descriptor{sock_, events, 0};
      const int ready =
          ::poll(&descriptor, 1, static_cast<int>(std::chrono::ceil<std::chrono::milliseconds>(slice).count()));
      if (ready > 0) return true;
      if (ready < 0 && errno != EINTR) return false;
    }
  }

  const socket_t sock_;
  const std::atomic<socket_t>& listening_;
  const HttpServerOptions& options_;
  std::string buffer_;
  size_t consumed_ = 0;
  Clock::time_point read_deadline_ = Clock::time_point::max();
};

GuardedServer::GuardedServer(HttpApplication& application, HttpServerOptions options)
    : application_(application),
      options_(std::move(options)),
      limiter_({options_.max_connections, options_.max_connections_per_client, options_.max_over_limit_connections}) {
  head_limits_.max_body_bytes = application_.options().max_body_bytes;
}

bool GuardedServer::SetListenBacklog(int backlog) {
  const socket_t listening = svr_sock_;
  return listening != INVALID_SOCKET && ::listen(listening, backlog) == 0;
}

void GuardedServer::CloseConnectionAfterResponse() { close_after_response = true; }

bool GuardedServer::process_and_close_socket(socket_t sock) {
  bool answered_by_guard = false;
  bool flood = false;
  {
    ConnectionLimiter::Ticket ticket = limiter_.Admit(PeerHost(sock, nullptr));
    flood = ticket.lane() == ConnectionLane::kFlood;
    ConnectionStream stream(sock, svr_sock_, options_);
    answered_by_guard = Serve(stream, ticket.lane());
    if (ticket.lane() == ConnectionLane::kFlood && !answered_by_guard) {
      Answer(stream, /*head_request=*/false,
             OverloadedProblem("too many connections; try again later", options_.retry_after_seconds));
    }
  }
  // No linger for the flood lane: its thread must be free at once.
  if (answered_by_guard && !flood) {
    LingeringClose(sock);
  } else {
    ::shutdown(sock, SHUT_RDWR);
    ::close(sock);
  }
  return true;
}

bool GuardedServer::Serve(ConnectionStream& stream, ConnectionLane lane) {
  const bool over_limit = lane != ConnectionLane::kServed;
  // A probe sends its head right after connecting, so even the flood lane
  // waits a moment for one; a trickling head is cut sooner the further
  // over the limits its connection is.
  const auto head_timeout = lane == ConnectionLane::kServed      ? options_.head_timeout
                            : lane == ConnectionLane::kOverLimit ? options_.over_limit_head_timeout
                                                                 : options_.flood_head_timeout;
  auto head_started = Clock::now();
  const size_t max_requests = std::max<size_t>(1, options_.keep_alive_max_count);
  for (size_t served = 0; served < max_requests; ++served) {
    if (served > 0) {
      if (!stream.WaitReadable(Clock::now() + options_.keep_alive_timeout)) return false;
      head_started = Clock::now();
    }
    const auto head_deadline = head_started + head_timeout;
    HeadInspection inspection;
    for (;;) {
      inspection = InspectRequestHead(stream.buffered(), head_limits_);
      if (inspection.verdict != HeadVerdict::kIncomplete) break;
      // Deadline, stop, error or the peer closed: nothing to answer.
      if (stream.Receive(head_deadline) <= 0) return false;
    }
    const RequestHead& head = inspection.head;
    const bool head_request = head.method == "HEAD";
    HttpRequest request = RequestFromHead(head);
    request.remote_address = PeerAddress(stream.socket());
    if (inspection.verdict == HeadVerdict::kRefused) {
      Answer(stream, head_request, application_.Reject(std::move(request), inspection.refusal));
      return true;
    }
    if (over_limit) {
      const bool operational = (head.method == "GET" || head_request) && IsOperationalPath(head.path);
      Answer(stream, head_request,
             operational ? application_.Handle(std::move(request))
                         : application_.Reject(std::move(request),
                                               OverloadedProblem("too many connections from this client; "
                                                                 "try again later",
                                                                 options_.retry_after_seconds)));
      return true;
    }
    if (!IsRoutedByHttplib(head.method)) {
      // TRACE, CONNECT, unknown methods: the application answers from the
      // head (405 / 404); their body, if any, is not read.
      Answer(stream, head_request, application_.Handle(std::move(request)));
      return true;
    }
    stream.ReplacePrefix(head.head_bytes, head.forwarded_head);
    stream.set_read_deadline(Clock::now() + options_.body_timeout);
    close_after_response = false;
    bool connection_closed = false;
    const bool ok = process_request(stream, /*close_connection=*/served + 1 == max_requests, connection_closed,
                                    nullptr);
    stream.set_read_deadline(Clock::time_point::max());
    if (close_after_response) return true;
    if (!ok || connection_closed) return false;
  }
  return false;
}

void GuardedServer::Answer(ConnectionStream& stream, bool head_request, const HttpResponse& response) {
  const std::string text = SerializeClosingResponse(response, head_request);
  size_t written = 0;
  while (written < text.size()) {
    const ssize_t sent = stream.write(text.data() + written, text.size() - written);
    if (sent <= 0) return;
    written += static_cast<size_t>(sent);
  }
}

void GuardedServer::LingeringClose(socket_t sock) const {
  // Closing a socket with unread bytes makes the kernel send RST, which can
  // destroy the answer before the client reads it (a client still sending
  // a refused body would see "connection reset", not the 413). So: end our
  // side, discard what the client still sends for a short bounded while,
  // then close.
  ::shutdown(sock, SHUT_WR);
  const auto give_up = Clock::now() + kLingerTime;
  size_t discarded = 0;
  char sink[kReceiveChunkBytes];
  while (discarded < kMaxLingerBytes && svr_sock_ != INVALID_SOCKET) {
    const auto now = Clock::now();
    if (now >= give_up) break;
    pollfd descriptor{sock, POLLIN, 0};
    const auto slice = std::min<Clock::duration>(give_up - now, kStopCheckInterval);
    const int ready =
        ::poll(&descriptor, 1, static_cast<int>(std::chrono::ceil<std::chrono::milliseconds>(slice).count()));
    if (ready < 0 && errno != EINTR) break;
    if (ready <= 0) continue;
    const ssize_t received = ::recv(sock, sink, sizeof sink, 0);
    if (received <= 0) break;
    discarded += static_cast<size_t>(received);
  }
  ::close(sock);
}

}  // namespace drc::http
