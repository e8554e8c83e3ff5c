#include "server/http/http_server.h"

#include <httplib.h>
#include <sys/socket.h>

#include <cctype>
#include <chrono>
#include <cerrno>
#include <charconv>
#include <cstring>
#include <exception>
#include <memory>
#include <optional>
#include <utility>

#include "server/http/growing_thread_pool.h"
#include "server/http/guarded_server.h"
#include "server/http/problem.h"

namespace drc::http {
namespace {

std::string LowerCase(std::string text) {
  for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return text;
}

// Headers only: the body is moved separately (it can be megabytes).
HttpRequest ToHttpRequestHead(const httplib::Request& in) {
  HttpRequest out;
  out.method = in.method;
  out.path = in.path;
  for (const auto& [name, value] : in.headers) out.headers.emplace(LowerCase(name), value);
  if (!in.remote_addr.empty()) {
    out.remote_address = in.remote_addr + ":" + std::to_string(in.remote_port);
  }
  return out;
}

// How long one pull of a ResponseStream may wait: httplib checks for its
// own shutdown between pulls, so this bounds how long a stream delays Stop.
constexpr std::chrono::milliseconds kStreamPullWait{500};

void WriteResponse(const HttpResponse& in, httplib::Response& out) {
  out.status = in.status;
  for (const auto& [name, value] : in.headers) out.set_header(name, value);
  if (in.stream) {
    // httplib calls the provider until it writes zero bytes or calls
    // done(); a pull that found nothing writes nothing and is asked again.
    std::shared_ptr<ResponseStream> stream = in.stream;
    out.set_chunked_content_provider(
        in.content_type,
        [stream](size_t, httplib::DataSink& sink) {
          std::optional<std::string> piece = stream->Next(kStreamPullWait);
          if (!piece.has_value()) {
            sink.done();
            return true;
          }
          if (piece->empty()) return true;
          return sink.write(piece->data(), piece->size());
        },
        [stream](bool) { stream->Close(); });
    return;
  }
  if (!in.content_type.empty()) {
    out.set_content(in.body, in.content_type);
  } else {
    out.body = in.body;
  }
}

// httplib's TaskQueue interface over the GrowingThreadPool.
class GrowingTaskQueue final : public httplib::TaskQueue {
 public:
  explicit GrowingTaskQueue(GrowingThreadPoolOptions options) : pool_(options) {}
  void enqueue(std::function<void()> task) override { pool_.Submit(std::move(task)); }
  void shutdown() override { pool_.Shutdown(); }

 private:
  GrowingThreadPool pool_;
};

// httplib's default options add SO_REUSEPORT, with which a second process
// binds the same port and the kernel splits the connections between the
// two. SO_REUSEADDR alone still allows a restart while old connections are
// in TIME_WAIT, but no second listener.
void ExclusiveListenSocketOptions(socket_t sock) {
  int yes = 1;
  setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
}

size_t DeclaredContentLength(const httplib::Request& request) {
  std::string text = request.get_header_value("Content-Length");
  size_t length = 0;
  std::from_chars(text.data(), text.data() + text.size(), length);
  return length;
}

}  // namespace

HttpServer::HttpServer(HttpApplication& application, HttpServerOptions options)
    : application_(application), options_(options) {}

HttpServer::~HttpServer() { Stop(); }

StatusOr<int> HttpServer::Start(const std::string& host, int port) {
  std::lock_guard lock(lifecycle_mutex_);
  if (server_) return Status(StatusCode::kAborted, "the HTTP server is already started");
  DRC_RETURN_IF_ERROR(CheckListenAddressAllowed(host, application_.authenticator().have_tokens()));

  auto server = std::make_unique<GuardedServer>(application_, options_);
  // One thread per connection the limiter lets in at once, plus a few for
  // the connections it closes at once (each takes microseconds).
  GrowingThreadPoolOptions pool;
  pool.resident_threads = options_.threads == 0 ? 1 : options_.threads;
  pool.max_threads = options_.max_connections + options_.max_over_limit_connections + 8;
  server->new_task_queue = [pool] { return new GrowingTaskQueue(pool); };
  server->set_socket_options(ExclusiveListenSocketOptions);
  server->set_tcp_nodelay(true);
  server->set_read_timeout(options_.read_timeout);
  server->set_write_timeout(options_.write_timeout);
  server->set_keep_alive_timeout(options_.keep_alive_timeout.count());
  server->set_keep_alive_max_count(options_.keep_alive_max_count);
  server->set_payload_max_length(application_.options().max_body_bytes);

  HttpApplication& application = application_;
  const size_t max_body_bytes = application_.options().max_body_bytes;
  auto handle = [&application](const httplib::Request& request, httplib::Response& response) {
    HttpRequest converted = ToHttpRequestHead(request);
    converted.body = request.body;
    WriteResponse(application.Handle(std::move(converted)), response);
  };
  // Methods with bodies read them through a ContentReader: httplib 0.11
  // enforces set_payload_max_length only for a declared Content-Length and
  // would buffer a chunked body of any size, so the receiver below stops
  // reading as soon as the limit is passed.
  auto handle_with_body = [&application, max_body_bytes](const httplib::Request& request,
                                                         httplib::Response& response,
                                                         const httplib::ContentReader& read_body) {
    HttpRequest converted = ToHttpRequestHead(request);
    // A multipart reader needs callbacks drc has no use for; such a body is
    // left unread and the request answered as is (415 on JSON routes).
    if (!request.is_multipart_form_data()) {
      bool over_limit_while_streaming = false;
      const bool complete = read_body([&](const char* data, size_t length) {
        if (converted.body.size() + length > max_body_bytes) {
          over_limit_while_streaming = true;
          return false;
        }
        converted.body.append(data, length);
        return true;
      });
      if (!complete) {
        // The rest of the body is unread: it must not be parsed as a request.
        GuardedServer::CloseConnectionAfterResponse();
        // httplib sets 413 itself when the declared Content-Length is over
        // its payload limit (it then discards the body without buffering).
        HttpResponse problem;
        if (over_limit_while_streaming) {
          problem = MakeProblemResponse({ProblemType::kPayloadTooLarge,
                                         "the chunked body exceeds the limit of " +
                                             std::to_string(max_body_bytes) + " bytes",
                                         {},
                                         {}});
        } else if (response.status == 413) {
          problem = PayloadTooLargeProblem(DeclaredContentLength(request), max_body_bytes);
        } else {
          problem = MalformedJsonProblem("the request body could not be read");
        }
        converted.body.clear();
        WriteResponse(application.Reject(std::move(converted), std::move(problem)), response);
        return;
      }
    }
    WriteResponse(application.Handle(std::move(converted)), response);
  };
  // One catch-all per method httplib knows; the Router decides 404 / 405.
  // (HEAD is served by httplib from the GET handlers.)
  const std::string every_path = ".*";
  server->Get(every_path, handle);
  server->Post(every_path, httplib::Server::HandlerWithContentReader(handle_with_body));
  server->Put(every_path, httplib::Server::HandlerWithContentReader(handle_with_body));
  server->Patch(every_path, httplib::Server::HandlerWithContentReader(handle_with_body));
  server->Delete(every_path, handle);  // httplib reads a DELETE body only with Content-Length
  server->Options(every_path, handle);

  // Called for every response with status >= 400. Ours already carry a
  // problem body and pass through; an empty body means httplib itself
  // refused the request (GuardedServer refuses most such heads first) and
  // gets the matching problem.
  server->set_error_handler(httplib::Server::HandlerWithResponse(
      [&application, max_body_bytes](const httplib::Request& request, httplib::Response& response) {
    if (!response.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    HttpResponse problem;
    if (response.status == 413) {
      problem = PayloadTooLargeProblem(DeclaredContentLength(request), max_body_bytes);
    } else if (response.status >= 500) {
      problem = InternalProblem("the HTTP layer failed to process the request");
    } else if (response.status == 414) {
      problem = MakeProblemResponse({ProblemType::kUriTooLong, "the request target is too long", {}, {}});
    } else if (response.status == 431) {
      problem = MakeProblemResponse({ProblemType::kHeaderFieldsTooLarge, "the request head is too large", {}, {}});
    } else {
      // 400 unparsable framing, and any other refusal of httplib's (whose
      // status stays as it is).
      const int status = response.status;
      problem = MakeProblemResponse({ProblemType::kMalformedRequest, "the HTTP request could not be read", {}, {}});
      problem.status = status;
    }
    WriteResponse(application.Reject(ToHttpRequestHead(request), std::move(problem)), response);
    return httplib::Server::HandlerResponse::Handled;
  }));
  // Handle never throws; this covers the conversions around it.
  server->set_exception_handler(
      [](const httplib::Request&, httplib::Response& response, std::exception_ptr) {
        WriteResponse(InternalProblem("the HTTP layer failed to process the request"), response);
      });

  int bound_port = -1;
  errno = 0;
  if (port == 0) {
    bound_port = server->bind_to_any_port(host);
  } else if (server->bind_to_port(host, port)) {
    bound_port = port;
  }
  if (bound_port <= 0) {
    // httplib closes the socket after the failed bind(2); close(2) keeps
    // errno on success, so it still tells why.
    const int bind_error = errno;
    const std::string address = host + ":" + std::to_string(port);
    if (bind_error == EADDRINUSE) {
      return Status(StatusCode::kUnavailable,
                    "cannot listen on " + address + ": the address is in use (another process listens on it)");
    }
    return Status(StatusCode::kUnavailable,
                  "cannot listen on " + address + " (" +
                      (bind_error == 0 ? std::string("not a local address?") : std::strerror(bind_error)) + ")");
  }
  // bind_to_* already called listen(2) with a backlog of 5: connections
  // queue from here on, before the thread below starts accepting. A second
  // listen(2) raises the backlog.
  if (!server->SetListenBacklog(options_.listen_backlog)) {
    return Status(StatusCode::kUnavailable, "cannot set the listen backlog: " + std::string(std::strerror(errno)));
  }
  server_ = std::move(server);
  port_ = bound_port;
  listener_ = std::thread([raw = server_.get()] { raw->listen_after_bind(); });
  // httplib's stop() is a no-op until the accept loop runs, so a Stop right
  // after Start could otherwise leave the loop running and hang the join.
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (!server_->is_running() && std::chrono::steady_clock::now() < give_up) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return bound_port;
}

void HttpServer::Stop() {
  std::lock_guard lock(lifecycle_mutex_);
  if (!server_) return;
  server_->stop();
  if (listener_.joinable()) listener_.join();
  server_.reset();
  port_ = 0;
}

}  // namespace drc::http
