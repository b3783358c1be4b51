#include "pickplan/db/detail/sqlite.hpp"

#include <algorithm>
#include <charconv>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <thread>

#include <unistd.h>

#include "pickplan/db/grasp_db.hpp"

namespace pickplan::db::detail {

namespace {

thread_local int t_wal_recoveries = 0;  // a per-thread count, not scratch

void on_sqlite_log(void*, int code, const char*) {
  if (code == SQLITE_NOTICE_RECOVER_WAL) ++t_wal_recoveries;
}

// SQLite's log must be configured before the library initializes: done at load time, before
// any connection of this process exists. When something initialized SQLite earlier the hook
// is missing and callers fall back to looking at the WAL file.
const bool g_log_hooked = sqlite3_config(SQLITE_CONFIG_LOG, on_sqlite_log, nullptr) == SQLITE_OK;

/// file: URI of a path, every byte outside [A-Za-z0-9/._~-] percent-encoded.
std::string file_uri(const std::filesystem::path& path) {
  static const char* hex = "0123456789ABCDEF";
  std::string out = "file:";
  for (const unsigned char ch : path.string()) {
    if (std::isalnum(ch) || ch == '/' || ch == '.' || ch == '_' || ch == '~' || ch == '-') {
      out += static_cast<char>(ch);
    } else {
      out += '%';
      out += hex[ch >> 4];
      out += hex[ch & 15];
    }
  }
  return out;
}

}  // namespace

int wal_recoveries_on_this_thread() { return g_log_hooked ? t_wal_recoveries : -1; }

Connection::Connection(const std::filesystem::path& path, int flags, bool immutable) : path_(path) {
  const std::string name = immutable ? file_uri(path) + "?immutable=1" : path.string();
  if (immutable) flags = SQLITE_OPEN_READONLY | SQLITE_OPEN_URI;
  const int rc = sqlite3_open_v2(name.c_str(), &db_, flags | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
    sqlite3_close_v2(db_);
    db_ = nullptr;
    throw InputError(path.string() + ": cannot open the database (" + msg +
                     "); check the path and its permissions");
  }
  sqlite3_extended_result_codes(db_, 1);
}

Connection::~Connection() { close(); }

void Connection::close() {
  if (db_) sqlite3_close_v2(db_);
  db_ = nullptr;
  if (pg_) pg::finish(pg_);
  pg_ = nullptr;
}

void Connection::remove_wal_left_by_a_close_race(const std::filesystem::path& path) {
  std::error_code ec;
  const std::filesystem::path wal = path.string() + "-wal";
  // Each process waits a different time so that two closers do not collide again.
  const unsigned jitter = static_cast<unsigned>(::getpid()) * 2654435761u;
  for (int attempt = 0; attempt < 3; ++attempt) {
    if (!std::filesystem::exists(wal, ec)) return;
    std::this_thread::sleep_for(std::chrono::microseconds(500 + (jitter >> (attempt * 8)) % 4000));
    sqlite3* db = nullptr;
    if (sqlite3_open_v2(path.string().c_str(), &db, SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX,
                        nullptr) == SQLITE_OK) {
      // A read opens the WAL; closing then checkpoints and removes it if this is the last
      // connection.
      sqlite3_exec(db, "PRAGMA query_only = 1; SELECT count(*) FROM sqlite_master", nullptr,
                   nullptr, nullptr);
    }
    sqlite3_close_v2(db);
  }
}

void Connection::fail(int rc, std::string_view what) const {
  const int primary = rc & 0xff;
  const std::string msg = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
  const std::string p = path_.string();
  const std::string during = " (" + msg + ", during " + std::string(what) + ")";
  if (primary == SQLITE_CORRUPT || primary == SQLITE_NOTADB) {
    throw InputError(p + ": the database file is corrupt" + during +
                     "; pickplan stops without writing to it — recover what is readable with "
                     "`sqlite3 " +
                     p + " .recover | sqlite3 recovered.db`, or restore a backup");
  }
  if (primary == SQLITE_BUSY || primary == SQLITE_LOCKED) {
    throw InputError(p +
                     ": the database stayed locked by another process for longer than the "
                     "busy timeout" +
                     during + "; retry when the other writer is done (`fuser " + p + "` names it)");
  }
  const int sys = db_ ? sqlite3_system_errno(db_) : 0;
  const bool no_space = sys == ENOSPC || sys == EDQUOT || rc == SQLITE_IOERR_SHMSIZE;
  if (primary == SQLITE_FULL || (primary == SQLITE_IOERR && no_space)) {
    throw InputError(p + ": the disk is full" + during +
                     "; free space (or pass a --db on another disk) and run again — the "
                     "transaction was rolled back, nothing stored is lost");
  }
  if (primary == SQLITE_READONLY || primary == SQLITE_CANTOPEN || primary == SQLITE_PERM) {
    throw InputError(p + ": cannot write the database" + during +
                     "; check the file's and the folder's permissions");
  }
  if (primary == SQLITE_IOERR) {
    throw InputError(p + ": the disk failed to read or write the database (SQLite I/O error " +
                     std::to_string(rc) + (sys != 0 ? ": " + std::string(std::strerror(sys)) : "") +
                     ", during " + std::string(what) +
                     "); check the disk (dmesg) and its free space, or pass a --db on another "
                     "disk");
  }
  throw Error(p + ": SQLite error " + std::to_string(rc) + " (" + msg + ") during " +
              std::string(what));
}

int Connection::retry_busy(int timeout_ms, const std::function<int()>& attempt) const {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  int wait_ms = 1;
  for (;;) {
    const int rc = attempt();
    const int primary = rc & 0xff;
    if ((primary != SQLITE_BUSY && primary != SQLITE_LOCKED) ||
        std::chrono::steady_clock::now() >= deadline) {
      return rc;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(wait_ms));
    wait_ms = std::min(wait_ms * 2, 50);
  }
}

std::uint64_t Connection::file_size() const {
  sqlite3_file* f = nullptr;
  if (sqlite3_file_control(db_, "main", SQLITE_FCNTL_FILE_POINTER, &f) != SQLITE_OK || !f ||
      !f->pMethods) {
    throw Error(path_.string() + ": no file handle for the database");
  }
  sqlite3_int64 size = 0;
  if (f->pMethods->xFileSize(f, &size) != SQLITE_OK || size < 0) {
    throw InputError(path_.string() + ": cannot read the file's size; check its permissions");
  }
  return static_cast<std::uint64_t>(size);
}

std::size_t Connection::read_file(void* buf, std::size_t n, std::int64_t offset) const {
  sqlite3_file* f = nullptr;
  if (sqlite3_file_control(db_, "main", SQLITE_FCNTL_FILE_POINTER, &f) != SQLITE_OK || !f ||
      !f->pMethods) {
    throw Error(path_.string() + ": no file handle for the database");
  }
  const int rc = f->pMethods->xRead(f, buf, static_cast<int>(n), offset);
  if (rc == SQLITE_OK) return n;
  if (rc == SQLITE_IOERR_SHORT_READ) {
    // The VFS zero-fills what it could not read; find the real length from the file size.
    sqlite3_int64 size = 0;
    if (f->pMethods->xFileSize(f, &size) != SQLITE_OK) size = 0;
    return size > offset ? static_cast<std::size_t>(size - offset) : 0;
  }
  throw InputError(path_.string() + ": cannot read the file (SQLite I/O error " +
                   std::to_string(rc) + "); check its permissions");
}

void Connection::exec(const std::string& sql) {
  if (pg_) return pg::exec(*this, sql);
  char* err = nullptr;
  const int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err);
  sqlite3_free(err);
  if (rc != SQLITE_OK) fail(rc, sql.substr(0, 60));
}

Statement::Statement(const Connection& c, std::string_view sql) : c_(c) {
  if (c.is_postgres()) {
    pg_sql_ = pg::placeholders(sql);
    return;
  }
  const int rc =
      sqlite3_prepare_v2(c.get(), sql.data(), static_cast<int>(sql.size()), &s_, nullptr);
  if (rc != SQLITE_OK) c.fail(rc, "prepare " + std::string(sql.substr(0, 60)));
}

Statement::~Statement() {
  if (s_) sqlite3_finalize(s_);
  if (pg_result_) pg::clear(pg_result_);
}

Statement& Statement::bind(int i, std::int64_t v) {
  if (c_.is_postgres()) return bind_pg(i, std::to_string(v), 20 /* int8 */, false);
  const int rc = sqlite3_bind_int64(s_, i, v);
  if (rc != SQLITE_OK) c_.fail(rc, "bind");
  return *this;
}

Statement& Statement::bind(int i, double v) {
  if (c_.is_postgres()) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip
    return bind_pg(i, std::string(buf, r.ptr), 701 /* float8 */, std::isnan(v));
  }
  const int rc = std::isnan(v) ? sqlite3_bind_null(s_, i) : sqlite3_bind_double(s_, i, v);
  if (rc != SQLITE_OK) c_.fail(rc, "bind");
  return *this;
}

Statement& Statement::bind(int i, std::string_view v) {
  if (c_.is_postgres()) return bind_pg(i, std::string(v), 25 /* text */, false);
  const int rc = sqlite3_bind_text(s_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
  if (rc != SQLITE_OK) c_.fail(rc, "bind");
  return *this;
}

Statement& Statement::bind_null(int i) {
  if (c_.is_postgres()) return bind_pg(i, {}, 0, true);
  const int rc = sqlite3_bind_null(s_, i);
  if (rc != SQLITE_OK) c_.fail(rc, "bind");
  return *this;
}

bool Statement::step() {
  if (c_.is_postgres()) return step_pg();
  const int rc = sqlite3_step(s_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  const std::string sql = sqlite3_sql(s_) ? sqlite3_sql(s_) : "";
  sqlite3_reset(s_);
  c_.fail(rc, sql.substr(0, 60));
}

void Statement::reset() {
  if (c_.is_postgres()) return reset_pg();
  sqlite3_reset(s_);
  sqlite3_clear_bindings(s_);
}

bool Statement::is_null(int col) const {
  if (c_.is_postgres()) return pg_value(col) == nullptr;
  return sqlite3_column_type(s_, col) == SQLITE_NULL;
}
std::int64_t Statement::int64(int col) const {
  if (c_.is_postgres()) {
    const char* v = pg_value(col);
    std::int64_t x = 0;
    if (v) std::from_chars(v, v + std::strlen(v), x);
    return x;
  }
  return sqlite3_column_int64(s_, col);
}
double Statement::real(int col) const {
  if (c_.is_postgres()) {
    const char* v = pg_value(col);
    if (!v) return std::nan("");
    double x = std::nan("");
    std::from_chars(v, v + std::strlen(v), x);
    return x;
  }
  return is_null(col) ? std::nan("") : sqlite3_column_double(s_, col);
}
std::string Statement::text(int col) const {
  if (c_.is_postgres()) {
    const char* v = pg_value(col);
    return v ? std::string(v) : std::string();
  }
  const auto* p = sqlite3_column_text(s_, col);
  const int n = sqlite3_column_bytes(s_, col);
  return p ? std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(n))
           : std::string();
}

Transaction::Transaction(Connection& c) : c_(c) {
  if (c_.is_postgres()) {
    c_.exec("BEGIN");
    try {
      c_.exec("SELECT pg_advisory_xact_lock(" + std::to_string(kApplicationId) + ")");
    } catch (...) {
      pg::rollback_quietly(c_);
      throw;
    }
    return;
  }
  c_.exec("BEGIN IMMEDIATE");
}

Transaction::~Transaction() {
  if (!open_) return;
  if (c_.is_postgres()) {
    pg::rollback_quietly(c_);
  } else {
    sqlite3_exec(c_.get(), "ROLLBACK", nullptr, nullptr, nullptr);
  }
}

void Transaction::commit() {
  c_.exec("COMMIT");
  open_ = false;
}

std::string utc_now() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[96];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms));
  return buf;
}

int read_schema_version(const Connection& c) {
  Statement has(c, c.is_postgres()
                       ? "SELECT 1 FROM information_schema.tables WHERE table_schema = "
                         "current_schema() AND table_name = 'schema_version'"
                       : "SELECT 1 FROM sqlite_schema WHERE type='table' AND name='schema_version'");
  if (!has.step()) return 0;
  Statement v(c, "SELECT MAX(version) FROM schema_version");
  if (!v.step() || v.is_null(0)) return 0;
  return static_cast<int>(v.int64(0));
}

int migrate(Connection& c, std::span<const Migration> migrations) {
  const int newest = migrations.empty() ? 0 : migrations.back().to_version;
  int version = read_schema_version(c);
  if (version > newest) {
    throw InputError(c.path().string() + ": the database has schema version " +
                     std::to_string(version) + ", newer than this pickplan knows (" +
                     std::to_string(newest) +
                     "); it was written by a newer pickplan: upgrade pickplan to read it");
  }
  for (const auto& m : migrations) {
    if (m.to_version <= version) continue;
    if (m.to_version != version + 1) {
      throw Error("db migrations: no step from schema version " + std::to_string(version) + " to " +
                  std::to_string(version + 1));
    }
    Transaction tx(c);
    // Re-read inside the write lock: another process may have migrated meanwhile.
    if (read_schema_version(c) >= m.to_version) {
      version = read_schema_version(c);
      continue;
    }
    m.apply(c);
    Statement ins(c, "INSERT INTO schema_version(version, applied_at, description) VALUES(?,?,?)");
    ins.bind(1, m.to_version).bind(2, utc_now()).bind(3, m.description).run();
    if (!c.is_postgres()) c.exec("PRAGMA application_id = " + std::to_string(kApplicationId));
    tx.commit();
    version = m.to_version;
  }
  return version;
}

namespace {

// Schema version 1, written once for both databases: @ID@ is the row id, @INT@ an integer,
// @REAL@ a double, @DESC@ a descending index key whose NULLs come last, @PG@ a line only
// PostgreSQL gets. On SQLite, doubles that must round-trip bit-exactly (including -0.0) are
// in columns declared without a type: SQLite stores integral values of REAL-affinity columns
// as integers and -0.0 would come back as +0.0. On PostgreSQL ids are identity columns and
// doubles double precision (its text form round-trips bit-exactly, -0 included); NaN is
// NULL on both. Vectors are JSON arrays (shortest round-trip decimal). pickplan_meta marks a
// PostgreSQL database as pickplan's (SQLite: PRAGMA application_id).
constexpr const char* kSchemaV1 = R"sql(
CREATE TABLE schema_version(
  version @INT@ NOT NULL PRIMARY KEY,
  applied_at TEXT NOT NULL,
  description TEXT NOT NULL);
@PG@CREATE TABLE pickplan_meta(key TEXT NOT NULL PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE objects(
  id @ID@,
  hash TEXT NOT NULL UNIQUE,
  name TEXT NOT NULL,
  source_path TEXT NOT NULL,
  unit TEXT NOT NULL,
  triangles @INT@ NOT NULL,
  has_mass_properties @INT@ NOT NULL,
  volume @REAL@, density @REAL@, mass @REAL@,
  center_of_mass TEXT NOT NULL,
  inertia TEXT NOT NULL,
  created_at TEXT NOT NULL);
CREATE INDEX objects_name ON objects(name);
CREATE TABLE hands(
  id @ID@,
  name TEXT NOT NULL,
  file_hash TEXT NOT NULL,
  file_path TEXT NOT NULL,
  joint_names TEXT NOT NULL,
  created_at TEXT NOT NULL,
  UNIQUE(name, file_hash));
CREATE TABLE runs(
  id @ID@,
  object_id @INT@ NOT NULL REFERENCES objects(id),
  hand_id @INT@ NOT NULL REFERENCES hands(id),
  planner TEXT NOT NULL,
  settings TEXT NOT NULL,
  seed @INT@ NOT NULL,
  status TEXT NOT NULL CHECK(status IN ('running', 'ok', 'timeout', 'no_result')),
  started_at TEXT NOT NULL,
  finished_at TEXT,
  attempts @INT@ NOT NULL DEFAULT 1,
  time_s @REAL@,
  timings TEXT NOT NULL DEFAULT '{}',
  candidates @INT@ NOT NULL DEFAULT 0,
  evaluated @INT@ NOT NULL DEFAULT 0,
  force_closure @INT@ NOT NULL DEFAULT 0,
  distinct_fc @INT@ NOT NULL DEFAULT 0,
  UNIQUE(object_id, hand_id, planner, settings, seed));
CREATE TABLE grasps(
  id @ID@,
  run_id @INT@ NOT NULL REFERENCES runs(id) ON DELETE CASCADE,
  object_id @INT@ NOT NULL REFERENCES objects(id),
  hand_id @INT@ NOT NULL REFERENCES hands(id),
  candidate_index @INT@ NOT NULL,
  grasp_type TEXT NOT NULL,
  start_point TEXT NOT NULL,
  approach TEXT NOT NULL,
  roll @REAL@,
  preshape TEXT NOT NULL,
  preshape_q TEXT NOT NULL,
  final_q TEXT NOT NULL,
  pose TEXT NOT NULL,
  contacts TEXT NOT NULL,
  force_closure @INT@ NOT NULL,
  epsilon @REAL@,
  norm TEXT NOT NULL,
  volume @REAL@,
  robust_epsilon @REAL@,
  robust_samples @INT@ NOT NULL,
  created_at TEXT NOT NULL,
  UNIQUE(run_id, candidate_index, pose));
CREATE INDEX grasps_object_quality ON grasps(object_id, force_closure DESC, epsilon @DESC@);
CREATE INDEX grasps_hand ON grasps(hand_id);
@PG@CREATE INDEX grasps_run ON grasps(run_id);
)sql";

/// kSchemaV1 for one database.
std::string schema_v1(bool postgres) {
  std::string out;
  std::string_view in = kSchemaV1;
  const std::pair<std::string_view, std::string_view> words[] = {
      {"@ID@", postgres ? "BIGINT GENERATED BY DEFAULT AS IDENTITY PRIMARY KEY"
                        : "INTEGER PRIMARY KEY"},
      {"@INT@", postgres ? "BIGINT" : "INTEGER"},
      {" @REAL@", postgres ? " DOUBLE PRECISION" : ""},
      {"@DESC@", postgres ? "DESC NULLS LAST" : "DESC"},
      {"@PG@", ""},
  };
  bool skip_line = false;  // an @PG@ line on SQLite
  for (std::size_t i = 0; i < in.size();) {
    if (in[i] == '\n') {
      if (!skip_line) out += '\n';
      skip_line = false;
      ++i;
      continue;
    }
    bool replaced = false;
    for (const auto& [token, value] : words) {
      if (in.substr(i, token.size()) != token) continue;
      if (token == "@PG@" && !postgres) skip_line = true;
      if (!skip_line) out += value;
      i += token.size();
      replaced = true;
      break;
    }
    if (!replaced) {
      if (!skip_line) out += in[i];
      ++i;
    }
  }
  return out;
}

}  // namespace

const std::vector<Migration>& builtin_migrations() {
  static const std::vector<Migration> m = {
      {1, "objects, hands, runs, grasps",
       [](Connection& c) {
         c.exec(schema_v1(c.is_postgres()));
         if (!c.is_postgres()) return;
         c.exec("INSERT INTO pickplan_meta(key, value) VALUES('application_id', '" +
                std::to_string(kApplicationId) + "')");
       }},
  };
  return m;
}

}  // namespace pickplan::db::detail
