// drcd over HTTP and over DDS against the in-process solve.
//
// BM_HttpStep/<problem>/<store>: a drcd child (bench/drcd_process.h,
// --workers 2) on loopback; one keep-alive client creates the controller of
// examples/controller-<problem>.json (with "scenarios": {"count": 34} as in
// step_benchmark, instead of the example's level/beta, which gives 35) and
// then runs exactly step_benchmark's loop: x0 = (10, 0), plant
// x+ = (A + 0.1 I) x + B u (no noise), 20 steps, then a reset to x0
// (POST .../reset, untimed like step_benchmark's Reset).
// The timed part of a step is one client round trip: the body's JSON, the
// POST /v1/controllers/{id}/step and the parse of the answer. Inside drcd
// that is: HTTP, the store's read of the controller, the job to a solver
// worker and back over a socket, the solve, and the write of the new state
// (SQLite WAL) before the answer. <store> is "power" (the data dir under
// $TMPDIR or /tmp, --durability power: an fsync per commit), "process" (the
// same disk, --durability process: no fsync) or "shm" (power on /dev/shm, a
// tmpfs whose fsync costs nothing), so that power minus shm is the fsync.
//
// BM_DdsStep/<problem>/<store>: the same loop against the same drcd, each
// step one DDS round trip (publish drc_state, wait for the drc_control
// with its seq: clients/dds/dds_control_client.h) instead of an HTTP POST;
// resets go over HTTP. Same counters (no server_/transport_ split).
//
// BM_InProcessStep/<problem>: the same controller built in this process from
// the same JSON by the daemon's own code (operations::BuildController), stepped
// with the same loop; the HTTP steps are checked against it (u_mismatch).
// step_benchmark's PExp_gradient / PBox_gradient build the controller from
// the solver API instead and sample the error scenarios to t = 40 rather
// than drcd's 2N = 20 (controller_operations.h), which changes the last
// stages' tightenings from step 11 of each 20-step loop on.
//
// BM_Throughput/<workload>/clients:<C>/workers:<W>[/<store>]: C client
// threads (4, or 2 for one P-box case), each with its own connection,
// against drcd --workers W; "step_<problem>": each
// thread steps its own controller 40 times (the loop above, the reset after
// step 20 counted as a request too; "pexp-kernel" is P-exp with Kernel DRC,
// eps 0.1, whose solve is most of a step, where a second worker can show);
// "tighten": each posts
// examples/tighten-kernel.json (kernel DRC on C_exp, no store write) 50
// times. Reports requests per second of wall time (req_per_s) and the
// per-request latency seen by the clients, queueing included, and
// machine_busy, the fraction of all cores busy meanwhile (anyone's work: on
// a shared machine near 1 means a second worker had no core to run on), and
// the CPU time per request of drcd itself and of its workers (/proc).
//
// Counters are over the individual requests, like step_benchmark's: p50_ms,
// p99_ms, p95_warm_ms (steps k > 0 only). BM_HttpStep adds the split of a
// round trip: server_solve_p50_ms (the answer's solve_time_ms),
// overhead_p50/p99_ms (round trip minus solve), server_p50/p99_ms (drcd's
// duration_ms from its request log), transport_p50_ms (round trip minus
// duration_ms: loopback HTTP and the client's JSON) and daemon_p50/p99_ms
// (duration_ms minus solve: store, worker pipe, JSON, fsync); not_optimal
// counts answers whose status is not "optimal", u_mismatch is the largest
// |u_http - u_in_process| (0: bit-identical).
//
//   build-h2/bench/http_benchmark --benchmark_counters_tabular=true
//   build-h2/bench/http_benchmark --benchmark_filter='HttpStep/pbox'
//
// The DDS domain is --dds-domain N (0..232) if given, else derived from the
// process id (http_bench_fixture.h), so that no other drcd on the machine
// answers.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "bench/http_bench_fixture.h"

int main(int argc, char** argv) {
  // --dds-domain N is ours; everything else goes to google-benchmark.
  int kept = 1;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--dds-domain") == 0) {
      char* end = nullptr;
      const long domain = i + 1 < argc ? std::strtol(argv[i + 1], &end, 10) : -1;
      if (i + 1 >= argc || *end != '\0' || domain < 0 || domain > 232) {
        std::fprintf(stderr, "http_benchmark: --dds-domain needs an integer from 0 to 232\n");
        return 2;
      }
      drc::bench::SetDdsDomain(static_cast<int>(domain));
      ++i;
      continue;
    }
    argv[kept++] = argv[i];
  }
  argc = kept;
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  drc::bench::RegisterStepBenchmarks();
  drc::bench::RegisterThroughputBenchmarks();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  const drc::Status stopped = drc::bench::StopDaemon();
  if (!stopped.ok()) {
    std::fprintf(stderr, "http_benchmark: stopping drcd: %s\n", stopped.ToString().c_str());
    return 1;
  }
  return 0;
}
