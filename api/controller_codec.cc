#include "api/controller_codec.h"

#include <string>
#include <utility>
#include <variant>

#include "api/adaptation_codec.h"
#include "api/controller_checks.h"
#include "api/json_codec.h"
#include "api/json_reader.h"
#include "api/working_set.h"

namespace drc::api {
namespace {

using nlohmann::json;
using json_reader::DecodeDocument;
using json_reader::IntegerRange;
using json_reader::NumberPolicy;
using json_reader::Reader;
using json_reader::SizeRange;

// The contract's sizes (api/openapi.yaml): SmallMatrix, StateVector, samples.
constexpr SizeRange kSmall{1, 64};
constexpr SizeRange kManySamples{1, 100000};
constexpr int kMaxHorizon = 200;
constexpr int kMaxScenarioCount = 100000;
constexpr std::int64_t kMaxDeadlineMs = 3600000;
constexpr int kMaxExperimentSteps = 99999;
constexpr int kMaxRunLength = 100000;  // T + horizon: the scenarios' last time index

std::string Shape(size_t rows, size_t columns) { return std::to_string(rows) + " x " + std::to_string(columns); }

void ReadSmallMatrix(const Reader& reader, Matrix* matrix) { reader.ReadMatrix(matrix, kSmall, kSmall); }

// A square small matrix ("must be square, is 2 x 3").
void ReadSquare(const Reader& reader, Matrix* matrix) {
  ReadSmallMatrix(reader, matrix);
  if (reader.failed() || matrix->empty()) return;
  reader.Check((*matrix)[0].size() == matrix->size(), "must be square, is " + Shape(matrix->size(), (*matrix)[0].size()));
}

// ---- requests --------------------------------------------------------------

void DecodeSystem(const Reader& reader, SystemSpec* system) {
  if (!reader.StrictObject({"A", "B"})) return;
  ReadSquare(reader.Required("A"), &system->A);
  Reader input = reader.Required("B");
  ReadSmallMatrix(input, &system->B);
  if (reader.failed()) return;
  input.Check(system->B.size() == system->A.size(), "has " + std::to_string(system->B.size()) +
                                                        " rows but A has " + std::to_string(system->A.size()));
}

void DecodeCost(const Reader& reader, CostSpec* cost) {
  if (!reader.StrictObject({"Q", "R"})) return;
  ReadSquare(reader.Required("Q"), &cost->Q);
  ReadSquare(reader.Required("R"), &cost->R);
}

void DecodeStateConstraint(const Reader& reader, StateConstraintSpec* constraint) {
  if (!reader.StrictObject({"constraint", "method"})) return;
  reader.Required("constraint").DecodeExternal(&constraint->constraint, DecodeConstraint);
  reader.Required("method").DecodeExternal(&constraint->method, DecodeMethod);
}

void DecodeInputBounds(const Reader& reader, InputBoundsSpec* bounds) {
  if (!reader.StrictObject({"lower", "upper"})) return;
  reader.Field("lower").ReadNumbers(&bounds->lower, kSmall);
  Reader upper = reader.Field("upper");
  upper.ReadNumbers(&bounds->upper, kSmall);
  if (reader.failed() || bounds->lower.empty() || bounds->upper.empty()) return;
  upper.Check(bounds->upper.size() == bounds->lower.size(), json_reader::Entries(bounds->upper.size()) +
                                                                 " but lower has " +
                                                                 std::to_string(bounds->lower.size()));
  for (size_t i = 0; i < bounds->upper.size() && !reader.failed(); ++i) {
    upper.Element(i).Check(bounds->lower[i] <= bounds->upper[i], "must be at least the lower bound");
  }
}

void DecodeNoise(const Reader& reader, NoiseSpec* noise) {
  if (!reader.IsObject()) return;
  if (reader.Has("covariance") == reader.Has("samples")) {
    return reader.Fail("must have exactly one of covariance, samples");
  }
  if (reader.Has("covariance")) {
    if (!reader.AllowOnly({"covariance"})) return;
    ReadSquare(reader.Field("covariance"), &noise->emplace<GaussianNoiseSpec>().covariance);
  } else {
    if (!reader.AllowOnly({"samples"})) return;
    reader.Field("samples").ReadMatrix(&noise->emplace<BootstrapNoiseSpec>().samples, kManySamples, kSmall);
  }
}

void DecodeScenarioLevel(const Reader& reader, ScenarioLevelSpec* level) {
  if (!reader.AllowOnly({"level", "beta", "bound", "dimension"})) return;
  reader.Required("level").ReadNumber(&level->level, json_reader::kOpenUnitInterval);
  reader.Required("beta").ReadNumber(&level->beta, json_reader::kOpenUnitInterval);
  reader.Field("bound").ReadEnum(&level->bound, {"simplified", "exact"});
  reader.Field("dimension").ReadInteger(&level->dimension, json_reader::kNonNegativeInteger);
}

// The form is chosen by its identifying field, so that a stray field of
// another form is reported as unknown at its own pointer.
void DecodeScenarioSource(const Reader& reader, ScenarioSourceSpec* scenarios, bool samples_allowed) {
  if (!reader.IsObject()) return;
  if (reader.Has("count")) {
    if (!reader.AllowOnly({"count"})) return;
    reader.Field("count").ReadInteger(&scenarios->emplace<ScenarioCountSpec>().count,
                                      IntegerRange{1, kMaxScenarioCount});
  } else if (reader.Has("error_samples")) {
    if (!samples_allowed) {
      return reader.Field("error_samples")
          .Fail("only allowed for controllers; an experiment samples its scenarios per run");
    }
    if (!reader.AllowOnly({"error_samples"})) return;
    reader.Field("error_samples")
        .ReadMatrix(&scenarios->emplace<ScenarioSamplesSpec>().error_samples, kManySamples, kSmall);
  } else if (reader.Has("level") || reader.Has("beta")) {
    DecodeScenarioLevel(reader, &scenarios->emplace<ScenarioLevelSpec>());
  } else {
    reader.Fail(samples_allowed ? "must have one of count, level and beta, error_samples"
                                : "must have one of count, level and beta");
  }
}

void DecodeOptions(const Reader& reader, SolveOptionsSpec* options) {
  if (!reader.StrictObject(
          {"solver", "tolerance", "max_iterations", "time_limit_s", "print_level", "real_time_iterations"})) {
    return;
  }
  reader.Field("solver").ReadEnum(&options->solver, {"auto", "sqp", "ipopt"});
  reader.Field("tolerance").ReadNumber(&options->tolerance, json_reader::kPositive);
  reader.Field("max_iterations").ReadInteger(&options->max_iterations, json_reader::kNonNegativeInteger);
  reader.Field("time_limit_s").ReadNumber(&options->time_limit_s, json_reader::kPositive);
  reader.Field("print_level").ReadInteger(&options->print_level, IntegerRange{0, 12});
  reader.Field("real_time_iterations").ReadInteger(&options->real_time_iterations, IntegerRange{0, 100});
}

// The fields every controller body has; the caller has checked the object's keys.
void DecodeControllerBody(const Reader& reader, ControllerBodySpec* body, bool samples_allowed) {
  reader.Required("system").Decode(&body->system, DecodeSystem);
  reader.Required("cost").Decode(&body->cost, DecodeCost);
  reader.Required("horizon").ReadInteger(&body->horizon, IntegerRange{1, kMaxHorizon});
  reader.Field("constraints").ReadArray(&body->constraints, json_reader::kAnySize, DecodeStateConstraint);
  reader.Field("input_bounds").Decode(&body->input_bounds, DecodeInputBounds);
  reader.Required("noise").Decode(&body->noise, DecodeNoise);
  reader.Required("scenarios").Decode(&body->scenarios, [samples_allowed](const Reader& field, ScenarioSourceSpec* out) {
    DecodeScenarioSource(field, out, samples_allowed);
  });
  reader.Required("initial_state").ReadNumbers(&body->initial_state, kSmall);
  reader.Field("seed").ReadUnsigned(&body->seed);
  reader.Field("stationary").ReadBoolean(&body->stationary);
  reader.Field("options").Decode(&body->options, DecodeOptions);
  reader.Field("adaptation").Decode(&body->adaptation, DecodeAdaptation);
}

void DecodeControllerCreate(const Reader& reader, ControllerCreateRequest* request) {
  if (!reader.StrictObject({"system", "cost", "horizon", "constraints", "input_bounds", "noise", "scenarios",
                            "initial_state", "seed", "stationary", "deadline_ms", "options", "adaptation"})) {
    return;
  }
  DecodeControllerBody(reader, &request->controller, /*samples_allowed=*/true);
  reader.Field("deadline_ms").ReadInteger(&request->deadline_ms, IntegerRange{1, kMaxDeadlineMs});
}

void DecodePlant(const Reader& reader, PlantSpec* plant) {
  if (!reader.StrictObject({"mismatch_lambda", "mismatch_pattern", "B", "noise"})) return;
  reader.Required("mismatch_lambda").ReadNumber(&plant->mismatch_lambda);
  ReadSquare(reader.Field("mismatch_pattern"), &plant->mismatch_pattern);
  ReadSmallMatrix(reader.Field("B"), &plant->B);
  reader.Field("noise").Decode(&plant->noise, DecodeNoise);
}

void DecodeExperimentCreate(const Reader& reader, ExperimentCreateRequest* request) {
  if (!reader.StrictObject({"system", "cost", "horizon", "constraints", "input_bounds", "noise", "scenarios",
                            "initial_state", "seed", "stationary", "options", "adaptation", "plant", "runs",
                            "steps"})) {
    return;
  }
  DecodeControllerBody(reader, &request->controller, /*samples_allowed=*/false);
  reader.Required("plant").Decode(&request->plant, DecodePlant);
  reader.Required("runs").ReadInteger(&request->runs, json_reader::kPositiveInteger);
  Reader steps = reader.Required("steps");
  steps.ReadInteger(&request->steps, IntegerRange{1, kMaxExperimentSteps});
  steps.Check(request->steps + request->controller.horizon <= kMaxRunLength,
              "plus the horizon must be at most " + std::to_string(kMaxRunLength));
}

void DecodeStep(const Reader& reader, StepRequest* request) {
  if (!reader.StrictObject({"x"})) return;
  reader.Required("x").ReadNumbers(&request->x, kSmall);
}

void DecodeReset(const Reader& reader, ResetRequest* request) {
  if (!reader.StrictObject({"initial_state"})) return;
  reader.Required("initial_state").ReadNumbers(&request->initial_state, kSmall);
}

// ---- responses ---------------------------------------------------------------

constexpr IntegerRange kCount = json_reader::kNonNegativeInteger;
constexpr IntegerRange kStep{0, INT64_MAX};

void DecodeView(const Reader& reader, ControllerView* view) {
  if (!reader.StrictObject({"id", "gain_K", "terminal_P", "scenario_count", "state_dimension", "input_dimension",
                            "horizon", "step", "nominal_state"})) {
    return;
  }
  reader.Required("id").ReadString(&view->id);
  reader.Required("gain_K").ReadMatrix(&view->gain_K, json_reader::kNonEmpty);
  reader.Field("terminal_P").ReadMatrix(&view->terminal_P, json_reader::kNonEmpty);
  reader.Required("scenario_count").ReadInteger(&view->scenario_count, IntegerRange{1, kMaxScenarioCount});
  reader.Required("state_dimension").ReadInteger(&view->state_dimension, IntegerRange{1, 64});
  reader.Required("input_dimension").ReadInteger(&view->input_dimension, IntegerRange{1, 64});
  reader.Required("horizon").ReadInteger(&view->horizon, IntegerRange{1, kMaxHorizon});
  reader.Required("step").ReadInteger(&view->step, kStep);
  reader.Field("nominal_state").ReadNumbers(&view->nominal_state, json_reader::kAnySize);
}

void DecodeViews(const Reader& reader, ControllerList* list) {
  if (!reader.StrictObject({"controllers"})) return;
  reader.Required("controllers").ReadArray(&list->controllers, json_reader::kAnySize, DecodeView);
}

void DecodeStepResult(const Reader& reader, StepResponse* response) {
  if (!reader.StrictObject({"step", "u", "v", "nominal_state", "predicted_nominal", "status", "fallback",
                            "solve_time_ms", "iterations", "objective", "solver", "kkt_residual", "adaptation"})) {
    return;
  }
  reader.Required("step").ReadInteger(&response->step, kStep);
  reader.Required("u").ReadNumbers(&response->u, json_reader::kAnySize);
  reader.Required("v").ReadNumbers(&response->v, json_reader::kAnySize);
  reader.Required("nominal_state").ReadNumbers(&response->nominal_state, json_reader::kAnySize);
  reader.Required("predicted_nominal").ReadMatrix(&response->predicted_nominal, json_reader::kAnySize);
  reader.Required("status").ReadEnum(
      &response->status, {"optimal", "infeasible", "iteration_limit", "time_limit", "numerical_error", "cancelled"});
  reader.Required("fallback").ReadBoolean(&response->fallback);
  reader.Required("solve_time_ms").ReadNumber(&response->solve_time_ms);
  reader.Required("iterations").ReadInteger(&response->iterations, kCount);
  reader.Required("objective").ReadNumber(&response->objective);
  reader.Required("solver").ReadEnum(&response->solver, {"sqp", "ipopt"});
  reader.Required("kkt_residual").ReadNumber(&response->kkt_residual);
  reader.Field("adaptation").Decode(&response->adaptation, DecodeAdaptationReport);
}

void DecodeMatrices(const Reader& reader, std::vector<Matrix>* matrices) {
  reader.ReadArray(matrices, json_reader::kAnySize,
                   [](const Reader& element, Matrix* matrix) { element.ReadMatrix(matrix, json_reader::kAnySize); });
}

void DecodeTrajectorySample(const Reader& reader, TrajectorySampleModel* sample) {
  if (!reader.StrictObject({"runs", "stride", "states", "nominal", "inputs"})) return;
  reader.Required("runs").ReadArray(&sample->runs, json_reader::kAnySize,
                                    [](const Reader& element, int* run) { element.ReadInteger(run, kCount); });
  reader.Required("stride").ReadInteger(&sample->stride, json_reader::kPositiveInteger);
  DecodeMatrices(reader.Required("states"), &sample->states);
  DecodeMatrices(reader.Required("nominal"), &sample->nominal);
  DecodeMatrices(reader.Required("inputs"), &sample->inputs);
  const size_t runs = sample->runs.size();
  reader.Field("states").Check(sample->states.size() == runs, "must have one entry per sampled run");
  reader.Field("nominal").Check(sample->nominal.size() == runs, "must have one entry per sampled run");
  reader.Field("inputs").Check(sample->inputs.size() == runs, "must have one entry per sampled run");
}

void DecodeResult(const Reader& reader, ClosedLoopResultModel* result) {
  if (!reader.StrictObject({"runs", "steps", "satisfaction", "standard_error", "satisfaction_by_constraint",
                            "satisfaction_by_step", "mean_cost", "cost_standard_error", "failed_steps",
                            "solve_time_p50_ms", "solve_time_p99_ms", "radius_by_step", "refreshed_by_step",
                            "trajectories"})) {
    return;
  }
  reader.Required("runs").ReadInteger(&result->runs, kCount);
  reader.Required("steps").ReadInteger(&result->steps, kCount);
  reader.Required("satisfaction").ReadNumber(&result->satisfaction, json_reader::kUnitInterval);
  reader.Required("standard_error").ReadNumber(&result->standard_error, json_reader::kNonNegative);
  reader.Required("satisfaction_by_constraint")
      .ReadNumbers(&result->satisfaction_by_constraint, json_reader::kAnySize, json_reader::kUnitInterval);
  reader.Required("satisfaction_by_step")
      .ReadNumbers(&result->satisfaction_by_step, json_reader::kAnySize, json_reader::kUnitInterval);
  reader.Required("mean_cost").ReadNumber(&result->mean_cost);
  reader.Required("cost_standard_error").ReadNumber(&result->cost_standard_error);
  reader.Required("failed_steps").ReadInteger(&result->failed_steps, kCount);
  reader.Required("solve_time_p50_ms").ReadNumber(&result->solve_time_p50_ms);
  reader.Required("solve_time_p99_ms").ReadNumber(&result->solve_time_p99_ms);
  reader.Field("radius_by_step").ReadNumbers(&result->radius_by_step, json_reader::kAnySize, json_reader::kNonNegative);
  reader.Field("refreshed_by_step")
      .ReadNumbers(&result->refreshed_by_step, json_reader::kAnySize, json_reader::kUnitInterval);
  reader.Field("trajectories").Decode(&result->trajectories, DecodeTrajectorySample);
}

void DecodeProblem(const Reader& reader, ProblemDetails* problem) {
  if (!reader.StrictObject({"type", "title", "status", "detail", "field", "instance"})) return;
  reader.Required("type").ReadString(&problem->type);
  reader.Required("title").ReadText(&problem->title);
  reader.Required("status").ReadInteger(&problem->status, IntegerRange{400, 599});
  reader.Required("detail").ReadText(&problem->detail);
  reader.Field("field").ReadText(&problem->field);
  reader.Field("instance").ReadText(&problem->instance);
}

void DecodeExperiment(const Reader& reader, ExperimentView* view) {
  if (!reader.StrictObject({"id", "status", "progress", "runs", "runs_done", "steps", "result", "error"})) return;
  reader.Required("id").ReadString(&view->id);
  reader.Required("status").ReadEnum(&view->status, {"queued", "running", "done", "failed", "cancelled"});
  reader.Required("progress").ReadNumber(&view->progress, json_reader::kUnitInterval);
  reader.Required("runs").ReadInteger(&view->runs, json_reader::kPositiveInteger);
  reader.Required("runs_done").ReadInteger(&view->runs_done, kCount);
  reader.Required("steps").ReadInteger(&view->steps, IntegerRange{1, kMaxExperimentSteps});
  reader.Field("result").Decode(&view->result, DecodeResult);
  reader.Field("error").Decode(&view->error, DecodeProblem);
}

void DecodeExperiments(const Reader& reader, ExperimentList* list) {
  if (!reader.StrictObject({"experiments"})) return;
  reader.Required("experiments").ReadArray(&list->experiments, json_reader::kAnySize, DecodeExperiment);
}

void DecodeRun(const Reader& reader, ClosedLoopRunModel* run) {
  if (!reader.StrictObject(
          {"run", "satisfied", "cost", "failed_steps", "solve_time_ms", "states", "nominal", "inputs",
           "trajectory_stride", "radius", "refreshed"})) {
    return;
  }
  reader.Required("run").ReadInteger(&run->run, kCount);
  Reader satisfied = reader.Required("satisfied");
  satisfied.ReadArray(&run->satisfied, json_reader::kAnySize, [](const Reader& row, std::vector<bool>* out) {
    row.ReadBooleans(out, json_reader::kAnySize);
  });
  for (size_t k = 1; k < run->satisfied.size() && !reader.failed(); ++k) {
    satisfied.Element(k).Check(run->satisfied[k].size() == run->satisfied[0].size(),
                               json_reader::Entries(run->satisfied[k].size()) + " but row 0 has " +
                                   std::to_string(run->satisfied[0].size()));
  }
  reader.Required("cost").ReadNumber(&run->cost);
  reader.Required("failed_steps").ReadInteger(&run->failed_steps, kCount);
  reader.Required("solve_time_ms").ReadNumbers(&run->solve_time_ms, json_reader::kAnySize);
  reader.Field("states").ReadMatrix(&run->states, json_reader::kAnySize);
  reader.Field("nominal").ReadMatrix(&run->nominal, json_reader::kAnySize);
  reader.Field("inputs").ReadMatrix(&run->inputs, json_reader::kAnySize);
  reader.Field("trajectory_stride").ReadInteger(&run->trajectory_stride, json_reader::kPositiveInteger);
  reader.Field("radius").ReadNumbers(&run->radius, json_reader::kAnySize, json_reader::kNonNegative);
  reader.Field("refreshed").ReadNumbers(&run->refreshed, json_reader::kAnySize, json_reader::kUnitInterval);
}

// ---- encoding helpers ----------------------------------------------------------

json EncodeNoise(const NoiseSpec& noise) {
  if (const auto* gaussian = std::get_if<GaussianNoiseSpec>(&noise)) {
    return json::object({{"covariance", gaussian->covariance}});
  }
  return json::object({{"samples", std::get<BootstrapNoiseSpec>(noise).samples}});
}

json EncodeScenarios(const ScenarioSourceSpec& scenarios) {
  if (const auto* count = std::get_if<ScenarioCountSpec>(&scenarios)) return json::object({{"count", count->count}});
  if (const auto* level = std::get_if<ScenarioLevelSpec>(&scenarios)) {
    return json::object(
        {{"level", level->level}, {"beta", level->beta}, {"bound", level->bound}, {"dimension", level->dimension}});
  }
  return json::object({{"error_samples", std::get<ScenarioSamplesSpec>(scenarios).error_samples}});
}

json EncodeOptions(const SolveOptionsSpec& options) {
  return json::object({{"solver", options.solver},
                       {"tolerance", options.tolerance},
                       {"max_iterations", options.max_iterations},
                       {"time_limit_s", options.time_limit_s},
                       {"print_level", options.print_level},
                       {"real_time_iterations", options.real_time_iterations}});
}

json EncodeControllerBody(const ControllerBodySpec& body) {
  json constraints = json::array();
  for (const StateConstraintSpec& constraint : body.constraints) {
    constraints.push_back(
        json::object({{"constraint", Encode(constraint.constraint)}, {"method", Encode(constraint.method)}}));
  }
  json out = json::object({{"system", json::object({{"A", body.system.A}, {"B", body.system.B}})},
                           {"cost", json::object({{"Q", body.cost.Q}, {"R", body.cost.R}})},
                           {"horizon", body.horizon},
                           {"constraints", std::move(constraints)},
                           {"noise", EncodeNoise(body.noise)},
                           {"scenarios", EncodeScenarios(body.scenarios)},
                           {"initial_state", body.initial_state},
                           {"seed", body.seed},
                           {"stationary", body.stationary},
                           {"options", EncodeOptions(body.options)}});
  if (body.input_bounds) {
    json bounds = json::object();
    if (!body.input_bounds->lower.empty()) bounds["lower"] = body.input_bounds->lower;
    if (!body.input_bounds->upper.empty()) bounds["upper"] = body.input_bounds->upper;
    out["input_bounds"] = std::move(bounds);
  }
  if (body.adaptation) out["adaptation"] = EncodeAdaptation(*body.adaptation);
  return out;
}

json EncodeProblem(const ProblemDetails& problem) {
  json out = json::object({{"type", problem.type},
                           {"title", problem.title},
                           {"status", problem.status},
                           {"detail", problem.detail}});
  if (problem.field) out["field"] = *problem.field;
  if (problem.instance) out["instance"] = *problem.instance;
  return out;
}

// The working set of the controller (of one run for an experiment of
// `experiment_steps` steps) against api::kMaxWorkingSetBytes.
Status CheckControllerSize(const ControllerBodySpec& body, int experiment_steps) {
  StatusOr<int> count = ScenarioCountFor(body.scenarios, static_cast<int>(body.system.A.size()));
  if (!count.ok()) return count.status();
  return CheckWorkingSet(EstimateControllerWorkingSet(body, *count, experiment_steps));
}

}  // namespace

StatusOr<ControllerCreateRequest> DecodeControllerCreateRequest(const json& value) {
  StatusOr<ControllerCreateRequest> request =
      DecodeDocument<ControllerCreateRequest>(value, "", NumberPolicy::kFinite, DecodeControllerCreate);
  if (!request.ok()) return request;
  DRC_RETURN_IF_ERROR(CheckControllerBody(request->controller));
  DRC_RETURN_IF_ERROR(CheckControllerSize(request->controller, 0));
  return request;
}
StatusOr<StepRequest> DecodeStepRequest(const json& value) {
  return DecodeDocument<StepRequest>(value, "", NumberPolicy::kFinite, DecodeStep);
}
StatusOr<ResetRequest> DecodeResetRequest(const json& value) {
  return DecodeDocument<ResetRequest>(value, "", NumberPolicy::kFinite, DecodeReset);
}
StatusOr<ExperimentCreateRequest> DecodeExperimentCreateRequest(const json& value) {
  StatusOr<ExperimentCreateRequest> request =
      DecodeDocument<ExperimentCreateRequest>(value, "", NumberPolicy::kFinite, DecodeExperimentCreate);
  if (!request.ok()) return request;
  DRC_RETURN_IF_ERROR(CheckControllerBody(request->controller));
  DRC_RETURN_IF_ERROR(CheckPlant(request->plant, request->controller));
  DRC_RETURN_IF_ERROR(CheckControllerSize(request->controller, request->steps));
  return request;
}

StatusOr<ControllerView> DecodeControllerView(const json& value) {
  return DecodeDocument<ControllerView>(value, "", NumberPolicy::kAllowNonFinite, DecodeView);
}
StatusOr<ControllerList> DecodeControllerList(const json& value) {
  return DecodeDocument<ControllerList>(value, "", NumberPolicy::kAllowNonFinite, DecodeViews);
}
StatusOr<StepResponse> DecodeStepResponse(const json& value) {
  return DecodeDocument<StepResponse>(value, "", NumberPolicy::kAllowNonFinite, DecodeStepResult);
}
StatusOr<ClosedLoopResultModel> DecodeClosedLoopResult(const json& value) {
  return DecodeDocument<ClosedLoopResultModel>(value, "", NumberPolicy::kAllowNonFinite, DecodeResult);
}
StatusOr<ExperimentView> DecodeExperimentView(const json& value) {
  return DecodeDocument<ExperimentView>(value, "", NumberPolicy::kAllowNonFinite, DecodeExperiment);
}
StatusOr<ExperimentList> DecodeExperimentList(const json& value) {
  return DecodeDocument<ExperimentList>(value, "", NumberPolicy::kAllowNonFinite, DecodeExperiments);
}
StatusOr<ClosedLoopRunModel> DecodeClosedLoopRun(const json& value) {
  return DecodeDocument<ClosedLoopRunModel>(value, "", NumberPolicy::kAllowNonFinite, DecodeRun);
}

json Encode(const ControllerCreateRequest& request) {
  json out = EncodeControllerBody(request.controller);
  if (request.deadline_ms) out["deadline_ms"] = *request.deadline_ms;
  return out;
}

json Encode(const StepRequest& request) { return json::object({{"x", request.x}}); }

json Encode(const ResetRequest& request) { return json::object({{"initial_state", request.initial_state}}); }

json Encode(const ExperimentCreateRequest& request) {
  json out = EncodeControllerBody(request.controller);
  json plant = json::object({{"mismatch_lambda", request.plant.mismatch_lambda}});
  if (!request.plant.mismatch_pattern.empty()) plant["mismatch_pattern"] = request.plant.mismatch_pattern;
  if (!request.plant.B.empty()) plant["B"] = request.plant.B;
  if (request.plant.noise) plant["noise"] = EncodeNoise(*request.plant.noise);
  out["plant"] = std::move(plant);
  out["runs"] = request.runs;
  out["steps"] = request.steps;
  return out;
}

json Encode(const ControllerView& view) {
  json out = json::object({{"id", view.id},
                           {"gain_K", view.gain_K},
                           {"scenario_count", view.scenario_count},
                           {"state_dimension", view.state_dimension},
                           {"input_dimension", view.input_dimension},
                           {"horizon", view.horizon},
                           {"step", view.step}});
  if (!view.terminal_P.empty()) out["terminal_P"] = view.terminal_P;
  if (!view.nominal_state.empty()) out["nominal_state"] = view.nominal_state;
  return out;
}

json Encode(const ControllerList& list) {
  json controllers = json::array();
  for (const ControllerView& view : list.controllers) controllers.push_back(Encode(view));
  return json::object({{"controllers", std::move(controllers)}});
}

json Encode(const StepResponse& response) {
  json out = json::object({{"step", response.step},
                       {"u", response.u},
                       {"v", response.v},
                       {"nominal_state", response.nominal_state},
                       {"predicted_nominal", response.predicted_nominal},
                       {"status", response.status},
                       {"fallback", response.fallback},
                       {"solve_time_ms", response.solve_time_ms},
                       {"iterations", response.iterations},
                       {"objective", NullableNumber(response.objective)},
                       {"solver", response.solver},
                       {"kkt_residual", NullableNumber(response.kkt_residual)}});
  if (response.adaptation) out["adaptation"] = EncodeAdaptationReport(*response.adaptation);
  return out;
}

json Encode(const ClosedLoopResultModel& result) {
  json out = json::object({{"runs", result.runs},
                       {"steps", result.steps},
                       {"satisfaction", result.satisfaction},
                       {"standard_error", result.standard_error},
                       {"satisfaction_by_constraint", result.satisfaction_by_constraint},
                       {"satisfaction_by_step", result.satisfaction_by_step},
                       {"mean_cost", NullableNumber(result.mean_cost)},
                       {"cost_standard_error", NullableNumber(result.cost_standard_error)},
                       {"failed_steps", result.failed_steps},
                       {"solve_time_p50_ms", result.solve_time_p50_ms},
                       {"solve_time_p99_ms", result.solve_time_p99_ms}});
  if (!result.radius_by_step.empty()) out["radius_by_step"] = result.radius_by_step;
  if (!result.refreshed_by_step.empty()) out["refreshed_by_step"] = result.refreshed_by_step;
  if (result.trajectories) {
    const TrajectorySampleModel& sample = *result.trajectories;
    out["trajectories"] = json::object({{"runs", sample.runs},
                                        {"stride", sample.stride},
                                        {"states", sample.states},
                                        {"nominal", sample.nominal},
                                        {"inputs", sample.inputs}});
  }
  return out;
}

json Encode(const ExperimentView& view) {
  json out = json::object({{"id", view.id},
                           {"status", view.status},
                           {"progress", view.progress},
                           {"runs", view.runs},
                           {"runs_done", view.runs_done},
                           {"steps", view.steps}});
  if (view.result) out["result"] = Encode(*view.result);
  if (view.error) out["error"] = EncodeProblem(*view.error);
  return out;
}

json Encode(const ExperimentList& list) {
  json experiments = json::array();
  for (const ExperimentView& view : list.experiments) experiments.push_back(Encode(view));
  return json::object({{"experiments", std::move(experiments)}});
}

json Encode(const ClosedLoopRunModel& run) {
  json satisfied = json::array();
  for (const std::vector<bool>& row : run.satisfied) {
    json entries = json::array();
    for (bool value : row) entries.push_back(value);
    satisfied.push_back(std::move(entries));
  }
  json out = json::object({{"run", run.run},
                           {"satisfied", std::move(satisfied)},
                           {"cost", NullableNumber(run.cost)},
                           {"failed_steps", run.failed_steps},
                           {"solve_time_ms", run.solve_time_ms}});
  if (!run.states.empty()) out["states"] = run.states;
  if (!run.nominal.empty()) out["nominal"] = run.nominal;
  if (!run.inputs.empty()) out["inputs"] = run.inputs;
  if (run.trajectory_stride != 1) out["trajectory_stride"] = run.trajectory_stride;
  if (!run.radius.empty()) out["radius"] = run.radius;
  if (!run.refreshed.empty()) out["refreshed"] = run.refreshed;
  return out;
}

}  // namespace drc::api
