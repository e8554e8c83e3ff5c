#include "solvers/qp/conic_qp.h"

#include <algorithm>
#include <cmath>
#include <memory>

#include "solvers/qp/cone_algebra_internal.h"
#include "solvers/qp/qp_kkt_internal.h"

namespace drc {
namespace {

using qp_internal::ConeShape;
using qp_internal::NesterovToddScaling;

// The corrector's direction is refined once the gap is below this,
// relative to 1 + |cost| (see Solve).
constexpr double kRefineBelowGap = 1e-4;

bool AllFinite(const Eigen::SparseMatrix<double>& matrix) {
  return Eigen::Map<const Eigen::VectorXd>(matrix.valuePtr(), matrix.nonZeros()).allFinite();
}

double InfinityNorm(const Eigen::VectorXd& v) { return v.size() == 0 ? 0.0 : v.lpNorm<Eigen::Infinity>(); }

// True when every stored entry of `update` lies in `pattern`'s pattern.
bool WithinPattern(const Eigen::SparseMatrix<double>& pattern, const Eigen::SparseMatrix<double>& update) {
  if (pattern.rows() != update.rows() || pattern.cols() != update.cols()) return false;
  for (int col = 0; col < update.outerSize(); ++col) {
    Eigen::SparseMatrix<double>::InnerIterator known(pattern, col);
    for (Eigen::SparseMatrix<double>::InnerIterator it(update, col); it; ++it) {
      while (known && known.row() < it.row()) ++known;
      if (!known || known.row() != it.row()) return false;
    }
  }
  return true;
}

// `update`'s values in `pattern`'s structure (absent entries zero).
void Embed(const Eigen::SparseMatrix<double>& update, Eigen::SparseMatrix<double>* pattern) {
  for (int col = 0; col < pattern->outerSize(); ++col) {
    Eigen::SparseMatrix<double>::InnerIterator from(update, col);
    for (Eigen::SparseMatrix<double>::InnerIterator it(*pattern, col); it; ++it) {
      while (from && from.row() < it.row()) ++from;
      it.valueRef() = from && from.row() == it.row() ? from.value() : 0.0;
    }
  }
}

}  // namespace

Status ConicQp::Validate() const {
  const Eigen::Index n = q.size();
  if (n < 1) return Status::Invalid("/q", "the problem needs at least one variable");
  if (P.rows() != n || P.cols() != n) return Status::Invalid("/P", "must be n x n with n = q's length");
  if (A.cols() != n || A.rows() != b.size()) return Status::Invalid("/A", "must be p x n with p = b's length");
  if (G.cols() != n || G.rows() != h.size()) return Status::Invalid("/G", "must be m x n with m = h's length");
  if (num_linear < 0) return Status::Invalid("/num_linear", "must not be negative");
  Eigen::Index rows = num_linear;
  for (size_t c = 0; c < cone_sizes.size(); ++c) {
    if (cone_sizes[c] < 1) return Status::Invalid("/cone_sizes/" + std::to_string(c), "must be at least 1");
    rows += cone_sizes[c];
  }
  if (rows != G.rows()) return Status::Invalid("/cone_sizes", "num_linear plus the cone sizes must equal G's rows");
  if (!AllFinite(P)) return Status::Invalid("/P", "must be finite");
  if (!AllFinite(A)) return Status::Invalid("/A", "must be finite");
  if (!AllFinite(G)) return Status::Invalid("/G", "must be finite");
  if (!q.allFinite()) return Status::Invalid("/q", "must be finite");
  if (!b.allFinite()) return Status::Invalid("/b", "must be finite");
  if (!h.allFinite()) return Status::Invalid("/h", "must be finite");
  return Status();
}

Status ConicQpSettings::Validate() const {
  if (!(tolerance > 0) || tolerance >= 1) return Status::Invalid("tolerance", "must be in (0, 1)");
  if (!(infeasibility_tolerance > 0) || infeasibility_tolerance >= 1) {
    return Status::Invalid("infeasibility_tolerance", "must be in (0, 1)");
  }
  if (max_iterations < 1) return Status::Invalid("max_iterations", "must be at least 1");
  if (!(regularization >= 0) || regularization > 1e-3) return Status::Invalid("regularization", "must be in [0, 1e-3]");
  if (refinement_steps < 0 || refinement_steps > 20) return Status::Invalid("refinement_steps", "must be in 0..20");
  if (!(step_fraction > 0) || step_fraction >= 1) return Status::Invalid("step_fraction", "must be in (0, 1)");
  return Status();
}

const char* ConicQpStatusName(ConicQpStatus status) {
  switch (status) {
    case ConicQpStatus::kOptimal: return "optimal";
    case ConicQpStatus::kPrimalInfeasible: return "primal_infeasible";
    case ConicQpStatus::kDualInfeasible: return "dual_infeasible";
    case ConicQpStatus::kIterationLimit: return "iteration_limit";
    case ConicQpStatus::kTimeLimit: return "time_limit";
    case ConicQpStatus::kNumericalError: return "numerical_error";
    case ConicQpStatus::kReducedAccuracy: return "reduced_accuracy";
  }
  return "unknown";
}

/// The interior-point iteration's vectors, kept between solves.
struct ConicQpSolver::IterationWork {
  explicit IterationWork(const ConeShape& shape) : scaling(std::make_unique<NesterovToddScaling>(shape)) {}
  std::unique_ptr<NesterovToddScaling> scaling;
  Eigen::VectorXd rhs, direction, dx, dy, dz, ds, scaled_ds, scaled_dz, w_squared_dz, w_t, r_x, r_y, r_z;
  Eigen::VectorXd lambda_squared, second_order, target, divided;
  ConicQpProducts products;
};

ConicQpSolver::ConicQpSolver() = default;
ConicQpSolver::~ConicQpSolver() = default;

Status ConicQpSolver::Setup(const ConicQp& problem, const ConicQpSettings& settings) {
  DRC_RETURN_IF_ERROR(problem.Validate());
  DRC_RETURN_IF_ERROR(settings.Validate());
  kkt_.reset();
  problem_ = problem;
  problem_.P.makeCompressed();
  problem_.A.makeCompressed();
  problem_.G.makeCompressed();
  settings_ = settings;
  shape_ = std::make_unique<qp_internal::ConeShape>(problem_.num_linear, problem_.cone_sizes);
  kkt_ = std::make_unique<ConicQpKkt>(problem_, *shape_, settings_.regularization);
  work_ = std::make_unique<IterationWork>(*shape_);
  return Status();
}

Status ConicQpSolver::UpdateVectors(const Eigen::VectorXd& q, const Eigen::VectorXd& b, const Eigen::VectorXd& h) {
  if (kkt_ == nullptr) return Status(StatusCode::kInternal, "the solver is not set up");
  if (q.size() != problem_.q.size() || !q.allFinite()) return Status::Invalid("/q", "must keep its length and be finite");
  if (b.size() != problem_.b.size() || !b.allFinite()) return Status::Invalid("/b", "must keep its length and be finite");
  if (h.size() != problem_.h.size() || !h.allFinite()) return Status::Invalid("/h", "must keep its length and be finite");
  problem_.q = q;
  problem_.b = b;
  problem_.h = h;
  return Status();
}

Status ConicQpSolver::UpdateMatrices(const Eigen::SparseMatrix<double>& P, const Eigen::SparseMatrix<double>& A,
                                     const Eigen::SparseMatrix<double>& G) {
  if (kkt_ == nullptr) return Status(StatusCode::kInternal, "the solver is not set up");
  if (!WithinPattern(problem_.P, P) || !AllFinite(P)) return Status::Invalid("/P", "must keep the set-up pattern");
  if (!WithinPattern(problem_.A, A) || !AllFinite(A)) return Status::Invalid("/A", "must keep the set-up pattern");
  if (!WithinPattern(problem_.G, G) || !AllFinite(G)) return Status::Invalid("/G", "must keep the set-up pattern");
  Embed(P, &problem_.P);
  Embed(A, &problem_.A);
  Embed(G, &problem_.G);
  kkt_->LoadMatrices(problem_);
  return Status();
}

Status ConicQpSolver::WarmStart(const Eigen::VectorXd& x, const Eigen::VectorXd& y, const Eigen::VectorXd& z,
                                const Eigen::VectorXd& s, double margin) {
  if (kkt_ == nullptr) return Status(StatusCode::kInternal, "the solver is not set up");
  const Eigen::Index n = problem_.q.size(), p = problem_.b.size(), m = problem_.h.size();
  if (x.size() != n || !x.allFinite()) return Status::Invalid("/x", "must have n entries, all finite");
  if (y.size() != p || !y.allFinite()) return Status::Invalid("/y", "must have p entries, all finite");
  if (z.size() != m || !z.allFinite()) return Status::Invalid("/z", "must have m entries, all finite");
  if (s.size() != m || !s.allFinite()) return Status::Invalid("/s", "must have m entries, all finite");
  if (!(margin > 0) || !std::isfinite(margin)) return Status::Invalid("/margin", "must be positive and finite");
  warm_start_.x = x;
  warm_start_.y = y;
  warm_start_.z = z;
  warm_start_.s = s;
  warm_margin_ = margin;
  has_warm_start_ = true;
  return Status();
}

Status ConicQpSolver::UpdateSettings(const ConicQpSettings& settings) {
  DRC_RETURN_IF_ERROR(settings.Validate());
  settings_ = settings;
  return Status();
}

Status ConicQpSolver::Solve(ConicQpSolution* solution) {
  if (kkt_ == nullptr) return Status(StatusCode::kInternal, "the solver is not set up");
  const ConicQp& qp = problem_;
  const ConeShape& shape = *shape_;
  const int n = qp.num_variables(), p = static_cast<int>(qp.A.rows()), m = static_cast<int>(qp.G.rows());
  const int refinement = settings_.refinement_steps;
  // The vectors keep their storage (reused by a caller that solves again).
  solution->status = ConicQpStatus::kNumericalError;
  solution->objective = solution->primal_residual = solution->dual_residual = solution->gap = 0;
  solution->iterations = 0;
  ConicQpSolution& out = *solution;
  auto finish = [&](ConicQpStatus status) {
    out.status = status;
    out.objective = 0.5 * out.x.dot(qp.P.selfadjointView<Eigen::Upper>() * out.x) + qp.q.dot(out.x);
    return Status();
  };
  const Eigen::VectorXd identity = qp_internal::ConeIdentity(shape);
  const bool warm = has_warm_start_ && m > 0;
  has_warm_start_ = false;
  // Work vectors live in the solver between solves: at 10^4 rows fresh
  // ones cost page faults on every solve.
  IterationWork& work = *work_;
  Eigen::VectorXd& rhs = work.rhs;
  Eigen::VectorXd& direction = work.direction;
  rhs.resize(n + p + m);
  if (warm) {
    // The given point, with s and z moved inside K.
    out.x = std::move(warm_start_.x);
    out.y = std::move(warm_start_.y);
    out.z = std::move(warm_start_.z);
    out.s = std::move(warm_start_.s);
    qp_internal::MoveInside(shape, warm_margin_, &out.s);
    qp_internal::MoveInside(shape, warm_margin_, &out.z);
  } else {
    // Starting point (as CVXOPT's coneqp): the least-squares primal and dual
    // points of the system with W = I, shifted into the interior of K.
    if (!kkt_->Factor(nullptr)) return finish(ConicQpStatus::kNumericalError);
    rhs << Eigen::VectorXd::Zero(n), qp.b, qp.h;
    kkt_->Solve(qp, nullptr, rhs, refinement, &direction);
    out.x = direction.head(n);
    out.s = -direction.tail(m);
    rhs << -qp.q, Eigen::VectorXd::Zero(p + m);
    kkt_->Solve(qp, nullptr, rhs, refinement, &direction);
    out.y = direction.segment(n, p);
    out.z = direction.tail(m);
    if (m == 0) {
      // Only equalities: the first solve's x and the second's y are not one
      // point; solve the system once more for both.
      rhs << -qp.q, qp.b;
      kkt_->Solve(qp, nullptr, rhs, refinement, &direction);
      out.x = direction.head(n);
      out.y = direction.segment(n, p);
      out.primal_residual = InfinityNorm(qp.A * out.x - qp.b);
      out.dual_residual =
          InfinityNorm(qp.P.selfadjointView<Eigen::Upper>() * out.x + qp.q + qp.A.transpose() * out.y);
      const bool solved = out.primal_residual <= settings_.tolerance * (1 + InfinityNorm(qp.b)) &&
                          out.dual_residual <= settings_.tolerance * (1 + InfinityNorm(qp.q));
      return finish(solved ? ConicQpStatus::kOptimal : ConicQpStatus::kNumericalError);
    }
    for (Eigen::VectorXd* point : {&out.s, &out.z}) {
      const double outside = qp_internal::DistanceOutside(shape, *point);
      if (outside >= -1e-8) *point += (1 + outside) * identity;
    }
  }

  const double primal_scale = 1 + std::max(InfinityNorm(qp.b), InfinityNorm(qp.h));
  const double dual_scale = 1 + InfinityNorm(qp.q);
  const double degree = shape.degree();
  NesterovToddScaling& scaling = *work.scaling;
  Eigen::VectorXd &dx = work.dx, &dy = work.dy, &dz = work.dz, &ds = work.ds;
  Eigen::VectorXd &scaled_ds = work.scaled_ds, &scaled_dz = work.scaled_dz, &w_squared_dz = work.w_squared_dz;
  Eigen::VectorXd &w_t = work.w_t, &r_x = work.r_x, &r_y = work.r_y, &r_z = work.r_z;
  Eigen::VectorXd &lambda_squared = work.lambda_squared, &second_order = work.second_order;
  Eigen::VectorXd &target = work.target, &divided = work.divided;
  ConicQpProducts& products = work.products;
  dx.resize(0);  // the unboundedness test below reads dx only once a step has set it
  for (int iteration = 0;; ++iteration) {
    ComputeProducts(qp, out.x, out.y, out.z, &products);
    const Eigen::VectorXd& px = products.px;
    const Eigen::VectorXd& dual_terms = products.dual_terms;
    r_x = px + qp.q + dual_terms;
    r_y = products.ax - qp.b;
    r_z = products.gx + out.s - qp.h;
    out.iterations = iteration;
    out.gap = out.s.dot(out.z);
    out.primal_residual = std::max(InfinityNorm(r_y), InfinityNorm(r_z));
    out.dual_residual = InfinityNorm(r_x);
    const double primal_cost = 0.5 * out.x.dot(px) + qp.q.dot(out.x);
    const double tolerance = settings_.tolerance;
    auto within = [&](double factor) {
      return out.primal_residual <= factor * tolerance * primal_scale &&
             out.dual_residual <= factor * tolerance * dual_scale &&
             out.gap <= factor * tolerance * (1 + std::abs(primal_cost));
    };
    if (within(1)) return finish(ConicQpStatus::kOptimal);
    // A stall (no factor, no step) near the solution is rounding, not failure.
    const ConicQpStatus stalled =
        within(kReducedAccuracyFactor) ? ConicQpStatus::kReducedAccuracy : ConicQpStatus::kNumericalError;
    // Farkas certificates in the iterates: an infeasible problem drives
    // (y, z) along a ray with A'y + G'z -> 0 and b'y + h'z < 0 while the
    // primal residual stays; an unbounded one drives x along a ray with
    // Px, Ax -> 0, -Gx in K and q'x < 0 while the dual residual stays.
    // (The residual tests come first: they are free, the rays are not.)
    const double ray = out.primal_residual > 1e-6 * primal_scale ? -(qp.b.dot(out.y) + qp.h.dot(out.z)) : 0.0;
    if (ray > 0 && InfinityNorm(dual_terms) <= settings_.infeasibility_tolerance * ray) {
      const double norm = std::max(InfinityNorm(out.y), InfinityNorm(out.z));
      out.y /= norm;
      out.z /= norm;
      return finish(ConicQpStatus::kPrimalInfeasible);
    }
    for (const Eigen::VectorXd* candidate : {&out.x, &dx}) {
      if (candidate->size() != n || !(out.dual_residual > 1e-6 * dual_scale)) continue;
      const double descent = -qp.q.dot(*candidate);
      if (!(descent > 0)) continue;
      const Eigen::VectorXd g_ray = -(qp.G * *candidate);
      const double residual =
          std::max({InfinityNorm(qp.P.selfadjointView<Eigen::Upper>() * *candidate),
                    InfinityNorm(qp.A * *candidate), qp_internal::ConeViolation(shape, g_ray)});
      if (residual <= settings_.infeasibility_tolerance * descent) {
        out.x = *candidate / InfinityNorm(*candidate);
        return finish(ConicQpStatus::kDualInfeasible);
      }
    }
    if (iteration >= settings_.max_iterations) return finish(ConicQpStatus::kIterationLimit);
    if (std::chrono::steady_clock::now() >= settings_.deadline) return finish(ConicQpStatus::kTimeLimit);

    if (!scaling.Compute(out.s, out.z) || !kkt_->Factor(&scaling)) return finish(stalled);
    const Eigen::VectorXd& lambda = scaling.lambda();
    const double mu = out.gap / degree;

    // Predictor: the affine-scaling direction (complementarity target 0).
    // It only sets the centring and the second-order term, so the error of
    // the static regularization (relative 1e-9) does not matter and it is
    // not refined; the corrector is. A factor with cancelled pivots
    // regularized is off by more, and then both are refined.
    rhs << -r_x, -r_y, -r_z + out.s;
    kkt_->Solve(qp, &scaling, rhs, kkt_->regularized_pivots() > 0 ? refinement : 0, &direction);
    dz = direction.tail(m);
    scaling.ApplyWSquared(dz, &w_squared_dz);
    ds = -out.s - w_squared_dz;
    const double affine_step =
        std::min(qp_internal::MaxStep(shape, out.s, ds, 1.0), qp_internal::MaxStep(shape, out.z, dz, 1.0));
    const double affine_gap = (out.s + affine_step * ds).dot(out.z + affine_step * dz);
    const double sigma = std::pow(std::clamp(affine_gap / out.gap, 0.0, 1.0), 3);

    // Corrector: Mehrotra's second-order term and the centring sigma mu.
    scaling.ApplyWInverse(ds, &scaled_ds);
    scaling.ApplyW(dz, &scaled_dz);
    qp_internal::JordanProduct(shape, lambda, lambda, &lambda_squared);
    qp_internal::JordanProduct(shape, scaled_ds, scaled_dz, &second_order);
    target = -lambda_squared - second_order + sigma * mu * identity;
    qp_internal::JordanDivide(shape, lambda, target, &divided);
    scaling.ApplyW(divided, &w_t);
    // Refined once the gap is small (the weights then span 1e-12..1e12 and
    // the static regularization's error grows with them) or when pivots
    // were regularized; before that the error is far below the iterate's
    // own residuals (the same iterations on every benchmark problem, with
    // half the solves).
    rhs << -r_x, -r_y, -r_z - w_t;
    const bool refine = kkt_->regularized_pivots() > 0 || out.gap <= kRefineBelowGap * (1 + std::abs(primal_cost));
    kkt_->Solve(qp, &scaling, rhs, refine ? refinement : 0, &direction);
    dx = direction.head(n);
    dy = direction.segment(n, p);
    dz = direction.tail(m);
    scaling.ApplyWSquared(dz, &w_squared_dz);
    ds = w_t - w_squared_dz;
    const double largest = std::min(qp_internal::MaxStep(shape, out.s, ds, 1e300),
                                    qp_internal::MaxStep(shape, out.z, dz, 1e300));
    const double step = std::min(1.0, settings_.step_fraction * largest);
    if (!(step > 1e-12) || !direction.allFinite()) return finish(stalled);
    out.x += step * dx;
    out.y += step * dy;
    out.z += step * dz;
    out.s += step * ds;
  }
}

}  // namespace drc
