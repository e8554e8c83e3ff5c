#pragma once

// The body of `drcd --worker`: one single-threaded solver process of the
// pool (Ipopt's MUMPS is not thread-safe, so solves are isolated in
// processes, at most two; see server/pool/worker_pool.h).

namespace drc::daemon {

/// Serves the pool's jobs on fd 3 until drcd closes it, running each with
/// operations::RunWorkerOperation; the job's deadline becomes its "deadline_ms".
/// Returns the process exit code (pool::RunWorkerLoop's). Call it before
/// any other thread starts or any store is opened.
int RunSolverWorker();

}  // namespace drc::daemon
