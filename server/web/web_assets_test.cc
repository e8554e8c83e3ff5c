#include "server/web/web_assets.h"

#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "server/http/http_application.h"

namespace drc::web {
namespace {

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

// The manifest, read here independently of CMake's parse of it.
std::vector<std::pair<std::string, std::string>> Manifest() {
  std::vector<std::pair<std::string, std::string>> entries;
  std::istringstream lines(ReadFile(std::string(DRC_SOURCE_DIR) + "/web/manifest.txt"));
  std::string line;
  while (std::getline(lines, line)) {
    std::istringstream fields(line);
    std::string url, source;
    if (!(fields >> url) || url[0] == '#') continue;
    fields >> source;
    entries.emplace_back(url, source);
  }
  return entries;
}

TEST(WebAssetsTest, EveryManifestFileIsEmbeddedByteForByte) {
  const auto manifest = Manifest();
  ASSERT_FALSE(manifest.empty());
  ASSERT_EQ(EmbeddedWebAssets().size(), manifest.size());
  for (const auto& [url, source] : manifest) {
    const WebAsset* asset = FindWebAsset(url);
    ASSERT_NE(asset, nullptr) << url;
    const std::string bytes = ReadFile(std::string(DRC_SOURCE_DIR) + "/" + source);
    ASSERT_FALSE(bytes.empty()) << source;
    EXPECT_EQ(asset->bytes.size(), bytes.size()) << url;
    EXPECT_TRUE(asset->bytes == bytes) << url << " differs from " << source;
  }
  EXPECT_EQ(FindWebAsset("/web/none.js"), nullptr);
}

TEST(WebAssetsTest, MediaTypesFollowTheExtension) {
  EXPECT_EQ(ContentTypeForName("index.html"), "text/html; charset=utf-8");
  EXPECT_EQ(ContentTypeForName("uPlot.iife.min.js"), "text/javascript; charset=utf-8");
  EXPECT_EQ(ContentTypeForName("a.css"), "text/css; charset=utf-8");
  EXPECT_EQ(ContentTypeForName("a.svg"), "image/svg+xml");
  EXPECT_EQ(ContentTypeForName("js"), "application/octet-stream");
  EXPECT_EQ(ContentTypeForName("archive.tar"), "application/octet-stream");
}

TEST(WebAssetsTest, PagesAreServedWithoutATokenAndTheApiStillNeedsOne) {
  http::MetricsRegistry registry;
  http::HttpApplicationOptions options;
  options.log_sink = [](std::string_view) {};
  StatusOr<http::BearerAuthenticator> tokens = http::BearerAuthenticator::FromTokenLines("secret-token\n", "test");
  ASSERT_TRUE(tokens.ok());
  http::HttpApplication application(options, std::move(*tokens), registry);
  ASSERT_TRUE(RegisterWebRoutes(application.router()).ok());
  auto get = [&](const std::string& path) {
    http::HttpRequest request;
    request.method = "GET";
    request.path = path;
    return application.Handle(std::move(request));
  };
  const http::HttpResponse index = get("/");
  EXPECT_EQ(index.status, 200);
  EXPECT_EQ(index.content_type, "text/html; charset=utf-8");
  EXPECT_EQ(index.body, std::string(FindWebAsset("/web/index.html")->bytes));
  const http::HttpResponse docs = get("/docs");
  EXPECT_EQ(docs.status, 200);
  EXPECT_EQ(docs.body, std::string(FindWebAsset("/web/docs.html")->bytes));
  const http::HttpResponse script = get("/web/app.js");
  EXPECT_EQ(script.status, 200);
  EXPECT_EQ(script.content_type, "text/javascript; charset=utf-8");
  EXPECT_EQ(get("/web/missing.js").status, 404);
  EXPECT_EQ(get("/v1/openapi.yaml").status, 401);
  // Registering twice is refused, not silently doubled.
  EXPECT_FALSE(RegisterWebRoutes(application.router()).ok());
}

}  // namespace
}  // namespace drc::web
