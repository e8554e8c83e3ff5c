#pragma once

#include "api/model.h"
#include "common/status.h"
#include "solvers/backend/nlp_backend.h"

namespace drc::operations {

/// Size limits of one request; beyond them the call fails with
/// kResourceExhausted naming the field, before any work is done.
struct ServiceLimits {
  int max_scenarios = 10000;     ///< rows of any scenario or sample set
  int max_dimension = 64;        ///< n or m of a constraint
  int max_points = 10000;        ///< points of one tighten request
  int max_variables = 5000;      ///< decision variables of one solve
  int max_constraints = 2000;    ///< constraints of one solve
};

/// The operations of drc on the request model, independent of transport:
/// the CLI calls it in-process, the daemon's workers call it for HTTP and
/// DDS requests. Each call validates (errors name the JSON pointer of the
/// field), computes, and returns the response model. Holds one NLP backend
/// (an Ipopt application and an SQP), so an instance serves one call at a
/// time.
class DrcService {
 public:
  explicit DrcService(ServiceLimits limits = {}) : limits_(limits) {}

  /// Robust values (and the linear closed form) at the request's points.
  StatusOr<api::TightenResponse> Tighten(const api::TightenRequest& request);
  /// Solves the DR scenario program; infeasibility is response.status.
  StatusOr<api::SolveResponse> Solve(const api::SolveRequest& request);
  /// The simplified and exact scenario bounds.
  StatusOr<api::ScenarioCountResponse> ScenarioCount(const api::ScenarioCountRequest& request);
  /// Unbiased MMD^2 between two sample sets.
  StatusOr<api::MmdResponse> Mmd(const api::MmdRequest& request);
  /// The MMD ball radius of Lemma 1, plus the shift estimate when given.
  StatusOr<api::RadiusResponse> Radius(const api::RadiusRequest& request);

 private:
  Status CheckSamples(const api::Matrix& samples, const std::string& field) const;

  ServiceLimits limits_;
  NlpBackend backend_;
};

}  // namespace drc::operations
