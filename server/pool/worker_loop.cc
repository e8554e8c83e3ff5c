#include "server/pool/worker_loop.h"

#include <csignal>
#include <cstdio>
#include <exception>
#include <new>
#include <optional>
#include <utility>

#include "server/pool/frame.h"

namespace drc::pool {
namespace {

// Empty when the handler ran out of memory.
std::optional<WorkerReply> CallHandler(const WorkerHandler& handler, const WorkerJob& job) {
  try {
    return handler(job);
  } catch (const std::bad_alloc&) {
    return std::nullopt;
  } catch (const std::exception& error) {
    return WorkerReply{Status(StatusCode::kInternal, std::string("worker handler threw: ") + error.what()), ""};
  } catch (...) {
    return WorkerReply{Status(StatusCode::kInternal, "worker handler threw a non-standard exception"), ""};
  }
}

}  // namespace

int RunWorkerLoop(int fd, const WorkerHandler& handler) {
  std::signal(SIGPIPE, SIG_IGN);

  Frame hello;
  hello.kind = FrameKind::kHello;
  if (Status said = WriteFrame(fd, hello); !said.ok()) {
    std::fprintf(stderr, "drc worker: cannot write to the pool socket (fd %d): %s; is this process run by drcd?\n", fd,
                 said.ToString().c_str());
    return kWorkerExitNotAPoolWorker;
  }

  while (true) {
    StatusOr<Frame> request = ReadFrame(fd);
    if (!request.ok()) {
      if (request.status().code() == StatusCode::kUnavailable) return kWorkerExitShutdown;
      std::fprintf(stderr, "drc worker: reading a job: %s\n", request.status().ToString().c_str());
      return kWorkerExitStreamError;
    }
    if (request->kind != FrameKind::kJob) {
      std::fprintf(stderr, "drc worker: expected a job frame, got kind %d\n", static_cast<int>(request->kind));
      return kWorkerExitStreamError;
    }

    WorkerJob job{request->job_id, std::move(request->payload), FromMonotonicNs(request->deadline_ns)};
    std::optional<WorkerReply> answered = CallHandler(handler, job);
    if (!answered) {
      std::fprintf(stderr, "drc worker: out of memory in job %llu; exiting\n", static_cast<unsigned long long>(job.id));
      return kWorkerExitOutOfMemory;
    }
    WorkerReply& answer = *answered;

    Frame reply;
    reply.kind = FrameKind::kReply;
    reply.job_id = job.id;
    reply.status = std::move(answer.status);
    reply.payload = std::move(answer.payload);
    const std::size_t body_size =
        kFrameHeaderBytes + reply.status.message().size() + reply.status.field().size() + reply.payload.size();
    if (body_size > kMaxFrameBytes) {
      // Refusing here keeps the stream in step; the daemon gets a reason
      // instead of a dead worker.
      reply.status = Status(StatusCode::kResourceExhausted, "reply of " + std::to_string(body_size) +
                                                                " bytes exceeds the frame limit of " +
                                                                std::to_string(kMaxFrameBytes));
      reply.payload.clear();
    }
    if (Status sent = WriteFrame(fd, reply); !sent.ok()) {
      if (sent.code() == StatusCode::kUnavailable) return kWorkerExitShutdown;
      std::fprintf(stderr, "drc worker: writing the reply to job %llu: %s\n",
                   static_cast<unsigned long long>(job.id), sent.ToString().c_str());
      return kWorkerExitStreamError;
    }
  }
}

}  // namespace drc::pool
