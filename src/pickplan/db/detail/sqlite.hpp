#pragma once
// Thin RAII over the SQL databases the grasp database lives in (private to the db module and
// its tests: it includes sqlite3.h): a SQLite file, or a PostgreSQL server through libpq
// (postgres.cpp). Statements are written once, with `?` / `?N` placeholders; on PostgreSQL
// they become `$N`. Every failure throws: bad input and environment (corruption, "not a
// database", an unreachable server, a lock held too long) as InputError naming the database,
// everything else as pickplan::Error with the server's message.
#include <sqlite3.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pickplan/core/error.hpp"

// libpq's handle types (PGconn, PGresult), declared here so only postgres.cpp includes libpq.
extern "C" {
struct pg_conn;
struct pg_result;
}

namespace pickplan::db::detail {

/// True for a postgresql:// or postgres:// URL.
bool is_postgres_url(std::string_view s);
/// The URL with its password (user:PASSWORD@ or password=...) replaced by ***, for messages.
std::string redact_url(std::string_view url);

/// A PostgreSQL server to connect to.
struct PostgresTarget {
  std::string url;             ///< postgresql://[user[:password]@][host][:port][/db][?param=...]
  int connect_timeout_s = 3;   ///< unless the URL sets connect_timeout (libpq's minimum is 2)
  int lock_timeout_ms = 30000;  ///< how long a writer waits for another writer's transaction
};

class Connection {
 public:
  /// flags: SQLITE_OPEN_READONLY or SQLITE_OPEN_READWRITE [| SQLITE_OPEN_CREATE]. immutable:
  /// open read-only as an immutable file (no locks, no -wal/-shm files; for folders that
  /// cannot be written).
  Connection(const std::filesystem::path& path, int flags, bool immutable = false);
  /// A PostgreSQL server: connects (InputError naming the server and what to check when it
  /// cannot, within the connect timeout) and sets the lock timeout.
  explicit Connection(const PostgresTarget& target);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  /// Finalizes nothing: every Statement on this connection must be gone. Idempotent.
  void close();
  /// After close(): where this connection could write and the file's -wal is still there,
  /// opens the file again a few times (a few milliseconds apart) and reads it, so the last
  /// connection to close removes -wal/-shm even when two closed at the same moment (each then
  /// saw the other's lock and left the files). Never throws.
  static void remove_wal_left_by_a_close_race(const std::filesystem::path& path);

  sqlite3* get() const { return db_; }
  pg_conn* pg() const { return pg_; }
  bool is_postgres() const { return pg_ != nullptr; }
  /// The file, or the server's URL without its password.
  const std::filesystem::path& path() const { return path_; }
  /// Runs one or more statements without results.
  void exec(const std::string& sql);
  /// Throws for rc (not SQLITE_OK/ROW/DONE) with `what` as context.
  [[noreturn]] void fail(int rc, std::string_view what) const;
  /// Throws for a failed PostgreSQL result (`r` may be null: the connection failed); frees r.
  [[noreturn]] void fail_pg(pg_result* r, std::string_view what) const;
  /// Runs `attempt` (returning a SQLite result code) until it returns something other than
  /// SQLITE_BUSY/SQLITE_LOCKED or `timeout_ms` have passed, sleeping a few milliseconds
  /// between tries; returns the last code. For the steps SQLite's busy handler does not cover.
  int retry_busy(int timeout_ms, const std::function<int()>& attempt) const;
  /// Reads `n` bytes at `offset` of the main database file through SQLite's own file handle
  /// (no second descriptor: closing one would drop this process's POSIX locks on the file).
  /// Returns the bytes read (fewer at the end of the file).
  std::size_t read_file(void* buf, std::size_t n, std::int64_t offset) const;
  /// The main database file's size in bytes, through the same handle.
  std::uint64_t file_size() const;

 private:
  sqlite3* db_ = nullptr;
  pg_conn* pg_ = nullptr;
  std::filesystem::path path_;
};

class Statement {
 public:
  Statement(const Connection& c, std::string_view sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  // Parameters are 1-based, as in SQLite.
  Statement& bind(int i, std::int64_t v);
  Statement& bind(int i, int v) { return bind(i, static_cast<std::int64_t>(v)); }
  Statement& bind(int i, double v);  ///< NaN is stored as NULL (SQLite does so anyway)
  Statement& bind(int i, std::string_view v);
  Statement& bind(int i, const char* v) { return bind(i, std::string_view(v)); }
  Statement& bind(int i, const std::string& v) { return bind(i, std::string_view(v)); }
  Statement& bind_null(int i);

  /// Steps once: true when a row is available, false when done.
  bool step();
  /// Steps to completion (for statements without results).
  void run() {
    while (step()) {
    }
  }
  void reset();

  bool is_null(int col) const;
  std::int64_t int64(int col) const;
  double real(int col) const;  ///< NULL reads as NaN
  std::string text(int col) const;

 private:
  Statement& bind_pg(int i, std::string value, unsigned type_oid, bool null);
  const char* pg_value(int col) const;
  bool step_pg();
  void reset_pg();

  const Connection& c_;
  sqlite3_stmt* s_ = nullptr;
  // PostgreSQL: the statement with $N placeholders, its parameters as text (type OIDs given,
  // so the server need not guess), and the result of the last execution.
  std::string pg_sql_;
  std::vector<std::string> pg_params_;
  std::vector<unsigned> pg_types_;
  std::vector<char> pg_null_;
  pg_result* pg_result_ = nullptr;
  int pg_row_ = -1, pg_rows_ = 0;
};

/// A write transaction: BEGIN IMMEDIATE ... COMMIT on SQLite; on PostgreSQL BEGIN plus a
/// transaction-level advisory lock, so writers take turns as on SQLite (readers never wait).
/// Rolls back when destroyed uncommitted (an exception).
class Transaction {
 public:
  explicit Transaction(Connection& c);
  ~Transaction();
  void commit();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;

 private:
  Connection& c_;
  bool open_ = true;
};

/// The PostgreSQL pieces the backend-neutral code above calls (postgres.cpp).
namespace pg {
void finish(pg_conn* c);
void clear(pg_result* r);
/// Runs statements without parameters or results (several may be given, `;`-separated).
void exec(const Connection& c, const std::string& sql);
/// Rolls back an open transaction, never throws (for destructors).
void rollback_quietly(const Connection& c);
/// `?` and `?N` placeholders (outside quoted text) as `$N`; a bare `?` numbers one more than
/// the largest so far, as in SQLite.
std::string placeholders(std::string_view sql);
}  // namespace pg

/// One forward schema step: from version to_version - 1 to to_version.
struct Migration {
  int to_version;
  std::string description;
  std::function<void(Connection&)> apply;
};

/// The migrations this build knows, in order (the last one's to_version is kSchemaVersion).
const std::vector<Migration>& builtin_migrations();

/// 0 for a database without a schema_version table (empty or new), else MAX(version).
int read_schema_version(const Connection& c);

/// Applies every migration whose to_version exceeds the current version, each in its own
/// transaction together with its schema_version row (a failing step leaves the previous
/// version intact and throws). Throws InputError when the file's version is newer than the
/// last migration. Returns the version afterwards.
int migrate(Connection& c, std::span<const Migration> migrations);

/// Number of WAL recoveries SQLite reported on this thread so far (SQLITE_NOTICE_RECOVER_WAL:
/// a connection found a WAL left by a writer that did not close cleanly and rebuilt its index).
/// -1 when SQLite's log could not be hooked (it was initialized before this module).
int wal_recoveries_on_this_thread();

/// Current UTC time as ISO 8601 with milliseconds, e.g. 2026-12-13T00:10:00.123Z.
std::string utc_now();

}  // namespace pickplan::db::detail
