#include "pickplan/viewer/server.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "pickplan/core/error.hpp"

namespace pickplan::viewer {

namespace {

// Binds a listening socket on addr:port; -errno on failure.
int bind_listen(in_addr addr, int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -errno;
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_addr = addr;
  sa.sin_port = htons(static_cast<std::uint16_t>(port));
  if (::bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) != 0 || ::listen(fd, 16) != 0) {
    const int err = errno;
    ::close(fd);
    return -err;
  }
  return fd;
}

void send_all(int fd, const std::string& data) {
  std::size_t sent = 0;
  while (sent < data.size()) {
    const ssize_t n = ::send(fd, data.data() + sent, data.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return;  // the browser went away
    sent += static_cast<std::size_t>(n);
  }
}

}  // namespace

HttpServer::HttpServer(const ServeSettings& s, std::map<std::string, ServedFile> files)
    : files_(std::move(files)) {
  const std::string host = s.host == "localhost" ? "127.0.0.1" : s.host;
  in_addr addr{};
  if (::inet_pton(AF_INET, host.c_str(), &addr) != 1)
    throw InputError("--host " + s.host +
                     ": not an IPv4 address (e.g. 127.0.0.1, the default, "
                     "or 0.0.0.0 for every interface)");
  if (s.port < 0 || s.port > 65535)
    throw InputError("--port " + std::to_string(s.port) + ": give 0 ... 65535 (0: any free port)");
  int err = 0;
  for (int k = 0; k <= s.port_attempts && fd_ < 0; ++k) {
    const bool last = k == s.port_attempts || s.port == 0;
    const int port = last ? 0 : s.port + k;
    if (port > 65535) continue;
    const int fd = bind_listen(addr, port);
    if (fd >= 0) {
      fd_ = fd;
    } else {
      err = -fd;
      if (err != EADDRINUSE && err != EACCES) break;
    }
    if (last) break;
  }
  if (fd_ < 0)
    throw InputError("cannot serve on " + host + ":" + std::to_string(s.port) + " (" +
                     std::strerror(err) + "); give another --host or --port");
  sockaddr_in sa{};
  socklen_t len = sizeof sa;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&sa), &len);
  port_ = ntohs(sa.sin_port);
  char text[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, &sa.sin_addr, text, sizeof text);
  address_ = text;
  moved_ = s.port != 0 && port_ != s.port;
}

HttpServer::~HttpServer() {
  if (fd_ >= 0) ::close(fd_);
}

std::string HttpServer::url() const {
  return "http://" + (address_ == "0.0.0.0" ? std::string("127.0.0.1") : address_) + ":" +
         std::to_string(port_) + "/";
}

void HttpServer::serve(const std::function<bool()>& keep_going, std::chrono::milliseconds poll) {
  while (keep_going()) {
    pollfd p{fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(poll.count()));
    if (ready <= 0) continue;  // timeout, or a signal: check keep_going again
    const int client = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
    if (client < 0) continue;
    answer(client);
    ::close(client);
  }
}

void HttpServer::answer(int client) {
  std::string request;
  char buf[4096];
  // The request head, within 2 s and 16 KiB; anything else is dropped.
  while (request.find("\r\n\r\n") == std::string::npos && request.size() < 16384) {
    pollfd p{client, POLLIN, 0};
    if (::poll(&p, 1, 2000) <= 0) return;
    const ssize_t n = ::recv(client, buf, sizeof buf, 0);
    if (n <= 0) return;
    request.append(buf, static_cast<std::size_t>(n));
  }
  ++requests_;
  const auto line_end = request.find("\r\n");
  const std::string line = request.substr(0, line_end);
  const auto sp1 = line.find(' '), sp2 = line.find(' ', sp1 + 1);
  const std::string method = line.substr(0, sp1);
  std::string path = sp1 == std::string::npos ? "" : line.substr(sp1 + 1, sp2 - sp1 - 1);
  if (const auto qm = path.find('?'); qm != std::string::npos) path.resize(qm);
  if (path == "/") path = "/index.html";
  const auto it = files_.find(path);
  std::string status = "200 OK", type, body;
  if (method != "GET" && method != "HEAD") {
    status = "405 Method Not Allowed";
    type = "text/plain";
    body = "only GET\n";
  } else if (it == files_.end()) {
    status = "404 Not Found";
    type = "text/plain";
    body = path + " is not served here\n";
  } else {
    type = it->second.content_type;
    body = it->second.body;
  }
  std::string head = "HTTP/1.1 " + status + "\r\nContent-Type: " + type +
                     "\r\nContent-Length: " + std::to_string(body.size()) +
                     "\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n";
  send_all(client, method == "HEAD" ? head : head + body);
}

}  // namespace pickplan::viewer
