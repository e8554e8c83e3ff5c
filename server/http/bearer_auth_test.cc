// Tests of bearer-token authentication, the tokens file and the loopback
// rule for running without tokens.
#include "server/http/bearer_auth.h"

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace drc::http {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// A file in a fresh temporary directory, removed with the directory.
class TempFile {
 public:
  explicit TempFile(const std::string& content) {
    char pattern[] = "/tmp/drc-http-auth-XXXXXX";
    directory_ = mkdtemp(pattern);
    path_ = directory_ + "/tokens";
    std::ofstream(path_) << content;
  }
  ~TempFile() {
    std::remove(path_.c_str());
    rmdir(directory_.c_str());
  }
  const std::string& path() const { return path_; }

 private:
  std::string directory_;
  std::string path_;
};

BearerAuthenticator TwoTokens() {
  StatusOr<BearerAuthenticator> authenticator =
      BearerAuthenticator::FromTokenLines("alpha-token-1\nbeta.token_2~+/==\n", "test");
  EXPECT_TRUE(authenticator.ok()) << authenticator.status().ToString();
  return *authenticator;
}

TEST(Sha256HexTest, KnownVector) {
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(Sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

TEST(BearerAuthenticatorTest, ValidTokensGiveTheirOwnerKeys) {
  BearerAuthenticator authenticator = TwoTokens();
  ASSERT_TRUE(authenticator.have_tokens());
  std::optional<Principal> alpha = authenticator.Authenticate("Bearer alpha-token-1");
  ASSERT_TRUE(alpha.has_value());
  EXPECT_EQ(alpha->owner_key, Sha256Hex("alpha-token-1"));
  EXPECT_FALSE(alpha->anonymous);
  EXPECT_THAT(alpha->owner_key, Not(HasSubstr("alpha")));
  std::optional<Principal> beta = authenticator.Authenticate("Bearer beta.token_2~+/==");
  ASSERT_TRUE(beta.has_value());
  EXPECT_EQ(beta->owner_key, Sha256Hex("beta.token_2~+/=="));
  EXPECT_NE(alpha->owner_key, beta->owner_key);
}

TEST(BearerAuthenticatorTest, SchemeIsCaseInsensitiveAndWhitespaceTolerated) {
  BearerAuthenticator authenticator = TwoTokens();
  EXPECT_TRUE(authenticator.Authenticate("bearer alpha-token-1").has_value());
  EXPECT_TRUE(authenticator.Authenticate("BEARER   alpha-token-1  ").has_value());
}

TEST(BearerAuthenticatorTest, MissingWrongAndOtherSchemesAreRejected) {
  BearerAuthenticator authenticator = TwoTokens();
  EXPECT_FALSE(authenticator.Authenticate(std::nullopt).has_value());
  EXPECT_FALSE(authenticator.Authenticate("").has_value());
  EXPECT_FALSE(authenticator.Authenticate("Bearer").has_value());
  EXPECT_FALSE(authenticator.Authenticate("Bearer ").has_value());
  EXPECT_FALSE(authenticator.Authenticate("Bearer alpha-token-2").has_value());
  EXPECT_FALSE(authenticator.Authenticate("Bearer alpha-token-1x").has_value());
  EXPECT_FALSE(authenticator.Authenticate("Bearer alpha-token-").has_value());
  EXPECT_FALSE(authenticator.Authenticate("Basic YWxwaGEtdG9rZW4tMQ==").has_value());
  EXPECT_FALSE(authenticator.Authenticate("Token alpha-token-1").has_value());
  EXPECT_FALSE(authenticator.Authenticate("Beareralpha-token-1").has_value());
  EXPECT_FALSE(authenticator.Authenticate("alpha-token-1").has_value());
}

// Exercises the constant-time path with many tokens: the match may be at
// any position, every digest is compared, and the result is the same.
TEST(BearerAuthenticatorTest, MatchAtEveryPositionAmongManyTokens) {
  std::string lines;
  for (int i = 0; i < 50; ++i) lines += "token-" + std::to_string(i) + "\n";
  StatusOr<BearerAuthenticator> authenticator = BearerAuthenticator::FromTokenLines(lines, "many");
  ASSERT_TRUE(authenticator.ok());
  for (int i = 0; i < 50; ++i) {
    std::string token = "token-" + std::to_string(i);
    std::optional<Principal> principal = authenticator->Authenticate("Bearer " + token);
    ASSERT_TRUE(principal.has_value()) << token;
    EXPECT_EQ(principal->owner_key, Sha256Hex(token));
  }
  EXPECT_FALSE(authenticator->Authenticate("Bearer token-50").has_value());
}

TEST(BearerAuthenticatorTest, WithoutTokensEveryoneIsAnonymous) {
  BearerAuthenticator authenticator;
  EXPECT_FALSE(authenticator.have_tokens());
  for (std::optional<std::string_view> header :
       {std::optional<std::string_view>(), std::optional<std::string_view>("Bearer whatever")}) {
    std::optional<Principal> principal = authenticator.Authenticate(header);
    ASSERT_TRUE(principal.has_value());
    EXPECT_TRUE(principal->anonymous);
    EXPECT_EQ(principal->owner_key, kAnonymousOwnerKey);
  }
}

TEST(TokensFileTest, CommentsBlankLinesAndWhitespaceAreIgnored) {
  TempFile file(
      "# drcd tokens\n"
      "\n"
      "   \t\n"
      "  first-token  \n"
      "\t# indented comment\n"
      "second-token\r\n"
      "first-token\n"  // a repeat is harmless
      "third-token");  // no trailing newline
  StatusOr<BearerAuthenticator> authenticator = BearerAuthenticator::FromTokensFile(file.path());
  ASSERT_TRUE(authenticator.ok()) << authenticator.status().ToString();
  EXPECT_TRUE(authenticator->Authenticate("Bearer first-token").has_value());
  EXPECT_TRUE(authenticator->Authenticate("Bearer second-token").has_value());
  EXPECT_TRUE(authenticator->Authenticate("Bearer third-token").has_value());
  EXPECT_FALSE(authenticator->Authenticate("Bearer # drcd tokens").has_value());
  EXPECT_FALSE(authenticator->Authenticate("Bearer #").has_value());
}

TEST(TokensFileTest, MissingFileIsAnErrorNamingIt) {
  StatusOr<BearerAuthenticator> authenticator =
      BearerAuthenticator::FromTokensFile("/nonexistent/drc/tokens");
  ASSERT_FALSE(authenticator.ok());
  EXPECT_THAT(authenticator.status().message(), HasSubstr("/nonexistent/drc/tokens"));
}

TEST(TokensFileTest, FileWithoutTokensIsAnError) {
  TempFile file("# only comments\n\n   \n");
  StatusOr<BearerAuthenticator> authenticator = BearerAuthenticator::FromTokensFile(file.path());
  ASSERT_FALSE(authenticator.ok());
  EXPECT_THAT(authenticator.status().message(), HasSubstr(file.path()));
  EXPECT_THAT(authenticator.status().message(), HasSubstr("no token"));
}

TEST(TokensFileTest, UnsendableTokenIsAnErrorThatDoesNotEchoIt) {
  TempFile file("good-token\nsecret with-space\n");
  StatusOr<BearerAuthenticator> authenticator = BearerAuthenticator::FromTokensFile(file.path());
  ASSERT_FALSE(authenticator.ok());
  EXPECT_THAT(authenticator.status().message(), HasSubstr("line 2"));
  EXPECT_THAT(authenticator.status().message(), Not(HasSubstr("secret")));
}

TEST(ListenAddressTest, LoopbackHosts) {
  for (const char* host : {"127.0.0.1", "127.1.2.3", "127.255.255.255", "::1", "[::1]",
                           "localhost", "LocalHost", "::ffff:127.0.0.1"}) {
    EXPECT_TRUE(IsLoopbackHost(host)) << host;
    EXPECT_TRUE(CheckListenAddressAllowed(host, /*have_tokens=*/false).ok()) << host;
  }
}

TEST(ListenAddressTest, NonLoopbackNeedsTokens) {
  for (const char* host : {"0.0.0.0", "::", "192.168.1.10", "10.0.0.1", "128.0.0.1", "example.com",
                           "localhost.example.com", "", "::2", "::ffff:10.0.0.1"}) {
    EXPECT_FALSE(IsLoopbackHost(host)) << host;
    Status refused = CheckListenAddressAllowed(host, /*have_tokens=*/false);
    EXPECT_EQ(refused.code(), StatusCode::kInvalidArgument) << host;
    EXPECT_THAT(refused.message(), HasSubstr("--tokens"));
    EXPECT_TRUE(CheckListenAddressAllowed(host, /*have_tokens=*/true).ok()) << host;
  }
}

}  // namespace
}  // namespace drc::http
