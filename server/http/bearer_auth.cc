#include "server/http/bearer_auth.h"

#include <arpa/inet.h>
#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <strings.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

namespace drc::http {
namespace {

constexpr std::string_view kWhitespace = " \t\r\n\f\v";

std::string_view Trim(std::string_view text) {
  size_t begin = text.find_first_not_of(kWhitespace);
  if (begin == std::string_view::npos) return {};
  size_t end = text.find_last_not_of(kWhitespace);
  return text.substr(begin, end - begin + 1);
}

// RFC 6750 b64token = 1*( ALPHA / DIGIT / "-" / "." / "_" / "~" / "+" / "/" ) *"="
bool IsBearerToken(std::string_view token) {
  size_t i = 0;
  auto is_token_char = [](char c) {
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
           c == '-' || c == '.' || c == '_' || c == '~' || c == '+' || c == '/';
  };
  while (i < token.size() && is_token_char(token[i])) ++i;
  if (i == 0) return false;
  while (i < token.size() && token[i] == '=') ++i;
  return i == token.size();
}

std::array<unsigned char, 32> Sha256(std::string_view data) {
  std::array<unsigned char, 32> digest{};
  unsigned int length = 0;
  if (EVP_Digest(data.data(), data.size(), digest.data(), &length, EVP_sha256(), nullptr) != 1 ||
      length != digest.size()) {
    // Only on a broken libcrypto; an all-zero digest then matches no
    // configured token (theirs were computed the same way and checked).
    digest.fill(0);
  }
  return digest;
}

std::string Hex(const unsigned char* data, size_t size) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out;
  out.reserve(2 * size);
  for (size_t i = 0; i < size; ++i) {
    out += kDigits[data[i] >> 4];
    out += kDigits[data[i] & 0xF];
  }
  return out;
}

}  // namespace

std::string Sha256Hex(std::string_view data) {
  std::array<unsigned char, 32> digest = Sha256(data);
  return Hex(digest.data(), digest.size());
}

StatusOr<BearerAuthenticator> BearerAuthenticator::FromTokenLines(std::string_view text,
                                                                  const std::string& source) {
  BearerAuthenticator authenticator;
  size_t line_number = 0;
  while (!text.empty()) {
    ++line_number;
    size_t newline = text.find('\n');
    std::string_view line = Trim(text.substr(0, newline));
    text = newline == std::string_view::npos ? std::string_view() : text.substr(newline + 1);
    if (line.empty() || line.front() == '#') continue;
    if (!IsBearerToken(line)) {
      // The line is not echoed: it may be a real token with a typo.
      return Status(StatusCode::kInvalidArgument,
                    "tokens file " + source + " line " + std::to_string(line_number) +
                        ": a token may only contain A-Z a-z 0-9 - . _ ~ + / and trailing =");
    }
    Digest digest = Sha256(line);
    if (std::find(authenticator.token_digests_.begin(), authenticator.token_digests_.end(),
                  digest) == authenticator.token_digests_.end()) {
      authenticator.token_digests_.push_back(digest);
    }
  }
  if (authenticator.token_digests_.empty()) {
    return Status(StatusCode::kInvalidArgument, "tokens file " + source + " holds no token");
  }
  return authenticator;
}

StatusOr<BearerAuthenticator> BearerAuthenticator::FromTokensFile(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) {
    return Status(StatusCode::kInvalidArgument,
                  "cannot read tokens file " + path + ": " + std::strerror(errno));
  }
  std::ostringstream content;
  content << file.rdbuf();
  if (file.bad()) return Status(StatusCode::kInvalidArgument, "cannot read tokens file " + path);
  return FromTokenLines(content.str(), path);
}

std::optional<Principal> BearerAuthenticator::Authenticate(
    std::optional<std::string_view> authorization_header) const {
  if (!have_tokens()) return Principal{std::string(kAnonymousOwnerKey), /*anonymous=*/true};
  if (!authorization_header) return std::nullopt;
  std::string_view value = Trim(*authorization_header);
  constexpr std::string_view kScheme = "bearer";
  if (value.size() <= kScheme.size() ||
      strncasecmp(value.data(), kScheme.data(), kScheme.size()) != 0 ||
      (value[kScheme.size()] != ' ' && value[kScheme.size()] != '\t')) {
    return std::nullopt;
  }
  std::string_view token = Trim(value.substr(kScheme.size()));
  if (token.empty()) return std::nullopt;

  const Digest presented = Sha256(token);
  // Every configured digest is compared, whatever the earlier results; the
  // accumulation is branch-free so that the loop's timing is the same for
  // a match at any position and for no match.
  unsigned int matched = 0;
  for (const Digest& configured : token_digests_) {
    int difference = CRYPTO_memcmp(presented.data(), configured.data(), presented.size());
    matched |= static_cast<unsigned int>(difference == 0);
  }
  if (matched == 0) return std::nullopt;
  return Principal{Hex(presented.data(), presented.size()), /*anonymous=*/false};
}

bool IsLoopbackHost(std::string_view host) {
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  if (host.size() == 9 && strncasecmp(host.data(), "localhost", 9) == 0) return true;
  std::string text(host);
  in_addr ipv4{};
  if (inet_pton(AF_INET, text.c_str(), &ipv4) == 1) {
    return (ntohl(ipv4.s_addr) >> 24) == 127;
  }
  in6_addr ipv6{};
  if (inet_pton(AF_INET6, text.c_str(), &ipv6) == 1) {
    static const unsigned char kLoopback[16] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1};
    if (std::memcmp(ipv6.s6_addr, kLoopback, 16) == 0) return true;
    static const unsigned char kMappedPrefix[12] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0xFF, 0xFF};
    return std::memcmp(ipv6.s6_addr, kMappedPrefix, 12) == 0 && ipv6.s6_addr[12] == 127;
  }
  return false;
}

Status CheckListenAddressAllowed(std::string_view host, bool have_tokens) {
  if (have_tokens || IsLoopbackHost(host)) return Status();
  return Status(StatusCode::kInvalidArgument,
                "refusing to listen on '" + std::string(host) +
                    "' without --tokens: an unauthenticated drcd may only listen on loopback "
                    "(127.0.0.1, ::1, localhost)",
                "");
}

}  // namespace drc::http
