#include "server/http/connection_limiter.h"

#include <algorithm>
#include <utility>

namespace drc::http {

ConnectionLimiter::Ticket::Ticket(Ticket&& other) noexcept
    : limiter_(std::exchange(other.limiter_, nullptr)),
      client_address_(std::move(other.client_address_)),
      lane_(other.lane_) {}

ConnectionLimiter::Ticket::~Ticket() {
  if (limiter_ != nullptr) limiter_->Release(client_address_, lane_);
}

ConnectionLimiter::ConnectionLimiter(ConnectionLimits limits)
    : limits_{std::max<size_t>(1, limits.max_connections), std::max<size_t>(1, limits.max_connections_per_client),
              std::max<size_t>(1, limits.max_over_limit_connections)} {}

ConnectionLimiter::Ticket ConnectionLimiter::Admit(const std::string& client_address) {
  std::lock_guard lock(mutex_);
  auto found = served_per_client_.find(client_address);
  const size_t client_count = found == served_per_client_.end() ? 0 : found->second;
  if (served_ < limits_.max_connections && client_count < limits_.max_connections_per_client) {
    ++served_;
    ++served_per_client_[client_address];
    return Ticket(this, client_address, ConnectionLane::kServed);
  }
  if (over_limit_ < limits_.max_over_limit_connections) {
    ++over_limit_;
    return Ticket(this, client_address, ConnectionLane::kOverLimit);
  }
  return Ticket(this, client_address, ConnectionLane::kFlood);
}

void ConnectionLimiter::Release(const std::string& client_address, ConnectionLane lane) {
  std::lock_guard lock(mutex_);
  if (lane == ConnectionLane::kServed) {
    --served_;
    auto found = served_per_client_.find(client_address);
    if (found != served_per_client_.end() && --found->second == 0) served_per_client_.erase(found);
  } else if (lane == ConnectionLane::kOverLimit) {
    --over_limit_;
  }
}

size_t ConnectionLimiter::served_connections() const {
  std::lock_guard lock(mutex_);
  return served_;
}

size_t ConnectionLimiter::over_limit_connections() const {
  std::lock_guard lock(mutex_);
  return over_limit_;
}

}  // namespace drc::http
