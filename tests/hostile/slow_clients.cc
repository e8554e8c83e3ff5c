// slow_clients: a slow-client (slowloris) attack, for
// tests/soak_test.sh. Opens CONNECTIONS sockets to 127.0.0.1:PORT, spread
// over the source addresses 127.0.0.2 .. 127.0.0.(1 + ADDRESSES) (so that a
// per-address connection limit sees several clients, and the test's own
// probes from 127.0.0.1 are a client of their own), sends each the start of
// a request head and then one more byte per connection every second, never
// finishing the head, for SECONDS. A connection the server closes (its
// header deadline) is opened again at the next second, as an attacker
// would, so the pressure lasts. Prints one line:
//   slow clients: opened O of N, closed by the server C, reopened R, bytes sent B
// and exits 0 (1 on bad arguments).
//
//   slow_clients PORT CONNECTIONS SECONDS [ADDRESSES]   (ADDRESSES default 8)
#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

namespace {

// A non-blocking socket from 127.0.0.(2 + index % addresses) to 127.0.0.1:port, -1 on failure.
int OpenFrom(int index, int addresses, int port) {
  const int fd = socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  sockaddr_in local{};
  local.sin_family = AF_INET;
  local.sin_addr.s_addr = htonl(INADDR_LOOPBACK + 1 + static_cast<uint32_t>(index % addresses));
  sockaddr_in remote{};
  remote.sin_family = AF_INET;
  remote.sin_port = htons(static_cast<uint16_t>(port));
  remote.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  timeval timeout{2, 0};
  setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof(timeout));
  if (bind(fd, reinterpret_cast<const sockaddr*>(&local), sizeof(local)) != 0 ||
      connect(fd, reinterpret_cast<const sockaddr*>(&remote), sizeof(remote)) != 0) {
    close(fd);
    return -1;
  }
  return fd;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: slow_clients PORT CONNECTIONS SECONDS [ADDRESSES]\n");
    return 1;
  }
  const int port = std::atoi(argv[1]);
  const int connections = std::atoi(argv[2]);
  const int seconds = std::atoi(argv[3]);
  const int addresses = argc > 4 ? std::atoi(argv[4]) : 8;
  if (port <= 0 || connections <= 0 || seconds <= 0 || addresses <= 0 || addresses > 250) {
    std::fprintf(stderr, "slow_clients: bad arguments\n");
    return 1;
  }
  signal(SIGPIPE, SIG_IGN);  // a closed connection is counted, not fatal

  const std::string head = "GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ";
  long long bytes = 0;
  auto open_one = [&](int index) {
    const int fd = OpenFrom(index, addresses, port);
    if (fd < 0) return -1;
    const ssize_t sent = send(fd, head.data(), head.size(), MSG_NOSIGNAL);
    if (sent > 0) bytes += sent;
    return fd;
  };
  std::vector<int> sockets(static_cast<size_t>(connections), -1);
  int opened = 0;
  for (int i = 0; i < connections; ++i) {
    sockets[static_cast<size_t>(i)] = open_one(i);
    if (sockets[static_cast<size_t>(i)] >= 0) ++opened;
  }
  int closed = 0;
  int reopened = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  while (std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::seconds(1));
    for (int i = 0; i < connections; ++i) {
      int& fd = sockets[static_cast<size_t>(i)];
      if (fd < 0) {
        fd = open_one(i);
        if (fd >= 0) ++reopened;
        continue;
      }
      if (send(fd, "x", 1, MSG_NOSIGNAL) == 1) {
        ++bytes;
      } else {
        close(fd);
        fd = -1;
        ++closed;
      }
    }
  }
  for (int fd : sockets) {
    if (fd >= 0) close(fd);
  }
  std::printf("slow clients: opened %d of %d, closed by the server %d, reopened %d, bytes sent %lld\n", opened,
              connections, closed, reopened, bytes);
  return 0;
}
