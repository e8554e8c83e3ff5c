#pragma once

#include <memory>
#include <string>

#include <Eigen/Dense>

#include "api/model.h"
#include "common/status.h"
#include "solvers/constraints/uncertain_constraint.h"
#include "solvers/backend/nlp_backend.h"
#include "solvers/robust/robust_method.h"

namespace drc::operations {

/// Row-major api matrix as Eigen (rows x cols; an empty matrix has 0 x `columns`).
Eigen::MatrixXd ToEigen(const api::Matrix& rows, int columns = 0);
Eigen::VectorXd ToEigen(const api::Vector& values);
api::Matrix FromEigen(const Eigen::MatrixXd& matrix);
api::Vector FromEigen(const Eigen::VectorXd& vector);

/// Size of x the constraint spec implies on its own: len(a) for linear, the
/// input size for svm/mlp, the largest x index for an expression (at least 1).
int ImpliedDecisionDimension(const api::ConstraintSpec& spec);

/// Builds the solver's constraint C(x, xi) with x in R^num_decision and xi in
/// R^num_uncertain from a spec; errors carry fields under `pointer`
/// ("/constraint/expr"). A linear spec with no `g` and num_uncertain == 0
/// becomes a plain a.x - b.
StatusOr<std::shared_ptr<const UncertainConstraint>> BuildConstraint(const api::ConstraintSpec& spec,
                                                                     int num_decision, int num_uncertain,
                                                                     const std::string& pointer);

/// Fails (kInvalidArgument at `scenarios_pointer` + "/0") when an expression
/// uses fewer uncertain coordinates than the scenarios have: xi1..xik over
/// scenarios of m > k columns would silently ignore the last m - k columns,
/// which is a mistake in the request, not a choice. Other constraint kinds
/// check the width themselves (BuildConstraint); an expression using more
/// than m fails there too.
Status CheckScenarioWidthUsed(const api::ConstraintSpec& spec, int num_uncertain, const std::string& scenarios_pointer);

/// The solver's method from its spec (fields under `pointer`).
StatusOr<RobustMethod> BuildMethod(const api::MethodSpec& spec, const std::string& pointer);

/// The solver's options from the request's options (at "/options" of a
/// solve, controller or experiment request); fails at "/options/solver" on
/// an unknown backend name. The ranges are checked where the options are
/// used (SolverOptions::Validate).
StatusOr<SolverOptions> BuildSolveOptions(const api::SolveOptionsSpec& spec);

}  // namespace drc::operations
