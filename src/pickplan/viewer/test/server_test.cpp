// The viewer's HTTP server: loopback by default, the next port when the asked one is taken,
// the files it was given (and 404 for others), bad host and port values.
#include "pickplan/viewer/server.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <thread>

#include "pickplan/core/error.hpp"

namespace pickplan::viewer {
namespace {

// GET `path` from 127.0.0.1:port; the whole response.
std::string http_get(int port, const std::string& path) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(static_cast<std::uint16_t>(port));
  ::inet_pton(AF_INET, "127.0.0.1", &sa.sin_addr);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) != 0) {
    ::close(fd);
    return "(no connection)";
  }
  const std::string req = "GET " + path + " HTTP/1.1\r\nHost: x\r\n\r\n";
  ::send(fd, req.data(), req.size(), 0);
  std::string out;
  char buf[4096];
  for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;)
    out.append(buf, static_cast<std::size_t>(n));
  ::close(fd);
  return out;
}

std::map<std::string, ServedFile> files() {
  return {{"/index.html", {"text/html", "<p>hi</p>"}},
          {"/scene.glb", {"model/gltf-binary", "GLB"}}};
}

TEST(ViewServer, BindsLoopbackOnlyByDefault) {
  ServeSettings s;
  s.port = 0;
  HttpServer server(s, files());
  EXPECT_EQ(server.address(), "127.0.0.1");
  EXPECT_GT(server.port(), 0);
  EXPECT_FALSE(server.moved());
  EXPECT_EQ(server.url(), "http://127.0.0.1:" + std::to_string(server.port()) + "/");
}

TEST(ViewServer, ServesItsFilesAnd404ForOthers) {
  ServeSettings s;
  s.port = 0;
  HttpServer server(s, files());
  std::atomic<bool> stop{false};
  std::thread t([&] { server.serve([&] { return !stop; }, std::chrono::milliseconds(20)); });
  const std::string index = http_get(server.port(), "/");
  const std::string glb = http_get(server.port(), "/scene.glb?x=1");
  const std::string missing = http_get(server.port(), "/etc/passwd");
  stop = true;
  t.join();
  EXPECT_EQ(index.rfind("HTTP/1.1 200 OK\r\n", 0), 0u) << index;
  EXPECT_NE(index.find("Content-Type: text/html"), std::string::npos);
  EXPECT_NE(index.find("Content-Length: 9\r\n"), std::string::npos);
  EXPECT_EQ(index.substr(index.size() - 9), "<p>hi</p>");
  EXPECT_EQ(glb.substr(glb.size() - 3), "GLB");
  EXPECT_EQ(missing.rfind("HTTP/1.1 404", 0), 0u) << missing;
  EXPECT_EQ(server.requests(), 3);
}

TEST(ViewServer, TakesTheNextPortWhenTheAskedOneIsInUse) {
  ServeSettings s;
  s.port = 0;
  HttpServer first(s, files());
  s.port = first.port();
  HttpServer second(s, files());
  EXPECT_TRUE(second.moved());
  EXPECT_NE(second.port(), first.port());
  EXPECT_EQ(second.address(), "127.0.0.1");
  // Every fallback taken too: any free port.
  s.port_attempts = 0;
  HttpServer third(s, files());
  EXPECT_TRUE(third.moved());
  EXPECT_NE(third.port(), first.port());
}

TEST(ViewServer, OtherAddressesOnlyWhenAskedFor) {
  ServeSettings s;
  s.port = 0;
  s.host = "0.0.0.0";
  HttpServer any(s, files());
  EXPECT_EQ(any.address(), "0.0.0.0");
  s.host = "localhost";
  EXPECT_EQ(HttpServer(s, files()).address(), "127.0.0.1");
}

TEST(ViewServer, BadHostOrPortIsAnInputError) {
  ServeSettings s;
  s.host = "example.com";
  EXPECT_THROW(HttpServer(s, files()), InputError);
  s.host = "127.0.0.1";
  s.port = 70000;
  EXPECT_THROW(HttpServer(s, files()), InputError);
  s.port = -1;
  EXPECT_THROW(HttpServer(s, files()), InputError);
}

}  // namespace
}  // namespace pickplan::viewer
