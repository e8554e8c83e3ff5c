#include "solvers/mpc/simulated_plant.h"

#include <string>

#include "solvers/mpc/argument_path.h"

namespace drc {

std::uint64_t ClosedLoopStreamSeed(std::uint64_t seed, int run, int purpose) {
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(run) * 0xBF58476D1CE4E5B9ull +
                    static_cast<std::uint64_t>(purpose) * 0x94D049BB133111EBull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

StatusOr<SimulatedPlant> SimulatedPlant::Create(const ClosedLoopSpec& spec, int run) {
  if (spec.steps < 1) return Status::Invalid("/steps", "must be at least 1");
  const TubeControllerSpec& model = spec.controller;
  const int n = static_cast<int>(model.system.A.rows()), m = static_cast<int>(model.system.B.cols());
  SimulatedPlant plant;
  // w(0..T-1): a single "trajectory" through a zero closed loop is exactly
  // a sequence of independent draws.
  const NoiseModel& noise = spec.plant_noise.has_value() ? *spec.plant_noise : spec.noise;
  StatusOr<ErrorScenarios> draws = ErrorScenarios::Sample(
      Eigen::MatrixXd::Zero(n, n), noise, ErrorScenarioOptions{1, spec.steps, ClosedLoopStreamSeed(spec.seed, run, 1)});
  if (!draws.ok()) {
    // Sample names its own arguments; a plant's are its spec's fields: the
    // steps, and the plant's own noise or else the model's.
    const Status& failed = draws.status();
    const bool steps = failed.field().rfind("options.steps", 0) == 0;
    const std::string noise_prefix = spec.plant_noise.has_value() ? "/plant" : "";
    return Status(failed.code(), failed.message(), steps ? "/steps" : noise_prefix + ArgumentPointer(failed.field()));
  }
  plant.noise_ = std::move(*draws);
  const Eigen::MatrixXd pattern =
      spec.mismatch_pattern.size() == 0 ? Eigen::MatrixXd::Identity(n, n) : spec.mismatch_pattern;
  if (pattern.rows() != n || pattern.cols() != n || !pattern.allFinite()) {
    return Status::Invalid("/plant/mismatch_pattern", "must be a finite " + std::to_string(n) + " x " +
                                                          std::to_string(n) + " matrix");
  }
  plant.a_ = model.system.A + spec.mismatch_lambda * pattern;
  plant.b_ = spec.plant_input.size() == 0 ? model.system.B : spec.plant_input;
  if (plant.b_.rows() != n || plant.b_.cols() != m || !plant.b_.allFinite()) {
    return Status::Invalid("/plant/B", "must be a finite " + std::to_string(n) + " x " + std::to_string(m) + " matrix");
  }
  plant.q_ = model.cost.Q;
  plant.r_ = model.cost.R;
  plant.constraints_ = model.constraints;
  plant.x_ = model.initial_state;
  plant.steps_ = spec.steps;
  return plant;
}

double SimulatedPlant::StageCost(const Eigen::VectorXd& u) const { return x_.dot(q_ * x_) + u.dot(r_ * u); }

Status SimulatedPlant::Apply(const Eigen::VectorXd& u) {
  if (u.size() != b_.cols() || !u.allFinite()) {
    return Status::Invalid("/u", "must be " + std::to_string(b_.cols()) + " finite numbers");
  }
  if (k_ >= steps_) return Status::Invalid("/steps", "the plant ran all its " + std::to_string(steps_) + " steps");
  x_ = a_ * x_ + b_ * u + noise_.At(k_ + 1).row(0).transpose();
  ++k_;
  return Status();
}

std::vector<bool> SimulatedPlant::ConstraintsMet() const {
  const Eigen::VectorXd no_error = Eigen::VectorXd::Zero(x_.size());
  std::vector<bool> met;
  for (const StateConstraint& constraint : constraints_) met.push_back(constraint.constraint->Eval(x_, no_error) <= 0);
  return met;
}

StatusOr<ClosedLoopRun> SimulatePlantRun(
    const ClosedLoopSpec& spec, int run,
    const std::function<StatusOr<LoopControl>(const Eigen::VectorXd& x, int k)>& control,
    const Eigen::VectorXd& initial_nominal) {
  StatusOr<SimulatedPlant> plant = SimulatedPlant::Create(spec, run);
  if (!plant.ok()) return plant.status();
  const Eigen::Index n = spec.controller.system.A.rows(), m = spec.controller.system.B.cols();
  ClosedLoopRun out;
  out.states.resize(spec.steps + 1, n);
  out.nominal.resize(initial_nominal.size() == 0 ? 0 : spec.steps + 1, n);
  out.inputs.resize(spec.steps, m);
  out.satisfied.resize(spec.steps, static_cast<Eigen::Index>(spec.controller.constraints.size()));
  out.states.row(0) = plant->state().transpose();
  if (out.nominal.rows() > 0) out.nominal.row(0) = initial_nominal.transpose();
  for (int k = 0; k < spec.steps; ++k) {
    StatusOr<LoopControl> step = control(plant->state(), k);
    if (!step.ok()) return step.status();
    if (step->u.size() != m || !step->u.allFinite()) {
      return Status::Invalid("/u", "the controller answered " + std::to_string(step->u.size()) + " numbers for " +
                                       std::to_string(m) + " inputs, or not finite ones");
    }
    if (!step->optimal) ++out.failed_steps;
    out.solve_time_ms.push_back(step->solve_time_ms);
    if (step->adaptation.active) out.adaptation.push_back(SummarizeAdaptation(step->adaptation));
    out.cost += plant->StageCost(step->u);
    out.inputs.row(k) = step->u.transpose();
    DRC_RETURN_IF_ERROR(plant->Apply(step->u));
    out.states.row(k + 1) = plant->state().transpose();
    if (out.nominal.rows() > 0 && step->nominal.size() == n) out.nominal.row(k + 1) = step->nominal.transpose();
    const std::vector<bool> met = plant->ConstraintsMet();
    for (size_t c = 0; c < met.size(); ++c) out.satisfied(k, static_cast<Eigen::Index>(c)) = met[c];
  }
  return out;
}

}  // namespace drc
