#include "solvers/robust/kernel_majorant.h"

#include <cmath>
#include <limits>

#include "solvers/kernel/gaussian_kernel.h"
#include "solvers/kernel/support_points.h"
#include "solvers/nlp/nonlinear_program.h"
#include "solvers/robust/smoothed_norm.h"

namespace drc {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// Variables w = [f0, beta (N), t, tau]; rows: N scenario rows, S support
// rows, one norm row. All rows but the last are linear.
class KernelMajorantProgram final : public NonlinearProgram {
 public:
  KernelMajorantProgram(const KernelBasis& basis, const Eigen::VectorXd& constraint_at_support)
      : basis_(basis), values_(constraint_at_support), n_(static_cast<int>(basis.scenarios.rows())),
        s_(static_cast<int>(basis.support_points.rows())) {}

  int num_variables() const override { return n_ + 3; }
  int num_constraints() const override { return n_ + s_ + 1; }
  int t_index() const { return n_ + 1; }
  int tau_index() const { return n_ + 2; }

  void Bounds(Eigen::VectorXd* w_lower, Eigen::VectorXd* w_upper, Eigen::VectorXd* g_lower,
              Eigen::VectorXd* g_upper) const override {
    *w_lower = Eigen::VectorXd::Constant(num_variables(), -kInfinity);
    *w_upper = Eigen::VectorXd::Constant(num_variables(), kInfinity);
    (*w_lower)[tau_index()] = 0;
    *g_lower = Eigen::VectorXd::Constant(num_constraints(), -kInfinity);
    *g_upper = Eigen::VectorXd::Zero(num_constraints());
    g_upper->segment(n_, s_) = -values_;  // -h(z_s) <= -c_s
  }

  Eigen::VectorXd InitialGuess() const override {
    // h = constant max c: feasible, with slack in the norm row.
    Eigen::VectorXd w = Eigen::VectorXd::Zero(num_variables());
    w[0] = values_.maxCoeff() + 1e-3;
    w[t_index()] = w[0] + 1e-3;
    w[tau_index()] = 1;
    return w;
  }

  std::vector<SparseEntry> JacobianStructure() const override {
    std::vector<SparseEntry> entries;
    for (int j = 0; j < n_; ++j) {
      for (int l = 0; l <= n_; ++l) entries.push_back({j, l});
      entries.push_back({j, t_index()});
    }
    for (int s = 0; s < s_; ++s) {
      for (int l = 0; l <= n_; ++l) entries.push_back({n_ + s, l});
    }
    for (int l = 1; l <= n_; ++l) entries.push_back({n_ + s_, l});
    entries.push_back({n_ + s_, tau_index()});
    return entries;
  }

  std::vector<SparseEntry> HessianStructure() const override {
    std::vector<SparseEntry> entries;
    for (int a = 1; a <= n_; ++a) {
      for (int b = 1; b <= a; ++b) entries.push_back({a, b});
    }
    return entries;
  }

  bool Objective(const Eigen::VectorXd& w, double* value) const override {
    *value = w[t_index()] + basis_.epsilon * w[tau_index()];
    return true;
  }
  bool ObjectiveGradient(const Eigen::VectorXd&, Eigen::VectorXd* gradient) const override {
    *gradient = Eigen::VectorXd::Zero(num_variables());
    (*gradient)[t_index()] = 1;
    (*gradient)[tau_index()] = basis_.epsilon;
    return true;
  }
  bool Constraints(const Eigen::VectorXd& w, Eigen::VectorXd* values) const override {
    const double f0 = w[0];
    const Eigen::VectorXd beta = w.segment(1, n_);
    values->resize(num_constraints());
    values->head(n_) = (basis_.scenario_features() * beta).array() + f0 - w[t_index()];
    values->segment(n_, s_) = -((basis_.support_features * beta).array() + f0);
    (*values)[n_ + s_] = SmoothedNorm(beta) - w[tau_index()];
    return true;
  }
  bool JacobianValues(const Eigen::VectorXd& w, double* values) const override {
    int k = 0;
    for (int j = 0; j < n_; ++j) {
      values[k++] = 1;
      for (int l = 0; l < n_; ++l) values[k++] = basis_.support_features(j, l);
      values[k++] = -1;
    }
    for (int s = 0; s < s_; ++s) {
      values[k++] = -1;
      for (int l = 0; l < n_; ++l) values[k++] = -basis_.support_features(s, l);
    }
    const Eigen::VectorXd gradient = SmoothedNormGradient(w.segment(1, n_));
    for (int l = 0; l < n_; ++l) values[k++] = gradient[l];
    values[k] = -1;
    return true;
  }
  bool HessianValues(const Eigen::VectorXd& w, double, const Eigen::VectorXd& multipliers,
                     double* values) const override {
    const Eigen::MatrixXd hessian = multipliers[n_ + s_] * SmoothedNormHessian(w.segment(1, n_));
    int k = 0;
    for (int a = 0; a < n_; ++a) {
      for (int b = 0; b <= a; ++b) values[k++] = hessian(a, b);
    }
    return true;
  }

  /// The norm row ||beta|| - tau <= 0 is the cone ||beta|| <= tau.
  std::vector<SecondOrderConeRow> SecondOrderConeRows() const override {
    SecondOrderConeRow cone;
    cone.row = n_ + s_;
    for (int l = 1; l <= n_; ++l) cone.vector_variables.push_back(l);
    cone.bound_variable = n_ + 2;
    return {cone};
  }

 private:
  const KernelBasis& basis_;
  const Eigen::VectorXd& values_;
  int n_;
  int s_;
};

}  // namespace

StatusOr<KernelBasis> KernelBasis::Create(const Eigen::MatrixXd& scenarios, const RobustMethod& method) {
  KernelBasis basis;
  basis.scenarios = scenarios;
  basis.epsilon = method.epsilon;
  if (method.bandwidth) {
    basis.bandwidth = *method.bandwidth;
  } else {
    StatusOr<double> median = MedianHeuristicBandwidth(scenarios);
    if (!median.ok()) {
      return Status::Invalid("/method/bandwidth",
                             "cannot be chosen by the median heuristic: " + median.status().message());
    }
    basis.bandwidth = *median;
  }
  basis.support_points = SupportPoints(scenarios, method.grid);
  basis.gram = KernelMatrix(scenarios, scenarios, basis.bandwidth);
  basis.support_gram = KernelMatrix(basis.support_points, scenarios, basis.bandwidth);
  // The Gram matrix of close scenarios is near singular: add the least
  // jitter that lets the Cholesky factorization succeed.
  const Eigen::Index n = scenarios.rows();
  for (basis.jitter = 1e-10; basis.jitter < 1; basis.jitter *= 100) {
    Eigen::LLT<Eigen::MatrixXd> cholesky(basis.gram + basis.jitter * Eigen::MatrixXd::Identity(n, n));
    if (cholesky.info() == Eigen::Success) {
      basis.factor = cholesky.matrixL();
      break;
    }
  }
  if (basis.factor.rows() != n) return Status(StatusCode::kInternal, "the kernel Gram matrix cannot be factored");
  basis.support_features =
      basis.factor.triangularView<Eigen::Lower>().solve(basis.support_gram.transpose()).transpose();
  return basis;
}

Eigen::VectorXd KernelBasis::AlphaFromBeta(const Eigen::VectorXd& beta) const {
  return factor.transpose().triangularView<Eigen::Upper>().solve(beta);
}

StatusOr<CertificateCheck> VerifyKernelCertificate(const KernelCertificate& certificate,
                                                   const Eigen::VectorXd& constraint_at_support,
                                                   double tolerance) {
  const Eigen::Index n = certificate.scenarios.rows(), s = certificate.support_points.rows();
  if (certificate.alpha.size() != n || constraint_at_support.size() != s ||
      certificate.support_points.cols() != certificate.scenarios.cols() || !(certificate.bandwidth > 0)) {
    return Status::Invalid("/certificate", "sizes of alpha, scenarios and support points do not agree");
  }
  // Recomputed from the definition of h, not from the solver's matrices.
  auto h = [&](const Eigen::VectorXd& z) {
    double sum = certificate.f0;
    for (Eigen::Index l = 0; l < n; ++l) {
      sum += certificate.alpha[l] *
             GaussianKernel(certificate.scenarios.row(l).transpose(), z, certificate.bandwidth);
    }
    return sum;
  };
  CertificateCheck check;
  check.max_shortfall = -std::numeric_limits<double>::infinity();
  for (Eigen::Index k = 0; k < s; ++k) {
    check.max_shortfall =
        std::max(check.max_shortfall, constraint_at_support[k] - h(certificate.support_points.row(k).transpose()));
  }
  double norm_squared = 0;
  for (Eigen::Index a = 0; a < n; ++a) {
    for (Eigen::Index b = 0; b < n; ++b) {
      norm_squared += certificate.alpha[a] * certificate.alpha[b] *
                      GaussianKernel(certificate.scenarios.row(a).transpose(),
                                     certificate.scenarios.row(b).transpose(), certificate.bandwidth);
    }
  }
  check.rkhs_norm = std::sqrt(std::max(0.0, norm_squared));
  double scenario_max = -std::numeric_limits<double>::infinity();
  for (Eigen::Index j = 0; j < n; ++j) scenario_max = std::max(scenario_max, h(certificate.scenarios.row(j).transpose()));
  check.certified_value = scenario_max + certificate.epsilon * check.rkhs_norm;
  check.majorizes = check.max_shortfall <= tolerance;
  check.certifies_satisfied = check.majorizes && check.certified_value <= tolerance;
  return check;
}

Status SolveKernelMajorant(const KernelBasis& basis, const Eigen::VectorXd& constraint_at_support,
                           NlpBackend* backend, KernelMajorantSolution* solution, int max_iterations) {
  if (constraint_at_support.size() != basis.support_points.rows()) {
    return Status(StatusCode::kInternal, "constraint values do not match the support points");
  }
  // The problem is equivariant: c -> (c - shift) / scale maps the optimum
  // (f0, alpha, t, tau) to ((f0 - shift) / scale, alpha / scale, ...). Solving
  // the normalized values (max 0, range 1) keeps Ipopt's start and scaling
  // the same whatever the constraint's offset; unnormalized offsets made the
  // restoration phase fail.
  const double shift = constraint_at_support.maxCoeff();
  const double range = constraint_at_support.maxCoeff() - constraint_at_support.minCoeff();
  const double scale = range > 1e-12 ? range : 1.0;
  const Eigen::VectorXd normalized = (constraint_at_support.array() - shift) / scale;
  const KernelMajorantProgram program(basis, normalized);
  SolverOptions options;
  options.tolerance = 1e-10;
  options.max_iterations = max_iterations;
  NlpSolution nlp;
  DRC_RETURN_IF_ERROR(backend->Solve(program, options, nullptr, &nlp));
  if (nlp.status != SolveStatus::kOptimal) {
    // A last chance: Ipopt with the adaptive barrier, which takes other steps.
    IpoptOptions ipopt = options.ForIpopt();
    ipopt.adaptive_barrier = true;
    DRC_RETURN_IF_ERROR(backend->ipopt()->Solve(program, ipopt, nullptr, &nlp));
  }
  const int n = static_cast<int>(basis.scenarios.rows()), s = static_cast<int>(basis.support_points.rows());
  solution->status = nlp.status;
  solution->iterations = nlp.iterations;
  if (nlp.status != SolveStatus::kOptimal) {
    // The constant majorant h = max_s c_s (f0 = max, alpha = 0, tau = 0) is
    // feasible, so its value bounds the optimum from above: a sound,
    // conservative answer where the solver gave none. Its envelope gradient
    // is that of the largest c_s.
    Eigen::Index largest = 0;
    solution->value = constraint_at_support.maxCoeff(&largest);
    solution->f0 = solution->value;
    solution->alpha = Eigen::VectorXd::Zero(n);
    solution->rkhs_norm = 0;
    solution->support_multipliers = Eigen::VectorXd::Zero(s);
    solution->support_multipliers[largest] = 1;
    return Status();
  }
  solution->iterations = nlp.iterations;
  solution->f0 = nlp.w[0] * scale + shift;
  solution->alpha = basis.AlphaFromBeta(nlp.w.segment(1, n)) * scale;
  solution->rkhs_norm = std::sqrt(std::max(0.0, solution->alpha.dot(basis.gram * solution->alpha)));
  // Evaluate the value from (f0, alpha) rather than (t, tau), which can sit
  // slightly above their tight values at the solver's tolerance.
  solution->value = ((basis.gram * solution->alpha).array() + solution->f0).maxCoeff() +
                    basis.epsilon * solution->rkhs_norm;
  solution->support_multipliers = nlp.constraint_multipliers.segment(n, s).cwiseMax(0.0);
  return Status();
}

}  // namespace drc
