#include "server/daemon/service_notifier.h"

#include <poll.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace drc::daemon {
namespace {

// Sets NOTIFY_SOCKET to `value` (nullopt: unsets it) for one test and
// restores what it was, so no other test of the binary sees the fake.
class ScopedNotifySocket {
 public:
  explicit ScopedNotifySocket(const std::optional<std::string>& value) {
    if (const char* previous = std::getenv("NOTIFY_SOCKET"); previous != nullptr) previous_ = previous;
    Set(value);
  }
  ~ScopedNotifySocket() { Set(previous_); }
  ScopedNotifySocket(const ScopedNotifySocket&) = delete;
  ScopedNotifySocket& operator=(const ScopedNotifySocket&) = delete;

 private:
  static void Set(const std::optional<std::string>& value) {
    const int result = value ? ::setenv("NOTIFY_SOCKET", value->c_str(), 1) : ::unsetenv("NOTIFY_SOCKET");
    EXPECT_EQ(result, 0) << std::strerror(errno);
  }
  std::optional<std::string> previous_;
};

// What systemd listens on: a unix datagram socket, here bound in a fresh
// directory of the test temp dir (removed with the object).
class FakeServiceManager {
 public:
  FakeServiceManager() = default;
  FakeServiceManager(const FakeServiceManager&) = delete;
  FakeServiceManager& operator=(const FakeServiceManager&) = delete;
  ~FakeServiceManager() {
    if (socket_ >= 0) {
      EXPECT_EQ(::close(socket_), 0) << std::strerror(errno);
    }
    if (bound_) {
      EXPECT_EQ(::unlink(socket_path_.c_str()), 0) << std::strerror(errno);
    }
    if (!directory_.empty()) {
      EXPECT_EQ(::rmdir(directory_.c_str()), 0) << std::strerror(errno);
    }
  }

  // Makes the directory and binds the socket; false (with the failure
  // recorded) when it cannot.
  bool Bind() {
    std::string pattern = ::testing::TempDir() + "/drcd-notify-XXXXXX";
    std::vector<char> buffer(pattern.begin(), pattern.end());
    buffer.push_back('\0');
    if (::mkdtemp(buffer.data()) == nullptr) return Failed("mkdtemp " + pattern);
    directory_ = buffer.data();
    socket_path_ = directory_ + "/notify";
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    if (socket_path_.size() >= sizeof address.sun_path) {
      ADD_FAILURE() << "the socket path is longer than sun_path allows (set TEST_TMPDIR shorter): " << socket_path_;
      return false;
    }
    std::memcpy(address.sun_path, socket_path_.c_str(), socket_path_.size() + 1);
    socket_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    if (socket_ < 0) return Failed("socket");
    if (::bind(socket_, reinterpret_cast<const sockaddr*>(&address), sizeof address) != 0) return Failed("bind");
    bound_ = true;
    return true;
  }

  const std::string& socket_path() const { return socket_path_; }
  const std::string& directory() const { return directory_; }

  // The next datagram, waiting at most `timeout_ms`; nullopt when none came.
  std::optional<std::string> Receive(int timeout_ms) {
    pollfd ready{socket_, POLLIN, 0};
    const int polled = ::poll(&ready, 1, timeout_ms);
    if (polled < 0) ADD_FAILURE() << "poll: " << std::strerror(errno);
    if (polled <= 0) return std::nullopt;
    char datagram[4096];
    const ssize_t received = ::recv(socket_, datagram, sizeof datagram, MSG_DONTWAIT);
    if (received < 0) {
      ADD_FAILURE() << "recv: " << std::strerror(errno);
      return std::nullopt;
    }
    return std::string(datagram, static_cast<size_t>(received));
  }

 private:
  bool Failed(const std::string& what) {
    ADD_FAILURE() << what << ": " << std::strerror(errno);
    return false;
  }

  std::string directory_;
  std::string socket_path_;
  int socket_ = -1;
  bool bound_ = false;
};

constexpr int kWaitMs = 5000;  // sd_notify has sent when it returns: the wait is for a slow machine only

TEST(ServiceNotifier, ReadyIsOneDatagramOfExactlyReadyAndTheStatus) {
  FakeServiceManager manager;
  ASSERT_TRUE(manager.Bind());
  ScopedNotifySocket notify_socket(manager.socket_path());

  const StatusOr<NotifyOutcome> outcome =
      NotifyServiceManager(ReadyNotification("listening on 127.0.0.1:8080, 2 workers"));
  ASSERT_TRUE(outcome.ok()) << outcome.status().ToString();
  EXPECT_EQ(*outcome, NotifyOutcome::kSent);
  EXPECT_EQ(manager.Receive(kWaitMs), "READY=1\nSTATUS=listening on 127.0.0.1:8080, 2 workers");
  EXPECT_EQ(manager.Receive(0), std::nullopt) << "one notification, one datagram";
}

TEST(ServiceNotifier, StoppingFollowsReadyOnTheSameSocket) {
  FakeServiceManager manager;
  ASSERT_TRUE(manager.Bind());
  ScopedNotifySocket notify_socket(manager.socket_path());

  NotifyServiceManagerOrLog(ReadyNotification("listening"), [](const std::string& line) { ADD_FAILURE() << line; });
  ASSERT_NE(std::getenv("NOTIFY_SOCKET"), nullptr) << "NOTIFY_SOCKET must stay set for STOPPING=1";
  NotifyServiceManagerOrLog(StoppingNotification("SIGTERM: shutting down"),
                            [](const std::string& line) { ADD_FAILURE() << line; });
  EXPECT_EQ(manager.Receive(kWaitMs), "READY=1\nSTATUS=listening");
  EXPECT_EQ(manager.Receive(kWaitMs), "STOPPING=1\nSTATUS=SIGTERM: shutting down");
}

TEST(ServiceNotifier, WithoutNotifySocketNothingIsSentAndNothingFails) {
  ScopedNotifySocket notify_socket(std::nullopt);

  const StatusOr<NotifyOutcome> outcome = NotifyServiceManager(ReadyNotification("listening"));
  ASSERT_TRUE(outcome.ok()) << outcome.status().ToString();
  EXPECT_EQ(*outcome, NotifyOutcome::kNoServiceManager);
  std::vector<std::string> logged;
  NotifyServiceManagerOrLog(StoppingNotification("SIGINT"), [&logged](const std::string& line) { logged.push_back(line); });
  EXPECT_EQ(logged, std::vector<std::string>{}) << "no NOTIFY_SOCKET is not a failure";
}

TEST(ServiceNotifier, ASocketThatIsNotThereIsAnErrorLoggedNotThrownOrFatal) {
  FakeServiceManager manager;
  ASSERT_TRUE(manager.Bind());  // for its directory only
  const std::string absent = manager.directory() + "/absent";
  ScopedNotifySocket notify_socket(absent);

  const StatusOr<NotifyOutcome> outcome = NotifyServiceManager(ReadyNotification("listening"));
  ASSERT_FALSE(outcome.ok());
  EXPECT_EQ(outcome.status().code(), StatusCode::kUnavailable);
  EXPECT_NE(outcome.status().message().find("NOTIFY_SOCKET=" + absent), std::string::npos) << outcome.status().message();
  EXPECT_NE(outcome.status().message().find("No such file or directory"), std::string::npos)
      << outcome.status().message();

  std::vector<std::string> logged;
  NotifyServiceManagerOrLog(ReadyNotification("listening"), [&logged](const std::string& line) { logged.push_back(line); });
  ASSERT_EQ(logged.size(), 1u);
  EXPECT_EQ(logged[0].rfind("drcd: cannot tell the service manager READY=1: ", 0), 0u) << logged[0];
  EXPECT_EQ(manager.Receive(0), std::nullopt) << "nothing reached the socket that is there";
}

TEST(ServiceNotifier, ANewlineInTheStatusCannotStartAnotherAssignment) {
  EXPECT_EQ(ReadyNotification("first\nREADY=0"), "READY=1\nSTATUS=first READY=0");
  EXPECT_EQ(StoppingNotification("a\n\nb"), "STOPPING=1\nSTATUS=a  b");
}

}  // namespace
}  // namespace drc::daemon
