#include "fuzz/idl_codec_contract.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

namespace drc::fuzz {
namespace {

using namespace api::dds;

TEST(IdlCodecContractTest, HoldsForMeasurementsAcceptedAndRefused) {
  StateMeasurementValues measurement;
  measurement.controller_id = "c-1";
  measurement.seq = 3;
  measurement.x = {1.0, -2.0};
  EXPECT_EQ(CheckIdlCodecContract(IdlInput(measurement)), std::nullopt);
  measurement.x[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(CheckIdlCodecContract(IdlInput(measurement)), std::nullopt);
  measurement.x.clear();
  EXPECT_EQ(CheckIdlCodecContract(IdlInput(measurement)), std::nullopt);
  measurement.controller_id.clear();
  EXPECT_EQ(CheckIdlCodecContract(IdlInput(measurement)), std::nullopt);
}

TEST(IdlCodecContractTest, HoldsForTighteningRequestsAcceptedAndRefused) {
  TightenRequestValues request;
  request.client_id = "client";
  request.request_id = 9;
  request.constraint_kind = "linear";
  request.linear_a = {0, 1};
  request.linear_b = 3;
  request.state_dimension = 2;
  request.uncertainty_dimension = 2;
  request.scenarios = {0.1, 0.2, -0.1, 0.3};
  request.method = "kernel";
  request.epsilon = 0.1;
  request.points = {0, 0};
  EXPECT_EQ(CheckIdlCodecContract(IdlInput(request)), std::nullopt);
  request.scenarios.pop_back();  // not a multiple of m
  EXPECT_EQ(CheckIdlCodecContract(IdlInput(request)), std::nullopt);
  request.constraint_kind = "svm";
  EXPECT_EQ(CheckIdlCodecContract(IdlInput(request)), std::nullopt);
}

TEST(IdlCodecContractTest, HoldsForAnswersWithAnyNumbers) {
  ControlActionValues action;
  action.controller_id = "c-1";
  action.u = {std::numeric_limits<double>::infinity(), -0.0};
  action.status = "optimal";
  action.iterations = 4000000000u;
  EXPECT_EQ(CheckIdlCodecContract(IdlInput(action)), std::nullopt);
  TightenReplyValues reply;
  reply.client_id = "client";
  reply.robust_values = {std::numeric_limits<double>::quiet_NaN()};
  reply.satisfied = {true, false};
  reply.has_linear = true;
  EXPECT_EQ(CheckIdlCodecContract(IdlInput(reply)), std::nullopt);
}

TEST(IdlCodecContractTest, HoldsForShortAndEmptyInputs) {
  for (int kind = 0; kind < 8; ++kind) {
    EXPECT_EQ(CheckIdlCodecContract(std::string(1, static_cast<char>(kind))), std::nullopt);
  }
  EXPECT_EQ(CheckIdlCodecContract(""), std::nullopt);
}

}  // namespace
}  // namespace drc::fuzz
