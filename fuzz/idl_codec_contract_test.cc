#include "fuzz/idl_codec_contract.h"

#include <cmath>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "fuzz/contract_matchers.h"

namespace drc::fuzz {
namespace {

using namespace api::dds;

TEST(IdlCodecContractTest, HoldsForMeasurementsAcceptedAndRefused) {
  StateMeasurementValues measurement;
  measurement.controller_id = "c-1";
  measurement.seq = 3;
  measurement.x = {1.0, -2.0};
  EXPECT_THAT(CheckIdlCodecContract(IdlInput(measurement)), HoldsContract());
  measurement.x[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(CheckIdlCodecContract(IdlInput(measurement)), HoldsContract());
  measurement.x.clear();
  EXPECT_THAT(CheckIdlCodecContract(IdlInput(measurement)), HoldsContract());
  measurement.controller_id.clear();
  EXPECT_THAT(CheckIdlCodecContract(IdlInput(measurement)), HoldsContract());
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
  EXPECT_THAT(CheckIdlCodecContract(IdlInput(request)), HoldsContract());
  request.scenarios.pop_back();  // not a multiple of m
  EXPECT_THAT(CheckIdlCodecContract(IdlInput(request)), HoldsContract());
  request.constraint_kind = "svm";
  EXPECT_THAT(CheckIdlCodecContract(IdlInput(request)), HoldsContract());
}

TEST(IdlCodecContractTest, HoldsForAnswersWithAnyNumbers) {
  ControlActionValues action;
  action.controller_id = "c-1";
  action.u = {std::numeric_limits<double>::infinity(), -0.0};
  action.status = "optimal";
  action.iterations = 4000000000u;
  action.solver = "ipopt";
  action.kkt_residual = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THAT(CheckIdlCodecContract(IdlInput(action)), HoldsContract());
  TightenReplyValues reply;
  reply.client_id = "client";
  reply.robust_values = {std::numeric_limits<double>::quiet_NaN()};
  reply.satisfied = {true, false};
  reply.has_linear = true;
  EXPECT_THAT(CheckIdlCodecContract(IdlInput(reply)), HoldsContract());
}

TEST(IdlCodecContractTest, HoldsForShortAndEmptyInputs) {
  for (int kind = 0; kind < 8; ++kind) {
    EXPECT_THAT(CheckIdlCodecContract(std::string(1, static_cast<char>(kind))), HoldsContract());
  }
  EXPECT_THAT(CheckIdlCodecContract(""), HoldsContract());
}

}  // namespace
}  // namespace drc::fuzz
