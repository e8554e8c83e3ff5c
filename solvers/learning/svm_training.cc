#include "solvers/learning/svm_training.h"

#include <libsvm/svm.h>

#include <cmath>
#include <mutex>
#include <random>
#include <vector>

namespace drc {
namespace {

void DiscardLibsvmOutput(const char*) {}

// libsvm prints through one process-wide hook that anyone may reset, so it
// is installed before every training; trainings are serialized so that no
// training reads the hook while another writes it.
std::mutex& LibsvmMutex() {
  static std::mutex mutex;
  return mutex;
}

// Owns the libsvm model and, because a trained model's SV pointers point
// into the problem's node arrays, the nodes too, in the order that frees
// the model first.
struct TrainedModel {
  std::vector<svm_node> nodes;
  std::vector<svm_node*> rows;
  std::vector<double> targets;
  svm_model* model = nullptr;

  TrainedModel() = default;
  TrainedModel(const TrainedModel&) = delete;
  TrainedModel& operator=(const TrainedModel&) = delete;
  ~TrainedModel() {
    if (model != nullptr) svm_free_and_destroy_model(&model);
  }
};

}  // namespace

Status SvmTrainingOptions::Validate() const {
  const auto positive = [](const char* name, double value) {
    if (std::isfinite(value) && value > 0) return Status();
    return Status::Invalid(std::string("/") + name, std::string(name) + " must be finite and > 0");
  };
  DRC_RETURN_IF_ERROR(positive("gamma", gamma));
  DRC_RETURN_IF_ERROR(positive("cost", cost));
  DRC_RETURN_IF_ERROR(positive("tolerance", tolerance));
  return positive("cache_megabytes", cache_megabytes);
}

StatusOr<std::unique_ptr<SvmConstraint>> TrainSvmConstraint(const Eigen::MatrixXd& samples,
                                                            const Eigen::VectorXi& labels,
                                                            const SvmTrainingOptions& options) {
  if (samples.rows() == 0) return Status::Invalid("/samples", "must have at least one sample");
  if (samples.cols() == 0) return Status::Invalid("/samples", "samples must have at least one coordinate");
  if (samples.rows() > kMaxSvmTrainingSamples) {
    return Status(StatusCode::kResourceExhausted,
                  std::to_string(samples.rows()) + " samples exceed the limit of " +
                      std::to_string(kMaxSvmTrainingSamples),
                  "/samples");
  }
  for (Eigen::Index i = 0; i < samples.rows(); ++i) {
    for (Eigen::Index k = 0; k < samples.cols(); ++k) {
      if (!std::isfinite(samples(i, k))) {
        return Status::Invalid("/samples/" + std::to_string(i) + "/" + std::to_string(k), "must be finite");
      }
    }
  }
  if (labels.size() != samples.rows()) {
    return Status::Invalid("/labels", "has " + std::to_string(labels.size()) + " entries but there are " +
                                          std::to_string(samples.rows()) + " samples");
  }
  bool has_safe = false, has_unsafe = false;
  for (Eigen::Index i = 0; i < labels.size(); ++i) {
    if (labels[i] != 1 && labels[i] != -1) {
      return Status::Invalid("/labels/" + std::to_string(i),
                             "must be +1 (safe) or -1 (unsafe), got " + std::to_string(labels[i]));
    }
    (labels[i] == 1 ? has_safe : has_unsafe) = true;
  }
  if (!has_safe || !has_unsafe) {
    return Status::Invalid("/labels", std::string("all samples are ") + (has_safe ? "safe" : "unsafe") +
                                          "; a classifier needs both labels");
  }
  if (Status valid = options.Validate(); !valid.ok()) return valid.WithFieldPrefix("/options");

  const std::lock_guard<std::mutex> lock(LibsvmMutex());
  svm_set_print_string_function(&DiscardLibsvmOutput);
  const int count = static_cast<int>(samples.rows());
  const int dimension = static_cast<int>(samples.cols());
  TrainedModel trained;
  // Dense rows: every coordinate is stored, zeros included, so that an SV
  // read back has all d coordinates; index -1 ends a row.
  trained.nodes.resize(static_cast<size_t>(count) * static_cast<size_t>(dimension + 1));
  trained.rows.resize(static_cast<size_t>(count));
  trained.targets.resize(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) {
    svm_node* row = &trained.nodes[static_cast<size_t>(i) * static_cast<size_t>(dimension + 1)];
    for (int k = 0; k < dimension; ++k) row[k] = svm_node{k + 1, samples(i, k)};
    row[dimension] = svm_node{-1, 0};
    trained.rows[static_cast<size_t>(i)] = row;
    trained.targets[static_cast<size_t>(i)] = labels[i];
  }
  svm_problem problem;
  problem.l = count;
  problem.y = trained.targets.data();
  problem.x = trained.rows.data();
  svm_parameter parameter{};
  parameter.svm_type = C_SVC;
  parameter.kernel_type = RBF;
  parameter.degree = 3;
  parameter.gamma = options.gamma;
  parameter.coef0 = 0;
  parameter.cache_size = options.cache_megabytes;
  parameter.eps = options.tolerance;
  parameter.C = options.cost;
  parameter.nr_weight = 0;
  parameter.weight_label = nullptr;
  parameter.weight = nullptr;
  parameter.nu = 0.5;
  parameter.p = 0.1;
  parameter.shrinking = options.shrinking ? 1 : 0;
  parameter.probability = 0;
  if (const char* rejected = svm_check_parameter(&problem, &parameter)) {
    return Status(StatusCode::kInternal, std::string("libsvm rejected the problem: ") + rejected);
  }
  trained.model = svm_train(&problem, &parameter);
  const svm_model* model = trained.model;
  if (model == nullptr || model->nr_class != 2 || model->l < 1) {
    return Status(StatusCode::kInternal, "libsvm returned no two-class model with support vectors");
  }
  // libsvm's decision value f = sum sv_coef K - rho predicts label[0] when
  // f > 0; the paper wants C <= 0 on the safe side, so C = -f when label[0]
  // is the safe +1 (the class of the first sample) and C = f otherwise.
  const double sign = model->label[0] == 1 ? -1.0 : 1.0;
  Eigen::MatrixXd support_vectors(model->l, dimension);
  Eigen::VectorXd coefficients(model->l);
  for (int l = 0; l < model->l; ++l) {
    // Dense rows in, dense rows out; the loop still reads by index so that
    // a node libsvm might drop would read as the zero it stands for.
    support_vectors.row(l).setZero();
    for (const svm_node* node = model->SV[l]; node->index != -1; ++node) {
      support_vectors(l, node->index - 1) = node->value;
    }
    coefficients[l] = sign * model->sv_coef[0][l];
  }
  const double intercept = -sign * model->rho[0];
  return SvmConstraint::Create(std::move(support_vectors), std::move(coefficients), intercept, options.gamma);
}

double ArtificialSvmBoundary(double x1) { return -2.5 + 0.75 * std::sin(0.5 * x1); }

int ArtificialSvmLabel(double x1, double x2) { return x2 >= ArtificialSvmBoundary(x1) ? 1 : -1; }

Status ArtificialSvmDatasetOptions::Validate() const {
  if (count < 2 || count > kMaxSvmTrainingSamples) {
    return Status::Invalid("/count", "count must be in [2, " + std::to_string(kMaxSvmTrainingSamples) +
                                         "], got " + std::to_string(count));
  }
  const auto interval = [](const char* lower_name, double lower, const char* upper_name, double upper) {
    if (!std::isfinite(lower)) {
      return Status::Invalid(std::string("/") + lower_name, std::string(lower_name) + " must be finite");
    }
    if (!std::isfinite(upper) || !(upper > lower)) {
      return Status::Invalid(std::string("/") + upper_name,
                             std::string(upper_name) + " must be finite and greater than " + lower_name);
    }
    return Status();
  };
  DRC_RETURN_IF_ERROR(interval("x1_lower", x1_lower, "x1_upper", x1_upper));
  return interval("x2_lower", x2_lower, "x2_upper", x2_upper);
}

StatusOr<SvmDataset> ArtificialSvmDataset(const ArtificialSvmDatasetOptions& options) {
  DRC_RETURN_IF_ERROR(options.Validate());
  std::mt19937_64 engine(options.seed);
  auto uniform = [&engine](double lower, double upper) {
    const double unit = static_cast<double>(engine() >> 11) * 0x1.0p-53;
    return lower + (upper - lower) * unit;
  };
  SvmDataset dataset;
  dataset.samples.resize(options.count, 2);
  dataset.labels.resize(options.count);
  for (int i = 0; i < options.count; ++i) {
    const double x1 = uniform(options.x1_lower, options.x1_upper);
    const double x2 = uniform(options.x2_lower, options.x2_upper);
    dataset.samples(i, 0) = x1;
    dataset.samples(i, 1) = x2;
    dataset.labels[i] = ArtificialSvmLabel(x1, x2);
  }
  return dataset;
}

}  // namespace drc
