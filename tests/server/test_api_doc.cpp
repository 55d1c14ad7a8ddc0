// docs/api.md is the HTTP contract: its route table must list exactly the
// routes the server has (HttpServer::routes()), and every listed route must be
// answered by a running server (not 404/405), so neither can drift alone.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "rescuemap/server/http_server.hpp"

#include "raw_http.hpp"

using namespace rescuemap;
using namespace rescuemap::server;
using namespace std::chrono_literals;

namespace {
namespace api_doc {

// Rows "| `GET` | `/api/status` | ..." of the section "## Routes" of docs/api.md.
std::vector<HttpRoute> documented_routes(const std::string& file) {
  std::ifstream in(file);
  EXPECT_TRUE(in) << "cannot read " << file;
  const std::regex row(R"(^\|\s*`([A-Z]+)`\s*\|\s*`([^`]+)`\s*\|)");
  std::vector<HttpRoute> out;
  std::string line;
  bool in_routes = false;
  while (std::getline(in, line)) {
    if (line.rfind("## ", 0) == 0) in_routes = line == "## Routes";
    std::smatch m;
    if (in_routes && std::regex_search(line, m, row)) out.push_back({m[1], m[2]});
  }
  return out;
}

TEST(ApiDoc, RouteTableMatchesTheServer) {
  const auto doc = documented_routes(std::string(RESCUEMAP_SOURCE_DIR) + "/docs/api.md");
  const auto code = HttpServer::routes();
  ASSERT_FALSE(doc.empty()) << "no route table under '## Routes' in docs/api.md";
  ASSERT_EQ(doc.size(), code.size());
  for (std::size_t i = 0; i < doc.size(); ++i) {
    EXPECT_EQ(doc[i].method, code[i].method) << "row " << i;
    EXPECT_EQ(doc[i].path, code[i].path) << "row " << i;
  }
}

TEST(ApiDoc, EveryDocumentedRouteIsAnswered) {
  LiveMap map;
  PointCloud c;
  c.points.emplace_back(1.0f, 2.0f, 3.0f);
  map.add_scan(PublishedScan{}, c, Transform::Identity());
  map.finish();
  map.close();  // event streams end at once instead of idling with heartbeats
  HttpServerParams p;
  p.port = 0;
  LiveTerrain terrain(map, LiveTerrainParams{});
  HttpServer server(map, p, &terrain);
  const int port = server.start();
  for (const HttpRoute& r : HttpServer::routes()) {
    std::string path = std::regex_replace(r.path, std::regex(R"(\{index\})"), "0");
    path = std::regex_replace(path, std::regex(R"(\{file\})"), "");  // the built-in page at /
    const std::string answer = rescuemap::testing::raw_request(
        port, r.method + " " + path + " HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n", 2000ms);
    EXPECT_EQ(rescuemap::testing::status_of(answer), 200) << r.method << " " << path << ": " << answer.substr(0, 80);
  }
  server.stop();
}

}  // namespace api_doc
}  // namespace
