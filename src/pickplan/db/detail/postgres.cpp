// The PostgreSQL side of detail::Connection / Statement (libpq). Parameters and results travel
// as text: integers in decimal, doubles in their shortest round-trip form (the server's
// float8 output is shortest-exact too), so values come back bit for bit.
#include <libpq-fe.h>

#include <cctype>
#include <cstring>
#include <string>

#include "pickplan/db/detail/sqlite.hpp"

namespace pickplan::db::detail {

bool is_postgres_url(std::string_view s) {
  return s.rfind("postgresql://", 0) == 0 || s.rfind("postgres://", 0) == 0;
}

std::string redact_url(std::string_view url) {
  std::string out(url);
  // user:password@host
  const auto scheme = out.find("://");
  if (scheme != std::string::npos) {
    const auto start = scheme + 3;
    const auto at = out.find('@', start);
    const auto slash = out.find('/', start);
    if (at != std::string::npos && (slash == std::string::npos || at < slash)) {
      const auto colon = out.find(':', start);
      if (colon != std::string::npos && colon < at) out.replace(colon + 1, at - colon - 1, "***");
    }
  }
  // ?password=... / &password=...
  for (const char* key : {"?password=", "&password="}) {
    const auto p = out.find(key);
    if (p == std::string::npos) continue;
    const auto v = p + std::strlen(key);
    const auto e = out.find('&', v);
    out.replace(v, (e == std::string::npos ? out.size() : e) - v, "***");
  }
  return out;
}

namespace pg {

void finish(pg_conn* c) { PQfinish(c); }
void clear(pg_result* r) { PQclear(r); }

void exec(const Connection& c, const std::string& sql) {
  PGresult* r = PQexec(c.pg(), sql.c_str());
  const auto st = PQresultStatus(r);
  if (st != PGRES_COMMAND_OK && st != PGRES_TUPLES_OK) c.fail_pg(r, sql.substr(0, 60));
  PQclear(r);
}

void rollback_quietly(const Connection& c) {
  if (c.pg() && PQtransactionStatus(c.pg()) != PQTRANS_IDLE) PQclear(PQexec(c.pg(), "ROLLBACK"));
}

std::string placeholders(std::string_view sql) {
  std::string out;
  out.reserve(sql.size() + 8);
  int largest = 0;
  bool quoted = false;
  for (std::size_t i = 0; i < sql.size(); ++i) {
    const char ch = sql[i];
    if (ch == '\'') quoted = !quoted;
    if (quoted || ch != '?') {
      out += ch;
      continue;
    }
    std::size_t j = i + 1;
    int n = 0;
    while (j < sql.size() && std::isdigit(static_cast<unsigned char>(sql[j]))) {
      n = n * 10 + (sql[j] - '0');
      ++j;
    }
    if (j == i + 1) n = largest + 1;
    largest = std::max(largest, n);
    out += '$' + std::to_string(n);
    i = j - 1;
  }
  return out;
}

}  // namespace pg

Connection::Connection(const PostgresTarget& t) : path_(redact_url(t.url)) {
  // The URL's own settings win over these defaults: libpq expands dbname last.
  const std::string timeout = std::to_string(std::max(2, t.connect_timeout_s));
  const char* keys[] = {"connect_timeout", "application_name", "dbname", nullptr};
  const char* values[] = {timeout.c_str(), "pickplan", t.url.c_str(), nullptr};
  pg_ = PQconnectdbParams(keys, values, /*expand_dbname=*/1);
  if (pg_ == nullptr || PQstatus(pg_) != CONNECTION_OK) {
    std::string msg = pg_ ? PQerrorMessage(pg_) : "out of memory";
    while (!msg.empty() && std::isspace(static_cast<unsigned char>(msg.back()))) msg.pop_back();
    PQfinish(pg_);
    pg_ = nullptr;
    throw InputError(path_.string() + ": cannot connect to the PostgreSQL server (" + msg +
                     "); check that the server runs and the URL's host, port, user, password "
                     "and database name (create the database with `createdb NAME`)");
  }
  // Notices (e.g. "relation exists, skipping") are not the user's business.
  PQsetNoticeProcessor(pg_, [](void*, const char*) {}, nullptr);
  exec("SET lock_timeout = " + std::to_string(std::max(1, t.lock_timeout_ms)) +
       "; SET client_min_messages = warning; SET extra_float_digits = 1");
}

void Connection::fail_pg(pg_result* r, std::string_view what) const {
  const char* state = r ? PQresultErrorField(r, PG_DIAG_SQLSTATE) : nullptr;
  std::string msg = r ? PQresultErrorMessage(r) : "";
  if (msg.empty() && pg_) msg = PQerrorMessage(pg_);
  while (!msg.empty() && std::isspace(static_cast<unsigned char>(msg.back()))) msg.pop_back();
  const std::string code = state ? state : "";
  PQclear(r);
  const std::string p = path_.string();
  const std::string during = " (" + msg + ", during " + std::string(what) + ")";
  if (code.empty() || PQstatus(pg_) != CONNECTION_OK || code.rfind("08", 0) == 0 ||
      code.rfind("57P", 0) == 0) {
    throw InputError(p + ": lost the connection to the PostgreSQL server" + during +
                     "; check the server, then run again — the open transaction was rolled "
                     "back, nothing stored is lost");
  }
  if (code == "55P03") {
    throw InputError(p + ": another writer held the database for longer than the busy timeout" +
                     during + "; retry when the other writer is done");
  }
  if (code == "53100") {
    throw InputError(p + ": the server's disk is full" + during +
                     "; free space on the server and run again — nothing stored is lost");
  }
  if (code.rfind("42501", 0) == 0 || code.rfind("28", 0) == 0) {
    throw InputError(p + ": the server refused this user" + during +
                     "; grant it CREATE and write rights on the database (or pass another user)");
  }
  throw Error(p + ": PostgreSQL error " + code + " (" + msg + ") during " + std::string(what));
}

Statement& Statement::bind_pg(int i, std::string value, unsigned type_oid, bool null) {
  if (i < 1) throw Error("bind: parameter indexes are 1-based");
  const auto n = static_cast<std::size_t>(i);
  if (pg_params_.size() < n) {
    pg_params_.resize(n);
    pg_types_.resize(n, 0);
    pg_null_.resize(n, 1);
  }
  pg_params_[n - 1] = std::move(value);
  pg_types_[n - 1] = type_oid;
  pg_null_[n - 1] = null ? 1 : 0;
  return *this;
}

bool Statement::step_pg() {
  if (pg_result_ == nullptr) {
    std::vector<const char*> values(pg_params_.size());
    for (std::size_t k = 0; k < pg_params_.size(); ++k)
      values[k] = pg_null_[k] ? nullptr : pg_params_[k].c_str();
    std::vector<Oid> types(pg_types_.begin(), pg_types_.end());
    PGresult* r = PQexecParams(c_.pg(), pg_sql_.c_str(), static_cast<int>(values.size()),
                               types.empty() ? nullptr : types.data(),
                               values.empty() ? nullptr : values.data(), nullptr, nullptr, 0);
    const auto st = PQresultStatus(r);
    if (st != PGRES_COMMAND_OK && st != PGRES_TUPLES_OK) c_.fail_pg(r, pg_sql_.substr(0, 60));
    pg_result_ = r;
    pg_rows_ = st == PGRES_TUPLES_OK ? PQntuples(r) : 0;
    pg_row_ = -1;
  }
  if (pg_row_ + 1 < pg_rows_) {
    ++pg_row_;
    return true;
  }
  pg_row_ = pg_rows_;
  return false;
}

void Statement::reset_pg() {
  if (pg_result_) PQclear(pg_result_);
  pg_result_ = nullptr;
  pg_rows_ = 0;
  pg_row_ = -1;
  pg_params_.clear();
  pg_types_.clear();
  pg_null_.clear();
}

const char* Statement::pg_value(int col) const {
  if (pg_result_ == nullptr || pg_row_ < 0 || pg_row_ >= pg_rows_ || col < 0 ||
      col >= PQnfields(pg_result_)) {
    throw Error("statement result: no column " + std::to_string(col) + " in the current row");
  }
  if (PQgetisnull(pg_result_, pg_row_, col)) return nullptr;
  return PQgetvalue(pg_result_, pg_row_, col);
}

}  // namespace pickplan::db::detail
