#pragma once
// A small HTTP/1.1 server for the viewer's few files: GET only, one request per connection,
// one connection at a time. Binds 127.0.0.1 unless another address is asked for explicitly.
#include <chrono>
#include <functional>
#include <map>
#include <string>

namespace pickplan::viewer {

struct ServedFile {
  std::string content_type;
  std::string body;
};

struct ServeSettings {
  std::string host = "127.0.0.1";  ///< an IPv4 address ("localhost" means 127.0.0.1)
  int port = 8765;                 ///< 0: any free port
  /// When `port` is in use, the next ports are tried, then any free one.
  int port_attempts = 20;
};

class HttpServer {
 public:
  /// Binds and listens. InputError for a host that is not an IPv4 address or a port outside
  /// 0 ... 65535, or when nothing can be bound.
  HttpServer(const ServeSettings& settings, std::map<std::string, ServedFile> files);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  int port() const { return port_; }
  /// The address it listens on, as the kernel reports it.
  const std::string& address() const { return address_; }
  /// True when the asked-for port was in use and another one was taken.
  bool moved() const { return moved_; }
  /// http://HOST:PORT/ (127.0.0.1 for a server on every address).
  std::string url() const;
  /// Answers requests until `keep_going` returns false (checked at least every `poll`).
  void serve(const std::function<bool()>& keep_going,
             std::chrono::milliseconds poll = std::chrono::milliseconds(100));
  /// Requests answered so far.
  long requests() const { return requests_; }

 private:
  void answer(int client);
  int fd_ = -1;
  int port_ = 0;
  bool moved_ = false;
  std::string address_;
  std::map<std::string, ServedFile> files_;
  long requests_ = 0;
};

}  // namespace pickplan::viewer
