#pragma once

// Bearer-token authentication (RFC 6750) for drcd. Tokens come from the
// `--tokens FILE`; only their SHA-256 digests are kept in memory, compared
// in constant time, and the hex digest is the owner key the store sees, so
// neither the store nor the logs ever hold a token.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/status.h"

namespace drc::http {

/// Who made a request.
struct Principal {
  /// Owner key of objects this principal creates: the lower-case hex
  /// SHA-256 of its token (64 characters), or kAnonymousOwnerKey when the
  /// daemon runs without tokens.
  std::string owner_key;
  /// True when the daemon runs without tokens (everyone is this one owner).
  bool anonymous = false;
};

/// The owner key of every request when no tokens file is given. It cannot
/// collide with a token's key (those are 64 hex digits).
inline constexpr std::string_view kAnonymousOwnerKey = "anonymous";

/// Returns the lower-case hex SHA-256 of `data` (OpenSSL EVP).
std::string Sha256Hex(std::string_view data);

/// Checks a bearer token against the configured ones. Immutable after
/// construction, so one instance may be used from any number of threads.
class BearerAuthenticator {
 public:
  /// Every request is the anonymous principal (no tokens file). The daemon
  /// must then listen on loopback only (CheckListenAddressAllowed).
  BearerAuthenticator() = default;

  /// Reads tokens from `path`: one per line, surrounding whitespace trimmed,
  /// blank lines and lines starting with `#` ignored. Fails (naming the file
  /// and line, never a token) when the file cannot be read, holds no token,
  /// or a token has characters a client cannot send in `Authorization:
  /// Bearer` (RFC 6750 b64token: A-Z a-z 0-9 - . _ ~ + / and trailing =).
  static StatusOr<BearerAuthenticator> FromTokensFile(const std::string& path);

  /// The same checks as FromTokensFile on in-memory lines (for tests and for
  /// tokens from the environment); `source` names the origin in errors.
  static StatusOr<BearerAuthenticator> FromTokenLines(std::string_view text,
                                                      const std::string& source);

  /// True when tokens are configured (requests need one). Never exposes
  /// the tokens themselves: there is deliberately no accessor for them.
  bool have_tokens() const { return !token_digests_.empty(); }

  /// The principal for an `Authorization` header value (nullopt: no header).
  /// Without tokens: always the anonymous principal. With tokens: the
  /// principal of a known `Bearer <token>` (scheme case-insensitive), else
  /// nullopt. The presented token's digest is compared with every configured
  /// digest using CRYPTO_memcmp and without an early exit, so the time taken
  /// does not depend on which token (if any) matched.
  std::optional<Principal> Authenticate(std::optional<std::string_view> authorization_header) const;

 private:
  using Digest = std::array<unsigned char, 32>;
  std::vector<Digest> token_digests_;
};

/// Ok when the daemon may listen on `host`: any host with tokens; without
/// tokens only loopback (127.0.0.0/8, ::1, [::1], ::ffff:127.x.y.z and
/// "localhost"), because an unauthenticated daemon reachable from the
/// network would let anyone run solves and read every controller. Fails
/// with kInvalidArgument naming the host.
Status CheckListenAddressAllowed(std::string_view host, bool have_tokens);

/// True when `host` is a loopback address or "localhost" (see above).
bool IsLoopbackHost(std::string_view host);

}  // namespace drc::http
