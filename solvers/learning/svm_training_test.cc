#include "solvers/learning/svm_training.h"

#include <libsvm/svm.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace drc {
namespace {

using ::testing::HasSubstr;

void Quiet(const char*) {}

// A libsvm model trained here, independently of TrainSvmConstraint, with
// the same parameters; it owns the node arrays its SVs point into.
class ReferenceModel {
 public:
  ReferenceModel(const Eigen::MatrixXd& samples, const Eigen::VectorXi& labels, const SvmTrainingOptions& options) {
    const int count = static_cast<int>(samples.rows()), dimension = static_cast<int>(samples.cols());
    nodes_.resize(static_cast<size_t>(count * (dimension + 1)));
    for (int i = 0; i < count; ++i) {
      for (int k = 0; k < dimension; ++k) nodes_[static_cast<size_t>(i * (dimension + 1) + k)] = {k + 1, samples(i, k)};
      nodes_[static_cast<size_t>(i * (dimension + 1) + dimension)] = {-1, 0};
      rows_.push_back(&nodes_[static_cast<size_t>(i * (dimension + 1))]);
      targets_.push_back(labels[i]);
    }
    problem_.l = count;
    problem_.y = targets_.data();
    problem_.x = rows_.data();
    svm_parameter parameter{};
    parameter.svm_type = C_SVC;
    parameter.kernel_type = RBF;
    parameter.gamma = options.gamma;
    parameter.C = options.cost;
    parameter.eps = options.tolerance;
    parameter.cache_size = options.cache_megabytes;
    parameter.shrinking = options.shrinking;
    svm_set_print_string_function(&Quiet);
    model_ = svm_train(&problem_, &parameter);
  }
  ~ReferenceModel() { svm_free_and_destroy_model(&model_); }

  // libsvm's own decision value sum sv_coef K - rho at `point`, signed the
  // paper's way: negative where libsvm predicts the safe label +1.
  double SignedDecision(const Eigen::VectorXd& point) const {
    std::vector<svm_node> query;
    for (Eigen::Index k = 0; k < point.size(); ++k) query.push_back({static_cast<int>(k) + 1, point[k]});
    query.push_back({-1, 0});
    double decision = 0;
    const double predicted = svm_predict_values(model_, query.data(), &decision);
    // The sign convention: libsvm predicts label[0] exactly when decision > 0.
    EXPECT_EQ(predicted, decision > 0 ? model_->label[0] : model_->label[1]);
    return model_->label[0] == 1 ? -decision : decision;
  }
  int support_vector_count() const { return model_->l; }

 private:
  std::vector<svm_node> nodes_;
  std::vector<svm_node*> rows_;
  std::vector<double> targets_;
  svm_problem problem_{};
  svm_model* model_ = nullptr;
};

SvmDataset Dataset(int count, std::uint64_t seed) {
  ArtificialSvmDatasetOptions options;
  options.count = count;
  options.seed = seed;
  StatusOr<SvmDataset> dataset = ArtificialSvmDataset(options);
  EXPECT_TRUE(dataset.ok()) << dataset.status().ToString();
  return *dataset;
}

// Moves the first sample with `label` to row 0, which decides libsvm's
// label[0] and so the sign the conversion must apply.
SvmDataset FirstLabeled(SvmDataset dataset, int label) {
  for (Eigen::Index i = 0; i < dataset.labels.size(); ++i) {
    if (dataset.labels[i] == label) {
      dataset.samples.row(0).swap(dataset.samples.row(i));
      std::swap(dataset.labels[0], dataset.labels[i]);
      break;
    }
  }
  return dataset;
}

double Accuracy(const SvmConstraint& constraint, const SvmDataset& dataset) {
  int correct = 0;
  const Eigen::Vector2d no_error = Eigen::Vector2d::Zero();
  for (Eigen::Index i = 0; i < dataset.samples.rows(); ++i) {
    const bool predicted_safe = constraint.Eval(Eigen::VectorXd(dataset.samples.row(i).transpose()), no_error) <= 0;
    correct += predicted_safe == (dataset.labels[i] == 1);
  }
  return static_cast<double>(correct) / static_cast<double>(dataset.samples.rows());
}

TEST(SvmTraining, ValueEqualsLibsvmDecisionForEitherFirstLabel) {
  for (int first_label : {1, -1}) {
    const SvmDataset dataset = FirstLabeled(Dataset(150, 7), first_label);
    ASSERT_EQ(dataset.labels[0], first_label);
    const SvmTrainingOptions options;
    StatusOr<std::unique_ptr<SvmConstraint>> trained = TrainSvmConstraint(dataset.samples, dataset.labels, options);
    ASSERT_TRUE(trained.ok()) << trained.status().ToString();
    const ReferenceModel reference(dataset.samples, dataset.labels, options);
    EXPECT_EQ((*trained)->support_vectors().rows(), reference.support_vector_count());
    EXPECT_EQ((*trained)->gamma(), options.gamma);
    std::mt19937_64 engine(11);
    std::uniform_real_distribution<double> x1(-4, 14), x2(-7, 4), error(-0.5, 0.5);
    for (int trial = 0; trial < 200; ++trial) {
      const Eigen::Vector2d x(x1(engine), x2(engine)), xi(error(engine), error(engine));
      const double expected = reference.SignedDecision(x + xi);
      EXPECT_NEAR((*trained)->Eval(x, xi), expected, 1e-10) << "first label " << first_label;
    }
  }
}

// The true boundary is known, so accuracy measures how well the SVM
// learned it. With 600 uniform samples in the 16 x 17 box (2.2 per unit
// area), the gaps between samples near the boundary are about 0.7 units,
// and the boundary (length about 18 in the box) can only be placed within
// such gaps: a band of width 0.1 on either side holds 2 * 0.1 * 18 / 272 =
// 1.3% of the box. So a correct fit errs on a few percent at most; 97%
// training (the set is separable, C = 10 nearly hard-margin) and 95% on
// fresh points leave room for that band but not for a fit that bends the
// wrong way over a stretch of the boundary.
TEST(SvmTraining, LearnsTheKnownBoundary) {
  const SvmDataset training = Dataset(600, 1);
  const SvmDataset held_out = Dataset(4000, 2);
  StatusOr<std::unique_ptr<SvmConstraint>> trained =
      TrainSvmConstraint(training.samples, training.labels, SvmTrainingOptions{});
  ASSERT_TRUE(trained.ok()) << trained.status().ToString();
  const double training_accuracy = Accuracy(**trained, training);
  const double held_out_accuracy = Accuracy(**trained, held_out);
  RecordProperty("training_accuracy", std::to_string(training_accuracy));
  RecordProperty("held_out_accuracy", std::to_string(held_out_accuracy));
  RecordProperty("support_vectors", std::to_string((*trained)->support_vectors().rows()));
  EXPECT_GE(training_accuracy, 0.97);
  EXPECT_GE(held_out_accuracy, 0.95);
  // Where the closed loop runs (x1 in [1, 10]) the learned zero crossing in
  // x2 lies within 0.5 of the true boundary.
  for (double x1 = 1; x1 <= 10; x1 += 0.5) {
    const double truth = ArtificialSvmBoundary(x1);
    const Eigen::Vector2d no_error = Eigen::Vector2d::Zero();
    EXPECT_LE((*trained)->Eval(Eigen::Vector2d(x1, truth + 0.5), no_error), 0) << x1;
    EXPECT_GT((*trained)->Eval(Eigen::Vector2d(x1, truth - 0.5), no_error), 0) << x1;
  }
}

TEST(SvmTraining, RkhsNormIsTheQuadraticFormOfTheSupportVectors) {
  const SvmDataset dataset = Dataset(120, 3);
  SvmTrainingOptions options;
  options.gamma = 0.8;
  StatusOr<std::unique_ptr<SvmConstraint>> trained = TrainSvmConstraint(dataset.samples, dataset.labels, options);
  ASSERT_TRUE(trained.ok()) << trained.status().ToString();
  const Eigen::MatrixXd& support = (*trained)->support_vectors();
  const Eigen::VectorXd& c = (*trained)->coefficients();
  double quadratic = 0;
  for (Eigen::Index i = 0; i < support.rows(); ++i) {
    for (Eigen::Index j = 0; j < support.rows(); ++j) {
      const double dx = support(i, 0) - support(j, 0), dy = support(i, 1) - support(j, 1);
      quadratic += c[i] * c[j] * std::exp(-0.8 * (dx * dx + dy * dy));
    }
  }
  EXPECT_GT(quadratic, 0);
  EXPECT_NEAR((*trained)->RkhsNorm(), std::sqrt(quadratic), 1e-9 * std::sqrt(quadratic));
  // C-SVC's dual: 0 <= alpha <= cost, so every |c_l| is at most the cost.
  EXPECT_LE(c.cwiseAbs().maxCoeff(), options.cost * (1 + 1e-12));
}

TEST(SvmTraining, PrintsNothing) {
  // Restore libsvm's default printing to stdout first, so the test fails if
  // TrainSvmConstraint does not silence it itself.
  svm_set_print_string_function(nullptr);
  const SvmDataset dataset = Dataset(100, 5);
  testing::internal::CaptureStdout();
  StatusOr<std::unique_ptr<SvmConstraint>> trained =
      TrainSvmConstraint(dataset.samples, dataset.labels, SvmTrainingOptions{});
  const std::string printed = testing::internal::GetCapturedStdout();
  EXPECT_TRUE(trained.ok());
  EXPECT_EQ(printed, "");
}

TEST(SvmTraining, InvalidInputsNameTheirField) {
  const SvmDataset dataset = Dataset(20, 9);
  const SvmTrainingOptions options;
  auto field_of = [](const StatusOr<std::unique_ptr<SvmConstraint>>& result) {
    EXPECT_FALSE(result.ok());
    return result.ok() ? std::string("<ok>") : result.status().field();
  };
  EXPECT_EQ(field_of(TrainSvmConstraint(Eigen::MatrixXd(0, 2), Eigen::VectorXi(0), options)), "/samples");
  EXPECT_EQ(field_of(TrainSvmConstraint(Eigen::MatrixXd(20, 0), dataset.labels, options)), "/samples");
  Eigen::MatrixXd not_finite = dataset.samples;
  not_finite(4, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(field_of(TrainSvmConstraint(not_finite, dataset.labels, options)), "/samples/4/1");
  not_finite(4, 1) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(field_of(TrainSvmConstraint(not_finite, dataset.labels, options)), "/samples/4/1");
  EXPECT_EQ(field_of(TrainSvmConstraint(dataset.samples, dataset.labels.head(19), options)), "/labels");
  Eigen::VectorXi zero_label = dataset.labels;
  zero_label[6] = 0;
  EXPECT_EQ(field_of(TrainSvmConstraint(dataset.samples, zero_label, options)), "/labels/6");
  zero_label[6] = 2;
  EXPECT_EQ(field_of(TrainSvmConstraint(dataset.samples, zero_label, options)), "/labels/6");
  const StatusOr<std::unique_ptr<SvmConstraint>> one_class =
      TrainSvmConstraint(dataset.samples, Eigen::VectorXi::Ones(20), options);
  EXPECT_EQ(field_of(one_class), "/labels");
  EXPECT_THAT(one_class.status().message(), HasSubstr("both labels"));
  EXPECT_EQ(one_class.status().code(), StatusCode::kInvalidArgument);

  struct OptionCase {
    void (*spoil)(SvmTrainingOptions*);
    const char* field;
  };
  const OptionCase cases[] = {
      {[](SvmTrainingOptions* o) { o->gamma = 0; }, "/options/gamma"},
      {[](SvmTrainingOptions* o) { o->gamma = std::numeric_limits<double>::infinity(); }, "/options/gamma"},
      {[](SvmTrainingOptions* o) { o->cost = -1; }, "/options/cost"},
      {[](SvmTrainingOptions* o) { o->tolerance = std::numeric_limits<double>::quiet_NaN(); }, "/options/tolerance"},
      {[](SvmTrainingOptions* o) { o->cache_megabytes = 0; }, "/options/cache_megabytes"},
  };
  for (const OptionCase& option_case : cases) {
    SvmTrainingOptions spoiled;
    option_case.spoil(&spoiled);
    const Status valid = spoiled.Validate();
    EXPECT_FALSE(valid.ok());
    EXPECT_EQ(valid.field(), std::string(option_case.field).substr(8));
    EXPECT_THAT(valid.message(), HasSubstr(std::string(option_case.field).substr(9)));
    EXPECT_EQ(field_of(TrainSvmConstraint(dataset.samples, dataset.labels, spoiled)), option_case.field);
  }
  EXPECT_TRUE(options.Validate().ok());
}

TEST(SvmTraining, TooManySamplesIsResourceExhausted) {
  const Eigen::MatrixXd samples = Eigen::MatrixXd::Zero(kMaxSvmTrainingSamples + 1, 1);
  Eigen::VectorXi labels = Eigen::VectorXi::Ones(kMaxSvmTrainingSamples + 1);
  labels[0] = -1;
  const StatusOr<std::unique_ptr<SvmConstraint>> result = TrainSvmConstraint(samples, labels, SvmTrainingOptions{});
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.status().code(), StatusCode::kResourceExhausted);
  EXPECT_EQ(result.status().field(), "/samples");
}

TEST(ArtificialSvmDataset, IsSeededUniformInTheBoxAndLabeledByTheBoundary) {
  ArtificialSvmDatasetOptions options;
  options.count = 500;
  const SvmDataset first = *ArtificialSvmDataset(options);
  const SvmDataset again = *ArtificialSvmDataset(options);
  EXPECT_EQ(first.samples, again.samples);
  EXPECT_EQ(first.labels, again.labels);
  options.seed = 2;
  EXPECT_NE(ArtificialSvmDataset(options)->samples, first.samples);

  // The engine's first draws, scaled by hand: the documented recipe.
  std::mt19937_64 engine(1);
  const double u1 = static_cast<double>(engine() >> 11) / 9007199254740992.0;
  const double u2 = static_cast<double>(engine() >> 11) / 9007199254740992.0;
  EXPECT_DOUBLE_EQ(first.samples(0, 0), -3 + 16 * u1);
  EXPECT_DOUBLE_EQ(first.samples(0, 1), -14 + 17 * u2);

  int safe = 0;
  for (Eigen::Index i = 0; i < first.samples.rows(); ++i) {
    const double x1 = first.samples(i, 0), x2 = first.samples(i, 1);
    EXPECT_GE(x1, -3);
    EXPECT_LT(x1, 13);
    EXPECT_GE(x2, -14);
    EXPECT_LT(x2, 3);
    EXPECT_EQ(first.labels[i], x2 >= -2.5 + 0.75 * std::sin(0.5 * x1) ? 1 : -1);
    safe += first.labels[i] == 1;
  }
  // The safe side is about 5.5 / 17 of the box (162 of 500 expected, standard
  // deviation 10): both classes are well represented.
  EXPECT_GT(safe, 120);
  EXPECT_LT(safe, 210);
}

TEST(ArtificialSvmDataset, InvalidOptionsNameTheirField) {
  struct Case {
    void (*spoil)(ArtificialSvmDatasetOptions*);
    const char* field;
  };
  const Case cases[] = {
      {[](ArtificialSvmDatasetOptions* o) { o->count = 1; }, "/count"},
      {[](ArtificialSvmDatasetOptions* o) { o->count = kMaxSvmTrainingSamples + 1; }, "/count"},
      {[](ArtificialSvmDatasetOptions* o) { o->x1_lower = std::numeric_limits<double>::quiet_NaN(); }, "/x1_lower"},
      {[](ArtificialSvmDatasetOptions* o) { o->x1_upper = -3; }, "/x1_upper"},
      {[](ArtificialSvmDatasetOptions* o) { o->x2_upper = std::numeric_limits<double>::infinity(); }, "/x2_upper"},
  };
  for (const Case& spoiled_case : cases) {
    ArtificialSvmDatasetOptions options;
    spoiled_case.spoil(&options);
    EXPECT_EQ(options.Validate().field(), spoiled_case.field);
    const StatusOr<SvmDataset> dataset = ArtificialSvmDataset(options);
    ASSERT_FALSE(dataset.ok());
    EXPECT_EQ(dataset.status().field(), spoiled_case.field);
  }
  EXPECT_TRUE(ArtificialSvmDatasetOptions{}.Validate().ok());
}

}  // namespace
}  // namespace drc
