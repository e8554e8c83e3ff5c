#pragma once

// The checks across fields of a controller or experiment request that the
// shape decoding of api/controller_codec.cc cannot make locally: every
// dimension against the state dimension n (rows of A) and the input
// dimension m (columns of B), the definiteness of Q, R and the noise
// covariance, each state constraint against n and each method against the
// constraint's uncertainty. They run inside the decoders, so a request the
// daemon accepts (202 for an experiment) has no field a worker would later
// refuse, and drc, drcd and the DDS adapter report the same errors.
//
// Every failure is Status::Invalid at the field that is wrong, relative to
// the request body ("/system/B/0", "/cost/Q", "/plant/B",
// "/scenarios/error_samples/0", "/constraints/1/constraint/a").

#include <string>

#include "api/controller_model.h"
#include "common/status.h"
#include "solvers/robust/robust_method.h"

namespace drc::api {

/// Checks a decoded controller body: Q n x n PSD and R m x m PD (an R of
/// another size is reported at /system/B, whose columns define m), initial
/// state of n entries, input bounds of m entries, the noise (covariance n x n
/// symmetric PSD or samples of n columns) even when error_samples are given,
/// error_samples of n columns, every state constraint for x and xi of n
/// entries, and every method for uncertainty of n coordinates.
Status CheckControllerBody(const ControllerBodySpec& body);

/// The solver's method from its spec, unvalidated (RobustMethod::Validate
/// checks it for a dimension); fails only on an unknown name, at
/// `pointer` + "/name".
StatusOr<RobustMethod> BuildRobustMethod(const MethodSpec& spec, const std::string& pointer);

/// The number of error trajectories `scenarios` asks for with n =
/// `state_dimension` states: the count, the scenario bound's count for a
/// level (ChooseScenarioCount, errors at "/scenarios/..."), or the rows of
/// supplied error_samples.
StatusOr<int> ScenarioCountFor(const ScenarioSourceSpec& scenarios, int state_dimension);

/// Checks an experiment's plant against its controller body (which must
/// have passed CheckControllerBody): mismatch_pattern n x n, B n x m, noise
/// as for the body's, at "/plant/...".
Status CheckPlant(const PlantSpec& plant, const ControllerBodySpec& body);

}  // namespace drc::api
