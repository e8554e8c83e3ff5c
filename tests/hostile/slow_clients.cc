// slow_clients: the slow-client attack of issue 10 item 10, for
// tests/soak_test.sh. Opens CONNECTIONS sockets to 127.0.0.1:PORT, spread
// over the source addresses 127.0.0.2 .. 127.0.0.(1 + ADDRESSES) (so that a
// per-address connection limit sees several clients, and the test's own
// probes from 127.0.0.1 are a client of their own), sends each the start of
// a request head and then one more byte per connection every second, never
// finishing the head, for SECONDS. Prints one line:
//   slow clients: opened O of N, closed by the server C, bytes sent B
// and exits 0 (1 on bad arguments). A connection the server refuses or
// closes is not reopened: what matters is that the server stays responsive.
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
  std::vector<int> sockets;
  long long bytes = 0;
  for (int i = 0; i < connections; ++i) {
    const int fd = OpenFrom(i, addresses, port);
    if (fd < 0) continue;
    const ssize_t sent = send(fd, head.data(), head.size(), MSG_NOSIGNAL);
    if (sent > 0) bytes += sent;
    sockets.push_back(fd);
  }
  const int opened = static_cast<int>(sockets.size());
  int closed = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
  while (std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::seconds(1));
    for (int& fd : sockets) {
      if (fd < 0) continue;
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
  std::printf("slow clients: opened %d of %d, closed by the server %d, bytes sent %lld\n", opened, connections,
              closed, bytes);
  return 0;
}
