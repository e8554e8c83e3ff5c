#include "clients/dds/plant_loop.h"

#include "solvers/mpc/simulated_plant.h"

namespace drc::dds_client {

StatusOr<PlantLoopReport> RunPlantLoop(const ClosedLoopSpec& spec, ControllerUnderTest& controller,
                                       const std::function<void(int, int)>& progress) {
  if (spec.runs < 1 || spec.steps < 1) return Status::Invalid("--runs", "runs and steps must be at least 1");
  PlantLoopReport report;
  for (int run = 0; run < spec.runs; ++run) {
    if (run > 0) DRC_RETURN_IF_ERROR(controller.Reset(spec.controller.initial_state));
    StatusOr<ClosedLoopRun> done = SimulatePlantRun(
        spec, run, [&](const Eigen::VectorXd& x, int k) -> StatusOr<LoopControl> {
          StatusOr<ControllerAnswer> answer = controller.Step(x);
          if (!answer.ok()) return answer.status();
          if (answer->attempts > 1) ++report.republished;
          report.round_trip_ms.push_back(answer->round_trip_ms);
          if (progress) progress(run, k);
          return LoopControl{answer->u, answer->status == "optimal", answer->solve_time_ms, {}, AdaptationReport{}};
        });
    if (!done.ok()) return done.status();
    report.runs.push_back(std::move(*done));
  }
  report.result = AggregateClosedLoop(report.runs);
  return report;
}

}  // namespace drc::dds_client
