// examples/solve.json through the operations layer (decode, solve, encode)
// with each backend named in its options: the SQP's and Ipopt's replies
// agree, each the other's independent check, and each names its backend.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "operations/drc_service.h"
#include "operations/json_operations.h"

namespace drc::operations {
namespace {

nlohmann::json SolveExample() {
  std::ifstream file(DRC_SOURCE_DIR "/examples/solve.json");
  EXPECT_TRUE(file.good());
  return nlohmann::json::parse(std::string(std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>()));
}

/// The example's request with options.solver = `solver` (never "auto", whose
/// Ipopt fallback would hide an SQP failure) and the tolerance 1e-10.
nlohmann::json SolvedWith(DrcService& service, const std::string& solver) {
  nlohmann::json request = SolveExample();
  request["options"]["solver"] = solver;
  request["options"]["tolerance"] = 1e-10;
  StatusOr<nlohmann::json> reply = RunJsonOperation(service, "solve", request);
  EXPECT_TRUE(reply.ok()) << reply.status().ToString();
  return reply.ok() ? *reply : nlohmann::json();
}

TEST(SolveExampleOnBothBackends, RepliesAgreeAndNameTheirBackend) {
  DrcService service;
  const nlohmann::json sqp = SolvedWith(service, "sqp");
  const nlohmann::json ipopt = SolvedWith(service, "ipopt");
  ASSERT_TRUE(sqp.is_object() && ipopt.is_object());
  EXPECT_EQ(sqp.at("status"), "optimal") << sqp.dump();
  EXPECT_EQ(ipopt.at("status"), "optimal") << ipopt.dump();
  EXPECT_EQ(sqp.at("solver"), "sqp");
  EXPECT_EQ(ipopt.at("solver"), "ipopt");
  EXPECT_LE(sqp.at("kkt_residual").get<double>(), 1e-10);
  EXPECT_LE(ipopt.at("kkt_residual").get<double>(), 1e-10);
  const double objective = ipopt.at("objective").get<double>();
  EXPECT_NEAR(sqp.at("objective").get<double>(), objective, 1e-6 * std::max(1.0, std::abs(objective)));
  ASSERT_EQ(sqp.at("x").size(), 2u);
  ASSERT_EQ(ipopt.at("x").size(), 2u);
  std::printf("solve.json: objective %.12f; |sqp - ipopt| %.2e in objective, %.2e and %.2e in x\n", objective,
              std::abs(sqp.at("objective").get<double>() - objective),
              std::abs(sqp.at("x")[0].get<double>() - ipopt.at("x")[0].get<double>()),
              std::abs(sqp.at("x")[1].get<double>() - ipopt.at("x")[1].get<double>()));
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_NEAR(sqp.at("x")[i].get<double>(), ipopt.at("x")[i].get<double>(), 1e-6) << "x" << i + 1;
  }
  // The robust constraint is reported the same way: its value at x (the
  // reports are computed by one evaluator, so only x can make them differ).
  ASSERT_EQ(sqp.at("constraints").size(), 1u);
  EXPECT_NEAR(sqp.at("constraints")[0].at("robust_value").get<double>(),
              ipopt.at("constraints")[0].at("robust_value").get<double>(), 1e-6);
}

}  // namespace
}  // namespace drc::operations
