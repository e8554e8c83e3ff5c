#include "fuzz/worker_message_contract.h"

#include <cstring>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "fuzz/contract_matchers.h"
#include "operations/worker_message.h"

namespace drc::fuzz {
namespace {

std::string StepJob() {
  operations::WorkerMessage message;
  message.body = {{"op", "controller.step"}, {"revision", 3}};
  message.body["state"] = {{"plan", operations::AppendNumbers(std::vector<double>{1.5, -0.0, 2e-300}, &message.numbers)},
                           {"nominal", operations::AppendNumbers(std::vector<double>{10, 0}, &message.numbers)}};
  message.body["x"] = operations::AppendNumbers(std::vector<double>{9.5, 0.25}, &message.numbers);
  return operations::EncodeWorkerMessage(message);
}

TEST(WorkerMessageContractTest, HoldsForRealMessagesAndEveryTruncation) {
  const std::string payload = StepJob();
  EXPECT_THAT(CheckWorkerMessageContract(payload), HoldsContract());
  for (size_t cut = 0; cut < payload.size(); ++cut) {
    EXPECT_THAT(CheckWorkerMessageContract(payload.substr(0, cut)), HoldsContract()) << cut;
  }
}

TEST(WorkerMessageContractTest, HoldsForReferencesOutOfRangeAndNumbersNotFinite) {
  const double infinity = std::numeric_limits<double>::infinity();
  std::string binary(sizeof infinity, '\0');
  std::memcpy(binary.data(), &infinity, sizeof infinity);
  for (const char* text : {R"({"x": {"offset": 0, "count": 2}})", R"({"x": {"offset": 18446744073709551615, "count": 1}})",
                           R"({"x": {"offset": 1, "count": 18446744073709551615}})", R"({"x": {"offset": -1, "count": 1}})",
                           R"({"x": {"offset": 0, "count": 1}})", R"([{"offset": 0, "count": 0}])", R"(7)"}) {
    EXPECT_THAT(CheckWorkerMessageContract(std::string(text) + '\0' + binary), HoldsContract()) << text;
    EXPECT_THAT(CheckWorkerMessageContract(text), HoldsContract()) << text;
  }
  EXPECT_THAT(CheckWorkerMessageContract(std::string("{}\0abc", 6)), HoldsContract());
  EXPECT_THAT(CheckWorkerMessageContract(""), HoldsContract());
}

}  // namespace
}  // namespace drc::fuzz
