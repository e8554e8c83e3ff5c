#pragma once

// An estimate, before anything runs, of the memory a request makes a solver
// worker hold, so that the decoders can refuse what would exhaust it (422
// resource-limit at the field that contributes most) instead of letting a
// worker grow for seconds and die. The counts follow the programs the
// solvers build (solvers/mpc/tube_controller.cc, solvers/program/
// scenario_nlp.cc, solvers/robust/kernel_majorant.cc); the bytes per item
// are calibrated against measured peak RSS of the drc command and a worker's
// controller.create (README "Limits" lists the figures): they are an order
// of magnitude right, not exact, and err on the high side.

#include <cstddef>
#include <string>

#include "api/controller_model.h"
#include "api/model.h"
#include "common/status.h"

namespace drc::api {

/// The most memory one request may make a worker hold: 1 GiB.
inline constexpr double kMaxWorkingSetBytes = 1024.0 * 1024.0 * 1024.0;

/// The estimated size of a request's solver working set.
struct WorkingSetEstimate {
  double variables = 0;          ///< NLP variables of one solve
  double constraints = 0;        ///< NLP rows of one solve
  double jacobian_nonzeros = 0;  ///< of one solve
  double hessian_nonzeros = 0;   ///< of one solve (lower triangle, duplicates counted)
  double bytes = 0;              ///< everything, including stored scenarios and kernel bases
  /// JSON pointer of the size whose terms contribute most ("/horizon",
  /// "/scenarios/count", "/scenarios", "/constraints/2/scenarios", ...).
  std::string dominating_field;
};

/// A persistent controller (or one experiment run when `experiment_steps`
/// > 0: its scenarios cover steps + horizon + 1 time indices and are not
/// shipped as JSON), with `scenario_count` error trajectories. The body must
/// have passed the shape decoding (A, B, R non-empty).
WorkingSetEstimate EstimateControllerWorkingSet(const ControllerBodySpec& body, int scenario_count,
                                                int experiment_steps = 0);
/// A tighten request: scenario evaluations, and the majorant program of the
/// kernel method with its basis.
WorkingSetEstimate EstimateTightenWorkingSet(const TightenRequest& request);
/// A solve request: the NLP of all its constraints and its objective.
WorkingSetEstimate EstimateSolveWorkingSet(const SolveRequest& request);

/// Ok when `estimate.bytes` <= kMaxWorkingSetBytes; otherwise
/// kResourceExhausted at estimate.dominating_field, with the estimate and
/// the limit in the message.
Status CheckWorkingSet(const WorkingSetEstimate& estimate);

}  // namespace drc::api
