#pragma once
// A PostgreSQL server of its own for a test: initdb in a temporary folder, started on
// 127.0.0.1 at a free port (trust authentication, loopback only, fsync off), stopped and
// removed with the object. As root (CI) the server runs as the `postgres` user, which
// PostgreSQL requires. PICKPLAN_REQUIRE_POSTGRES(server) skips the test when no server could
// be started — or fails it when CI=true.
#include <netinet/in.h>
#include <pwd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <string>

#include "test_support.hpp"

namespace pickplan::testing {

/// A TCP port on 127.0.0.1 free at the time of the call.
inline int free_loopback_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  sa.sin_port = 0;
  socklen_t n = sizeof sa;
  int port = -1;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&sa), &n) == 0) {
    port = ntohs(sa.sin_port);
  }
  ::close(fd);
  return port;
}

class PostgresServer {
 public:
  PostgresServer() {
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::path newest;
    if (fs::is_directory("/usr/lib/postgresql", ec)) {
      for (const auto& v : fs::directory_iterator("/usr/lib/postgresql", ec)) {
        if (fs::exists(v.path() / "bin/initdb", ec) && v.path() > newest) newest = v.path();
      }
    }
    if (newest.empty()) {
      why_ = "no PostgreSQL server installed (/usr/lib/postgresql/*/bin/initdb; apt-get install "
             "postgresql)";
      return;
    }
    bin_ = (newest / "bin").string() + "/";
    if (::geteuid() == 0) {
      const passwd* pw = ::getpwnam("postgres");
      if (pw == nullptr) {
        why_ = "running as root and there is no postgres user to run the server as";
        return;
      }
      as_ = "runuser -u postgres -- ";
      ::chown(dir_.path.c_str(), pw->pw_uid, pw->pw_gid);
    }
    port_ = free_loopback_port();
    const std::string data = (dir_.path / "data").string();
    auto r = run_shell(as_ + bin_ + "initdb -D '" + data +
                       "' -U pickplan --auth=trust -E UTF8 --no-sync --no-instructions");
    if (r.exit_code != 0) {
      why_ = "initdb failed: " + r.err;
      return;
    }
    r = run_shell(as_ + bin_ + "pg_ctl -D '" + data + "' -l '" + (dir_.path / "log").string() +
                  "' -w -t 60 -o \"-c listen_addresses=127.0.0.1 -p " + std::to_string(port_) +
                  " -k '" + dir_.path.string() + "' -c fsync=off -c max_connections=60\" start");
    if (r.exit_code != 0) {
      why_ = "pg_ctl start failed: " + r.out + r.err;
      return;
    }
    started_ = true;
  }
  ~PostgresServer() {
    if (started_) {
      const auto r = run_shell(as_ + bin_ + "pg_ctl -D '" + (dir_.path / "data").string() +
                               "' -m immediate -w stop");
      if (r.exit_code != 0) {
        ADD_FAILURE() << "the test's PostgreSQL server did not stop: " << r.out << r.err;
      }
    }
  }
  PostgresServer(const PostgresServer&) = delete;
  PostgresServer& operator=(const PostgresServer&) = delete;

  bool ok() const { return started_; }
  const std::string& why() const { return why_; }
  int port() const { return port_; }

  /// postgresql://pickplan@127.0.0.1:PORT/NAME
  std::string url(const std::string& db) const {
    return "postgresql://pickplan@127.0.0.1:" + std::to_string(port_) + "/" + db;
  }
  /// Creates database `name`; false on failure.
  bool createdb(const std::string& name) const {
    return run_shell(bin_ + "createdb -h 127.0.0.1 -p " + std::to_string(port_) +
                     " -U pickplan " + name)
               .exit_code == 0;
  }
  /// Runs SQL in database `db` through psql (unaligned, tuples only).
  CommandResult psql(const std::string& db, const std::string& sql) const {
    return run_shell(bin_ + "psql -X -q -A -t -v ON_ERROR_STOP=1 -h 127.0.0.1 -p " +
                     std::to_string(port_) + " -U pickplan -d " + db + " -c \"" + sql + "\"");
  }

 private:
  ScopedTempDir dir_;
  std::string bin_, as_, why_;
  int port_ = -1;
  bool started_ = false;
};

#define PICKPLAN_REQUIRE_POSTGRES(server)                                              \
  do {                                                                                 \
    if (!(server).ok()) {                                                              \
      const char* ci = std::getenv("CI");                                              \
      if (ci != nullptr && std::string(ci) == "true") {                                \
        FAIL() << "CI=true but no PostgreSQL server could be started: " << (server).why(); \
      }                                                                                \
      GTEST_SKIP() << "no PostgreSQL server: " << (server).why();                      \
    }                                                                                  \
  } while (0)

}  // namespace pickplan::testing
