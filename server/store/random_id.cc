#include "server/store/random_id.h"

#include <sys/random.h>

#include <cerrno>
#include <cstring>

namespace drc::store {

StatusOr<std::string> RandomHexId() {
  unsigned char bytes[kIdHexDigits / 2];
  std::size_t filled = 0;
  while (filled < sizeof bytes) {
    const ssize_t got = getrandom(bytes + filled, sizeof bytes - filled, 0);
    if (got < 0) {
      if (errno == EINTR) continue;
      return Status(StatusCode::kInternal, std::string("getrandom failed: ") + std::strerror(errno));
    }
    filled += static_cast<std::size_t>(got);
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string id(kIdHexDigits, '0');
  for (std::size_t i = 0; i < sizeof bytes; ++i) {
    id[2 * i] = kHex[bytes[i] >> 4];
    id[2 * i + 1] = kHex[bytes[i] & 0xf];
  }
  return id;
}

}  // namespace drc::store
