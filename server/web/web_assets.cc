#include "server/web/web_assets.h"

#include <algorithm>
#include <array>
#include <utility>

namespace drc::web {

const WebAsset* FindWebAsset(std::string_view path) {
  for (const WebAsset& asset : EmbeddedWebAssets()) {
    if (asset.path == path) return &asset;
  }
  return nullptr;
}

std::string_view ContentTypeForName(std::string_view name) {
  static constexpr std::array<std::pair<std::string_view, std::string_view>, 10> kTypes = {{
      {".html", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},
      {".map", "application/json"},
      {".json", "application/json"},
      {".svg", "image/svg+xml"},
      {".png", "image/png"},
      {".yaml", "application/yaml"},
      {".txt", "text/plain; charset=utf-8"},
  }};
  for (const auto& [extension, type] : kTypes) {
    if (name.size() >= extension.size() && name.substr(name.size() - extension.size()) == extension) return type;
  }
  return "application/octet-stream";
}

namespace {

http::HttpResponse AssetResponse(const WebAsset& asset) {
  http::HttpResponse response;
  response.content_type = std::string(asset.content_type);
  response.body = std::string(asset.bytes);
  // The files change only with the binary; a browser revalidates on each
  // load rather than keeping an old page across an upgrade.
  response.headers.emplace_back("Cache-Control", "no-cache");
  response.headers.emplace_back("X-Content-Type-Options", "nosniff");
  return response;
}

Status AddAssetRoute(http::Router& routes, const std::string& path, const WebAsset& asset) {
  return routes.Add(
      "GET", path, [&asset](const http::HttpRequest&, const http::RequestContext&) { return AssetResponse(asset); },
      {.requires_auth = false, .json_body = false});
}

}  // namespace

Status RegisterWebRoutes(http::Router& routes) {
  for (const WebAsset& asset : EmbeddedWebAssets()) {
    DRC_RETURN_IF_ERROR(AddAssetRoute(routes, std::string(asset.path), asset));
  }
  if (const WebAsset* index = FindWebAsset("/web/index.html")) DRC_RETURN_IF_ERROR(AddAssetRoute(routes, "/", *index));
  if (const WebAsset* docs = FindWebAsset("/web/docs.html")) DRC_RETURN_IF_ERROR(AddAssetRoute(routes, "/docs", *docs));
  return Status();
}

}  // namespace drc::web
