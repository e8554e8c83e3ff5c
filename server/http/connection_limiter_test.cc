#include "server/http/connection_limiter.h"

#include <optional>
#include <vector>

#include <gtest/gtest.h>

namespace drc::http {
namespace {

TEST(ConnectionLimiterTest, PerClientAndTotalLimitsThenTheOverLimitLane) {
  ConnectionLimiter limiter({.max_connections = 3, .max_connections_per_client = 2, .max_over_limit_connections = 1});
  std::vector<ConnectionLimiter::Ticket> tickets;
  tickets.push_back(limiter.Admit("10.0.0.1"));
  tickets.push_back(limiter.Admit("10.0.0.1"));
  EXPECT_EQ(tickets[0].lane(), ConnectionLane::kServed);
  EXPECT_EQ(tickets[1].lane(), ConnectionLane::kServed);
  // The client's third is over its limit; another client still gets in.
  tickets.push_back(limiter.Admit("10.0.0.1"));
  EXPECT_EQ(tickets[2].lane(), ConnectionLane::kOverLimit);
  tickets.push_back(limiter.Admit("10.0.0.2"));
  EXPECT_EQ(tickets[3].lane(), ConnectionLane::kServed);
  EXPECT_EQ(limiter.served_connections(), 3u);
  EXPECT_EQ(limiter.over_limit_connections(), 1u);
  // The total is reached and the over-limit lane is full.
  tickets.push_back(limiter.Admit("10.0.0.3"));
  EXPECT_EQ(tickets[4].lane(), ConnectionLane::kFlood);
  EXPECT_EQ(tickets[4].client_address(), "10.0.0.3");
}

TEST(ConnectionLimiterTest, TicketsGiveTheirCountBack) {
  ConnectionLimiter limiter({.max_connections = 2, .max_connections_per_client = 1, .max_over_limit_connections = 1});
  {
    ConnectionLimiter::Ticket first = limiter.Admit("a");
    ConnectionLimiter::Ticket moved = std::move(first);  // counts once
    EXPECT_EQ(limiter.served_connections(), 1u);
    ConnectionLimiter::Ticket over = limiter.Admit("a");
    EXPECT_EQ(over.lane(), ConnectionLane::kOverLimit);
    EXPECT_EQ(limiter.Admit("a").lane(), ConnectionLane::kFlood);  // released at once
  }
  EXPECT_EQ(limiter.served_connections(), 0u);
  EXPECT_EQ(limiter.over_limit_connections(), 0u);
  EXPECT_EQ(limiter.Admit("a").lane(), ConnectionLane::kServed);
}

TEST(ConnectionLimiterTest, ZeroLimitsAreReadAsOne) {
  ConnectionLimiter limiter({.max_connections = 0, .max_connections_per_client = 0, .max_over_limit_connections = 0});
  ConnectionLimiter::Ticket first = limiter.Admit("");
  EXPECT_EQ(first.lane(), ConnectionLane::kServed);
  ConnectionLimiter::Ticket second = limiter.Admit("other");
  EXPECT_EQ(second.lane(), ConnectionLane::kOverLimit);
}

}  // namespace
}  // namespace drc::http
