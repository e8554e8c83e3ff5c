#pragma once

#include <utility>
#include <vector>

#include <Eigen/Dense>

namespace drc {

/// One (row, column) entry of a sparse matrix's fixed structure.
struct SparseEntry {
  int row = 0;
  int col = 0;
};

/// A constraint row whose exact meaning is the second-order cone
///   ||w_vector_variables|| <= w_bound_variable;
/// its function in Constraints() is a smoothed form (for backends that only
/// see derivatives, such as Ipopt), while a conic backend imposes the cone
/// itself.
struct SecondOrderConeRow {
  int row = 0;
  std::vector<int> vector_variables;
  int bound_variable = 0;
};

/// A smooth nonlinear program, described to any NLP backend:
///   minimize f(w)  subject to  g_lower <= g(w) <= g_upper,
///                              w_lower <= w <= w_upper,
/// with w in R^num_variables and g in R^num_constraints. The sparsity
/// structures are fixed for the object's lifetime so a backend can set up
/// once and solve again and again. Infinite bounds are +-infinity.
/// Evaluations return false when the value is not finite at `w` (the backend
/// then backtracks); they must be thread-compatible (const, no shared state).
class NonlinearProgram {
 public:
  virtual ~NonlinearProgram() = default;

  virtual int num_variables() const = 0;
  virtual int num_constraints() const = 0;

  /// Fills the four bound vectors, each resized here.
  virtual void Bounds(Eigen::VectorXd* w_lower, Eigen::VectorXd* w_upper, Eigen::VectorXd* g_lower,
                      Eigen::VectorXd* g_upper) const = 0;
  /// A starting point of length num_variables.
  virtual Eigen::VectorXd InitialGuess() const = 0;

  /// Entries of dg/dw that may be non-zero; JacobianValues fills them in order.
  virtual std::vector<SparseEntry> JacobianStructure() const = 0;
  /// Lower-triangle (row >= col) entries of the Lagrangian's Hessian; repeated
  /// entries are summed. HessianValues fills them in order.
  virtual std::vector<SparseEntry> HessianStructure() const = 0;

  virtual bool Objective(const Eigen::VectorXd& w, double* value) const = 0;
  /// Gradient of f, resized to num_variables.
  virtual bool ObjectiveGradient(const Eigen::VectorXd& w, Eigen::VectorXd* gradient) const = 0;
  /// g(w), resized to num_constraints.
  virtual bool Constraints(const Eigen::VectorXd& w, Eigen::VectorXd* values) const = 0;
  /// Values of the Jacobian entries, in JacobianStructure order.
  virtual bool JacobianValues(const Eigen::VectorXd& w, double* values) const = 0;
  /// g(w) and the Jacobian's values at one point, for a backend that needs
  /// both (the SQP). The default calls Constraints and JacobianValues; a
  /// program whose rows compute their value on the way to their gradient
  /// overrides it with one pass.
  virtual bool ConstraintsAndJacobian(const Eigen::VectorXd& w, Eigen::VectorXd* values, double* jacobian) const {
    return Constraints(w, values) && JacobianValues(w, jacobian);
  }
  /// Values of objective_factor * Hess f + sum_i multipliers_i Hess g_i, in
  /// HessianStructure order.
  virtual bool HessianValues(const Eigen::VectorXd& w, double objective_factor,
                             const Eigen::VectorXd& multipliers, double* values) const = 0;
  /// The rows that are second-order cones (their upper bound 0, lower bound
  /// -infinity); none by default.
  virtual std::vector<SecondOrderConeRow> SecondOrderConeRows() const { return {}; }
};

}  // namespace drc
