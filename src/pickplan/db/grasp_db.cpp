#include "pickplan/db/grasp_db.hpp"

#include <unistd.h>

#include <array>
#include <chrono>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "pickplan/core/input_file.hpp"
#include "pickplan/db/detail/codec.hpp"
#include "pickplan/db/detail/file_checks.hpp"
#include "pickplan/db/detail/sha256.hpp"
#include "pickplan/db/detail/sqlite.hpp"
#include "pickplan/geometry/mass_properties.hpp"
#include "pickplan/geometry/validate.hpp"

namespace pickplan::db {

namespace fs = std::filesystem;
using detail::Connection;
using detail::array_text;
using detail::can_write;
using detail::contacts_text;
using detail::folder_of;
using detail::pose_text;
using detail::text_contacts;
using detail::text_doubles;
using detail::text_pose;
using detail::text_vec;
using detail::Statement;
using detail::Transaction;
using nlohmann::json;

std::string display_name(const std::string& db) {
  return detail::is_postgres_url(db) ? detail::redact_url(db) : db;
}

// ---------------------------------------------------------------------------------- hashes

std::string sha256_hex(std::string_view bytes) {
  detail::Sha256 h;
  h.update(bytes);
  return h.hex_digest();
}

std::string mesh_content_hash(const geometry::TriangleMesh& mesh) {
  detail::Sha256 h;
  h.update("pickplan-mesh-v1");
  const std::uint64_t n = mesh.num_triangles();
  std::uint8_t nb[8];
  for (int i = 0; i < 8; ++i) nb[i] = static_cast<std::uint8_t>(n >> (8 * i));
  h.update(nb, 8);
  std::array<std::uint8_t, 72> buf;
  for (std::size_t f = 0; f < mesh.num_triangles(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const auto& p = mesh.corner(f, k);
      for (int d = 0; d < 3; ++d) {
        const double x = p[d] == 0.0 ? 0.0 : p[d];  // -0 → +0
        std::uint64_t u;
        std::memcpy(&u, &x, 8);
        for (int i = 0; i < 8; ++i)
          buf[(3 * k + d) * 8 + i] = static_cast<std::uint8_t>(u >> (8 * i));
      }
    }
    h.update(buf.data(), buf.size());
  }
  return h.hex_digest();
}

namespace {

std::string slurp(const fs::path& p) { return read_regular_file(p, "hand"); }

}  // namespace

ObjectRecord make_object_record(const geometry::TriangleMesh& mesh, std::string name,
                                std::string source_path, std::string unit, double density) {
  if (mesh.empty()) throw InputError("object '" + name + "': the mesh has no triangles");
  if (!mesh.all_finite()) throw InputError("object '" + name + "': the mesh has NaN/Inf vertices");
  ObjectRecord r;
  r.hash = mesh_content_hash(mesh);
  r.name = std::move(name);
  r.source_path = std::move(source_path);
  r.unit = std::move(unit);
  r.triangles = static_cast<std::int64_t>(mesh.num_triangles());
  const double nan = std::nan("");
  r.volume = r.density = r.mass = nan;
  r.center_of_mass = Vec3::Constant(nan);
  r.inertia = Eigen::Matrix3d::Constant(nan);
  if (geometry::validate_mesh(mesh).solid) {
    try {
      const auto mp = geometry::compute_mass_properties(mesh, density);
      if (mp.volume > 0) {
        r.has_mass_properties = true;
        r.volume = mp.volume;
        r.density = mp.density;
        r.mass = mp.mass;
        r.center_of_mass = mp.center_of_mass;
        r.inertia = mp.inertia;
      }
    } catch (const InputError&) {
      // zero volume: left out (NaN)
    }
  }
  return r;
}

ObjectRecord make_object_record(const geometry::MeshLoadResult& loaded, const fs::path& source,
                                double density) {
  return make_object_record(loaded.mesh, source.stem().string(), source.string(),
                            std::string(geometry::to_string(loaded.unit_assumed)), density);
}

HandRecord make_hand_record(const hand::HandModel& hand) {
  HandRecord r;
  r.name = hand.name;
  r.file_path = hand.yaml.string();
  detail::Sha256 h;
  h.update("pickplan-hand-v1\nyaml\n");
  if (!hand.yaml.empty()) h.update(slurp(hand.yaml));
  h.update("\nurdf\n");
  if (!hand.kinematics.source.empty() && fs::exists(hand.kinematics.source)) {
    h.update(slurp(hand.kinematics.source));
  }
  r.file_hash = h.hex_digest();
  for (const int j : hand.kinematics.q_joints)
    r.joint_names.push_back(hand.kinematics.joints[j].name);
  return r;
}

// ------------------------------------------------------------------------- JSON encodings

namespace {

json vec_json(const Vec3& v) { return json::array({v.x(), v.y(), v.z()}); }

Vec3 json_vec(const json& j) {
  Vec3 v;
  for (int i = 0; i < 3; ++i) v[i] = j.at(i).is_null() ? std::nan("") : j.at(i).get<double>();
  return v;
}

std::vector<double> json_doubles(const json& j) {
  std::vector<double> v;
  v.reserve(j.size());
  for (const auto& x : j) v.push_back(x.is_null() ? std::nan("") : x.get<double>());
  return v;
}

/// Parses a JSON column and converts it with `f`; a damaged value is an InputError naming the
/// column (the file was edited or damaged), not an internal error.
template <class F>
auto stored_json(const std::string& text, std::string_view column, F f) -> decltype(f(json())) {
  try {
    return f(json::parse(text));
  } catch (const std::exception& e) {
    throw InputError("database column " + std::string(column) + ": damaged value '" +
                     text.substr(0, 80) + "' (" + e.what() +
                     "); the file was edited or damaged: restore it or plan again");
  }
}

std::vector<std::string> string_list(const json& j) { return j.get<std::vector<std::string>>(); }

std::string canonical_json(const std::string& text, std::string_view what, bool object_only) {
  json j;
  try {
    j = json::parse(text.empty() ? std::string("{}") : text);
  } catch (const json::exception& e) {
    throw InputError(std::string(what) + ": not valid JSON (" + e.what() +
                     "); pass a JSON object such as {\"n\": 100}");
  }
  if (object_only && !j.is_object()) {
    throw InputError(std::string(what) + ": expected a JSON object, got " + j.type_name());
  }
  return j.dump();  // nlohmann objects are key-sorted: a canonical form
}

bool finite(const Vec3& v) { return v.allFinite(); }
bool finite(const std::vector<double>& v) {
  for (const double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

void check_grasp(const grasp::Grasp& g, std::size_t index) {
  const std::string where =
      "grasp " + std::to_string(index) + " (candidate " + std::to_string(g.candidate_index) + "): ";
  if (!g.pose.matrix().allFinite()) throw InputError(where + "pose has NaN/Inf");
  if (!finite(g.start_point) || !finite(g.approach) || !std::isfinite(g.roll)) {
    throw InputError(where + "start_point, approach or roll has NaN/Inf");
  }
  if (!finite(g.preshape_q) || !finite(g.final_q)) {
    throw InputError(where + "preshape_q or final_q has NaN/Inf");
  }
  for (const auto& c : g.contacts) {
    if (!finite(c.point) || !finite(c.normal)) throw InputError(where + "a contact has NaN/Inf");
  }
}

std::string status_text(Status s) { return std::string(to_string(s)); }

Status text_status(const std::string& s) {
  if (s == "timeout") return Status::kTimeout;
  if (s == "no_result") return Status::kNoResult;
  return Status::kOk;
}

}  // namespace

// ------------------------------------------------------------------------------------ Impl

struct GraspDatabase::Impl {
  Connection conn;
  bool read_only;
  int version = 0;
  std::unique_ptr<Statement> insert_grasp, find_grasp, run_info;

  /// Runs this handle began or resumed and has not finished: another writer may finish them
  /// meanwhile (two identical plans at once), which add_grasps and finish_run then accept.
  std::set<std::int64_t> own_runs;

  /// The file was accepted (open() returned) on a connection that may write the folder: the
  /// close then makes sure no -wal/-shm is left behind by a close race.
  bool tidy_on_close = false;

  Impl(const fs::path& p, int flags, bool immutable, bool ro)
      : conn(p, flags, immutable), read_only(ro) {}
  Impl(const detail::PostgresTarget& t, bool ro) : conn(t), read_only(ro) {}
  ~Impl() {
    insert_grasp.reset();
    find_grasp.reset();
    run_info.reset();
    const fs::path p = conn.path();
    conn.close();
    if (tidy_on_close) Connection::remove_wal_left_by_a_close_race(p);
  }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  struct RunInfo {
    std::int64_t object_id, hand_id;
    std::string status, planner, settings, hand_name;
    std::uint64_t seed;
  };

  RunInfo load_run_info(std::int64_t run_id) {
    if (!run_info) {
      run_info = std::make_unique<Statement>(
          conn,
          "SELECT r.object_id, r.hand_id, r.status, r.planner, r.settings, r.seed, h.name "
          "FROM runs r JOIN hands h ON h.id = r.hand_id WHERE r.id = ?");
    }
    auto& s = *run_info;
    s.reset();
    s.bind(1, run_id);
    if (!s.step()) {
      s.reset();
      throw InputError(conn.path().string() + ": no planner run with id " + std::to_string(run_id) +
                       "; begin_run returns the id to use");
    }
    RunInfo r{s.int64(0),
              s.int64(1),
              s.text(2),
              s.text(3),
              s.text(4),
              s.text(6),
              static_cast<std::uint64_t>(s.int64(5))};
    s.reset();
    return r;
  }

  std::int64_t insert(const RunInfo& run, std::int64_t run_id, const grasp::Grasp& g,
                      std::size_t index) {
    check_grasp(g, index);
    const std::string where = "grasp " + std::to_string(index) + ": ";
    if (!g.hand.empty() && g.hand != run.hand_name) {
      throw InputError(where + "hand '" + g.hand + "' differs from the run's hand '" +
                       run.hand_name + "'");
    }
    if (!g.planner.empty() && g.planner != run.planner) {
      throw InputError(where + "planner '" + g.planner + "' differs from the run's planner '" +
                       run.planner + "'");
    }
    if (!g.planner_settings.empty() &&
        canonical_json(g.planner_settings, "grasp planner_settings", false) != run.settings) {
      throw InputError(where + "planner_settings differ from the run's settings " + run.settings);
    }
    if (g.seed != 0 && g.seed != run.seed) {
      throw InputError(where + "seed " + std::to_string(g.seed) + " differs from the run's seed " +
                       std::to_string(run.seed));
    }
    if (!insert_grasp) {
      insert_grasp = std::make_unique<Statement>(
          conn,
          "INSERT INTO grasps(run_id, object_id, hand_id, candidate_index, grasp_type, "
          "start_point, approach, roll, preshape, preshape_q, final_q, pose, contacts, "
          "force_closure, epsilon, norm, volume, robust_epsilon, robust_samples, created_at) "
          "VALUES(?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?) "
          "ON CONFLICT(run_id, candidate_index, pose) DO NOTHING RETURNING id");
      find_grasp = std::make_unique<Statement>(
          conn, "SELECT id FROM grasps WHERE run_id = ? AND candidate_index = ? AND pose = ?");
    }
    const std::string pose = pose_text(g.pose);
    auto& s = *insert_grasp;
    s.reset();
    s.bind(1, run_id)
        .bind(2, run.object_id)
        .bind(3, run.hand_id)
        .bind(4, g.candidate_index)
        .bind(5, g.grasp_type)
        .bind(6, array_text(g.start_point))
        .bind(7, array_text(g.approach))
        .bind(8, g.roll)
        .bind(9, g.preshape)
        .bind(10, array_text(g.preshape_q))
        .bind(11, array_text(g.final_q))
        .bind(12, pose)
        .bind(13, contacts_text(g.contacts))
        .bind(14, g.quality.force_closure ? 1 : 0)
        .bind(15, g.quality.epsilon)
        .bind(16, g.quality.norm)
        .bind(17, g.quality.volume)
        .bind(18, g.quality.robust_epsilon)
        .bind(19, g.quality.robust_samples)
        .bind(20, detail::utc_now());
    if (s.step()) {
      const std::int64_t id = s.int64(0);
      s.run();
      s.reset();
      return id;
    }
    s.reset();
    auto& f = *find_grasp;
    f.reset();
    f.bind(1, run_id).bind(2, g.candidate_index).bind(3, pose);
    if (!f.step()) throw Error("grasp insert conflicted but the stored grasp was not found");
    const std::int64_t id = f.int64(0);
    f.reset();
    return id;
  }

  void require_writable() const {
    if (read_only) {
      throw Error(conn.path().string() + ": the database was opened read-only");
    }
  }
};

// --------------------------------------------------------------------------------- opening

GraspDatabase::GraspDatabase(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
GraspDatabase::~GraspDatabase() = default;
GraspDatabase::GraspDatabase(GraspDatabase&&) noexcept = default;
GraspDatabase& GraspDatabase::operator=(GraspDatabase&&) noexcept = default;

namespace {

/// The tables of schema version 1: a database holding any of them without pickplan's mark is
/// another application's.
constexpr const char* kOurTables =
    "('schema_version', 'pickplan_meta', 'objects', 'hands', 'runs', 'grasps')";

}  // namespace

GraspDatabase GraspDatabase::open_postgres(const std::string& url, OpenMode mode,
                                           const OpenSettings& settings) {
  detail::PostgresTarget t;
  t.url = url;
  t.lock_timeout_ms = settings.busy_timeout_ms;
  auto impl = std::make_unique<Impl>(t, mode == OpenMode::kReadOnly);
  auto& c = impl->conn;
  // kNormal as on SQLite's WAL: a commit is durable against the client dying at once, and
  // against the server's machine failing after a fraction of a second; kFull waits for the
  // flush to disk at every commit.
  c.exec(settings.synchronous == Synchronous::kFull ? "SET synchronous_commit = on"
                                                    : "SET synchronous_commit = off");
  const std::string where = c.path().string();
  std::int64_t ours = 0, marked = 0;
  {
    Statement s(c, std::string("SELECT COUNT(*) FROM information_schema.tables WHERE "
                               "table_schema = current_schema() AND table_name IN ") +
                       kOurTables);
    s.step();
    ours = s.int64(0);
  }
  if (ours > 0) {
    Statement s(c, "SELECT COUNT(*) FROM information_schema.tables WHERE table_schema = "
                   "current_schema() AND table_name = 'pickplan_meta'");
    s.step();
    if (s.int64(0) > 0) {
      Statement m(c, "SELECT value FROM pickplan_meta WHERE key = 'application_id'");
      marked = m.step() && m.text(0) == std::to_string(kApplicationId) ? 1 : 0;
    }
    if (marked == 0) {
      throw InputError(where + ": the database holds tables named like pickplan's (objects, "
                       "hands, runs, grasps) of another application; give pickplan a database "
                       "of its own (`createdb grasps`) or another schema (?options=-csearch_path=NAME)");
    }
  }
  const int found = ours > 0 ? detail::read_schema_version(c) : 0;
  if (found == 0 && mode != OpenMode::kCreate) {
    throw InputError(where + ": no pickplan grasp database in this PostgreSQL database yet; "
                     "create one by planning with --db " + where);
  }
  if (mode == OpenMode::kReadOnly) {
    if (found < kSchemaVersion) {
      throw InputError(where + ": schema version " + std::to_string(found) +
                       " is older than this pickplan's (" + std::to_string(kSchemaVersion) +
                       "); open it once with a writing command to upgrade it");
    }
    if (found > kSchemaVersion) {
      throw InputError(where + ": the database has schema version " + std::to_string(found) +
                       ", newer than this pickplan knows (" + std::to_string(kSchemaVersion) +
                       "); upgrade pickplan to read it");
    }
    c.exec("SET default_transaction_read_only = on");
    impl->version = found;
  } else {
    impl->version = detail::migrate(c, detail::builtin_migrations());
  }
  return GraspDatabase(std::move(impl));
}

GraspDatabase GraspDatabase::open(const fs::path& path, OpenMode mode,
                                  const OpenSettings& settings) {
  const std::string p = path.string();
  if (detail::is_postgres_url(p)) return open_postgres(p, mode, settings);
  std::error_code ec;
  const bool exists = fs::exists(path, ec);
  if (exists && !fs::is_regular_file(path, ec)) {
    throw InputError(p + ": not a regular file; pass a database file path");
  }
  std::uintmax_t size = exists ? fs::file_size(path, ec) : 0;
  if (!exists && mode != OpenMode::kCreate) {
    throw InputError(p +
                     ": no grasp database here; pass --db FILE (or set PICKPLAN_DB), or "
                     "create one by planning with --db");
  }
  if (exists && size == 0 && mode != OpenMode::kCreate) {
    throw InputError(p + ": the file is empty, not a grasp database; pass another --db");
  }
  const fs::path wal = p + "-wal";
  const bool wal_exists = fs::exists(wal, ec);
  const std::uintmax_t wal_bytes = wal_exists ? fs::file_size(wal, ec) : 0;
  const bool ro = mode == OpenMode::kReadOnly;
  // Readers open read-write with query_only where they may write the folder: SQLite then
  // removes the -wal/-shm files when the last connection closes, as for a writer. Where they
  // may not, a WAL file already there is read read-only; without one the file is immutable.
  int flags = SQLITE_OPEN_READWRITE | (mode == OpenMode::kCreate ? SQLITE_OPEN_CREATE : 0);
  bool immutable = false;
  if (ro && !(can_write(path) && can_write(folder_of(path)))) {
    flags = SQLITE_OPEN_READONLY;
    immutable = !wal_exists;
  }
  auto impl = std::make_unique<Impl>(path, flags, immutable, ro);
  auto& c = impl->conn;
  sqlite3_busy_timeout(c.get(), settings.busy_timeout_ms);
  // Until the file is accepted nothing may reach it: no writes, and no checkpoint of a WAL
  // that another writer left when this connection closes.
  c.exec("PRAGMA query_only = 1");
  if (wal_bytes > 0) sqlite3_db_config(c.get(), SQLITE_DBCONFIG_NO_CKPT_ON_CLOSE, 1, nullptr);
  const int recoveries_before = detail::wal_recoveries_on_this_thread();
  int found_version = 0;
  if (exists && size > 0) {
    check_header(c, std::chrono::milliseconds(500));
    found_version = inspect(c);
    if (found_version == 0 && mode != OpenMode::kCreate) {
      throw InputError(p + ": an empty SQLite file (no tables), not a grasp database yet; " +
                       "create the database by planning with --db");
    }
    if (ro && found_version < kSchemaVersion) {
      throw InputError(p + ": schema version " + std::to_string(found_version) +
                       " is older than this pickplan's (" + std::to_string(kSchemaVersion) +
                       "); open it once with a writing command to upgrade it");
    }
  }
  if (ro) {
    impl->version = found_version;
  } else {
    // quick_check reads every page: always on small files, on large ones only after a writer
    // died (its WAL had to be recovered by this open).
    const int recoveries = detail::wal_recoveries_on_this_thread();
    const bool recovered = recoveries < 0 ? wal_bytes > 0 : recoveries > recoveries_before;
    if (found_version > 0 && (size <= settings.quick_check_max_bytes || recovered)) {
      require_intact(c);
    }
    c.exec("PRAGMA query_only = 0");
    std::string journal;
    const int rc = c.retry_busy(settings.busy_timeout_ms, [&] {
      sqlite3_stmt* st = nullptr;
      int r = sqlite3_prepare_v2(c.get(), "PRAGMA journal_mode = WAL", -1, &st, nullptr);
      if (r == SQLITE_OK) {
        r = sqlite3_step(st);
        if (r == SQLITE_ROW) {
          const auto* t = sqlite3_column_text(st, 0);
          journal = t ? reinterpret_cast<const char*>(t) : "";
          r = SQLITE_OK;
        }
      }
      sqlite3_finalize(st);
      return r;
    });
    if (rc != SQLITE_OK) c.fail(rc, "PRAGMA journal_mode = WAL");
    if (journal != "wal") {
      throw InputError(p + ": cannot switch the database to WAL mode (journal_mode " + journal +
                       "); put it on a local file system");
    }
    c.exec(settings.synchronous == Synchronous::kFull ? "PRAGMA synchronous = FULL"
                                                      : "PRAGMA synchronous = NORMAL");
    c.exec("PRAGMA foreign_keys = ON");
    impl->version = detail::migrate(c, detail::builtin_migrations());
  }
  sqlite3_db_config(c.get(), SQLITE_DBCONFIG_NO_CKPT_ON_CLOSE, 0, nullptr);
  c.exec("PRAGMA temp_store = MEMORY; PRAGMA cache_size = -32768");  // 32 MiB
  impl->tidy_on_close = (flags & SQLITE_OPEN_READWRITE) != 0;
  return GraspDatabase(std::move(impl));
}

const fs::path& GraspDatabase::path() const { return impl_->conn.path(); }
int GraspDatabase::schema_version() const { return impl_->version; }

bool GraspDatabase::is_postgres() const { return impl_->conn.is_postgres(); }

std::string GraspDatabase::integrity_check() const {
  if (impl_->conn.is_postgres()) {
    // The server keeps pages and constraints intact; what is left to check is that every
    // grasp's object and hand are its run's.
    Statement s(impl_->conn,
                "SELECT COUNT(*) FROM grasps g JOIN runs r ON r.id = g.run_id "
                "WHERE g.object_id <> r.object_id OR g.hand_id <> r.hand_id");
    s.step();
    const auto bad = s.int64(0);
    return bad == 0 ? "ok"
                    : std::to_string(bad) + " grasps whose object or hand is not their run's";
  }
  Statement s(impl_->conn, "PRAGMA integrity_check");
  std::string out;
  while (s.step()) out += (out.empty() ? "" : "\n") + s.text(0);
  return out;
}

// --------------------------------------------------------------------------- objects, hands

std::int64_t GraspDatabase::upsert_object(const ObjectRecord& o) {
  impl_->require_writable();
  if (o.hash.size() != 64) {
    throw InputError("object '" + o.name + "': hash must be 64 hex digits (mesh_content_hash)");
  }
  auto& c = impl_->conn;
  Transaction tx(c);
  {
    Statement f(c, "SELECT id FROM objects WHERE hash = ?");
    f.bind(1, o.hash);
    if (f.step()) return f.int64(0);  // tx rolls back: nothing written
  }
  json inertia = json::array();
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) inertia.push_back(o.inertia(r, k));
  Statement s(c,
              "INSERT INTO objects(hash, name, source_path, unit, triangles, has_mass_properties, "
              "volume, density, mass, center_of_mass, inertia, created_at) "
              "VALUES(?,?,?,?,?,?,?,?,?,?,?,?) RETURNING id");
  s.bind(1, o.hash)
      .bind(2, o.name)
      .bind(3, o.source_path)
      .bind(4, o.unit)
      .bind(5, o.triangles)
      .bind(6, o.has_mass_properties ? 1 : 0)
      .bind(7, o.volume)
      .bind(8, o.density)
      .bind(9, o.mass)
      .bind(10, vec_json(o.center_of_mass).dump())
      .bind(11, inertia.dump())
      .bind(12, detail::utc_now());
  s.step();
  const std::int64_t id = s.int64(0);
  s.run();
  tx.commit();
  return id;
}

namespace {

ObjectRecord read_object(const Statement& s) {
  ObjectRecord o;
  o.id = s.int64(0);
  o.hash = s.text(1);
  o.name = s.text(2);
  o.source_path = s.text(3);
  o.unit = s.text(4);
  o.triangles = s.int64(5);
  o.has_mass_properties = s.int64(6) != 0;
  o.volume = s.real(7);
  o.density = s.real(8);
  o.mass = s.real(9);
  const auto in = stored_json(s.text(11), "objects.inertia", [](const json& j) {
    auto v = json_doubles(j);
    if (v.size() != 9) throw std::runtime_error("expected 9 numbers");
    return v;
  });
  o.center_of_mass = stored_json(s.text(10), "objects.center_of_mass", json_vec);
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) o.inertia(r, k) = in.at(3 * r + k);
  return o;
}

constexpr const char* kObjectCols =
    "SELECT id, hash, name, source_path, unit, triangles, has_mass_properties, volume, density, "
    "mass, center_of_mass, inertia FROM objects";

}  // namespace

std::optional<ObjectRecord> GraspDatabase::object(std::int64_t id) const {
  Statement s(impl_->conn, std::string(kObjectCols) + " WHERE id = ?");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return read_object(s);
}

std::vector<ObjectRecord> GraspDatabase::objects() const {
  Statement s(impl_->conn, std::string(kObjectCols) + " ORDER BY id");
  std::vector<ObjectRecord> out;
  while (s.step()) out.push_back(read_object(s));
  return out;
}

std::int64_t GraspDatabase::upsert_hand(const HandRecord& h) {
  impl_->require_writable();
  if (h.name.empty()) throw InputError("hand record: empty name");
  auto& c = impl_->conn;
  Transaction tx(c);
  {
    Statement f(c, "SELECT id FROM hands WHERE name = ? AND file_hash = ?");
    f.bind(1, h.name).bind(2, h.file_hash);
    if (f.step()) return f.int64(0);
  }
  Statement s(c,
              "INSERT INTO hands(name, file_hash, file_path, joint_names, created_at) "
              "VALUES(?,?,?,?,?) RETURNING id");
  s.bind(1, h.name)
      .bind(2, h.file_hash)
      .bind(3, h.file_path)
      .bind(4, json(h.joint_names).dump())
      .bind(5, detail::utc_now());
  s.step();
  const std::int64_t id = s.int64(0);
  s.run();
  tx.commit();
  return id;
}

std::optional<HandRecord> GraspDatabase::hand(std::int64_t id) const {
  Statement s(impl_->conn,
              "SELECT id, name, file_hash, file_path, joint_names FROM hands WHERE id = ?");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  HandRecord h;
  h.id = s.int64(0);
  h.name = s.text(1);
  h.file_hash = s.text(2);
  h.file_path = s.text(3);
  h.joint_names = stored_json(s.text(4), "hands.joint_names", string_list);
  return h;
}

// -------------------------------------------------------------------------------------- runs

namespace {

constexpr const char* kRunCols =
    "SELECT r.id, r.object_id, r.hand_id, o.name, h.name, r.planner, r.settings, r.seed, "
    "r.status, r.started_at, r.finished_at, r.attempts, r.time_s, r.timings, r.candidates, "
    "r.evaluated, r.force_closure, r.distinct_fc, "
    "(SELECT COUNT(*) FROM grasps g WHERE g.run_id = r.id) "
    "FROM runs r JOIN objects o ON o.id = r.object_id JOIN hands h ON h.id = r.hand_id";

PlannerRun read_run(const Statement& s) {
  PlannerRun r;
  r.id = s.int64(0);
  r.object_id = s.int64(1);
  r.hand_id = s.int64(2);
  r.object_name = s.text(3);
  r.hand_name = s.text(4);
  r.planner = s.text(5);
  r.settings_json = s.text(6);
  r.seed = static_cast<std::uint64_t>(s.int64(7));
  r.status = s.text(8);
  r.started_at = s.text(9);
  r.finished_at = s.text(10);
  r.attempts = static_cast<int>(s.int64(11));
  r.summary.status = text_status(r.status);
  r.summary.time_s = s.real(12);
  r.summary.timings_json = s.text(13);
  r.summary.candidates = s.int64(14);
  r.summary.evaluated = s.int64(15);
  r.summary.force_closure = s.int64(16);
  r.summary.distinct_fc = s.int64(17);
  r.grasp_count = s.int64(18);
  return r;
}

}  // namespace

std::optional<PlannerRun> GraspDatabase::run(std::int64_t run_id) const {
  Statement s(impl_->conn, std::string(kRunCols) + " WHERE r.id = ?");
  s.bind(1, run_id);
  if (!s.step()) return std::nullopt;
  return read_run(s);
}

std::vector<PlannerRun> GraspDatabase::runs() const {
  Statement s(impl_->conn, std::string(kRunCols) + " ORDER BY r.id");
  std::vector<PlannerRun> out;
  while (s.step()) out.push_back(read_run(s));
  return out;
}

BeginRunResult GraspDatabase::begin_run(const RunRequest& q) {
  impl_->require_writable();
  if (q.planner.empty()) throw InputError("begin_run: empty planner name");
  const std::string settings = canonical_json(q.settings_json, "planner settings", true);
  auto& c = impl_->conn;
  Transaction tx(c);
  {
    Statement o(c, "SELECT 1 FROM objects WHERE id = ?");
    o.bind(1, q.object_id);
    if (!o.step()) {
      throw InputError("begin_run: no object with id " + std::to_string(q.object_id) +
                       "; upsert_object returns the id to use");
    }
    Statement h(c, "SELECT 1 FROM hands WHERE id = ?");
    h.bind(1, q.hand_id);
    if (!h.step()) {
      throw InputError("begin_run: no hand with id " + std::to_string(q.hand_id) +
                       "; upsert_hand returns the id to use");
    }
  }
  BeginRunResult out;
  std::int64_t id = -1;
  {
    Statement f(c,
                "SELECT id, status FROM runs WHERE object_id = ? AND hand_id = ? AND planner = ? "
                "AND settings = ? AND seed = ?");
    f.bind(1, q.object_id)
        .bind(2, q.hand_id)
        .bind(3, q.planner)
        .bind(4, settings)
        .bind(5, static_cast<std::int64_t>(q.seed));
    if (f.step()) {
      id = f.int64(0);
      const bool running = f.text(1) == "running";
      if (running) {
        out.state = RunState::kResumed;
        Statement u(c, "UPDATE runs SET attempts = attempts + 1 WHERE id = ?");
        u.bind(1, id).run();
      } else if (q.redo) {
        Statement d(c, "DELETE FROM runs WHERE id = ?");  // grasps cascade
        d.bind(1, id).run();
        id = -1;
      } else {
        out.state = RunState::kFinished;
      }
    }
  }
  if (id < 0) {
    Statement ins(c,
                  "INSERT INTO runs(object_id, hand_id, planner, settings, seed, status, "
                  "started_at) VALUES(?,?,?,?,?,'running',?) RETURNING id");
    ins.bind(1, q.object_id)
        .bind(2, q.hand_id)
        .bind(3, q.planner)
        .bind(4, settings)
        .bind(5, static_cast<std::int64_t>(q.seed))
        .bind(6, detail::utc_now());
    ins.step();
    id = ins.int64(0);
    ins.run();
    out.state = RunState::kNew;
  }
  tx.commit();
  if (out.state != RunState::kFinished) {
    impl_->own_runs.insert(id);
  } else {
    impl_->own_runs.erase(id);
  }
  {
    Statement s(c, "SELECT candidate_index FROM grasps WHERE run_id = ? ORDER BY candidate_index");
    s.bind(1, id);
    while (s.step()) out.stored_candidates.push_back(static_cast<int>(s.int64(0)));
  }
  out.run = *run(id);
  return out;
}

std::int64_t GraspDatabase::add_grasp(std::int64_t run_id, const grasp::Grasp& g) {
  return add_grasps(run_id, std::span<const grasp::Grasp>(&g, 1)).front();
}

std::vector<std::int64_t> GraspDatabase::add_grasps(std::int64_t run_id,
                                                    std::span<const grasp::Grasp> gs) {
  impl_->require_writable();
  std::vector<std::int64_t> ids;
  ids.reserve(gs.size());
  Transaction tx(impl_->conn);
  const auto info = impl_->load_run_info(run_id);
  if (info.status != "running" && !impl_->own_runs.contains(run_id)) {
    throw Error(impl_->conn.path().string() + ": planner run " + std::to_string(run_id) +
                " is finished (" + info.status + "); begin_run returned it as kFinished — " +
                "pass redo to plan it again");
  }
  for (std::size_t i = 0; i < gs.size(); ++i) ids.push_back(impl_->insert(info, run_id, gs[i], i));
  tx.commit();
  return ids;
}

void GraspDatabase::finish_run(std::int64_t run_id, const RunSummary& s) {
  impl_->require_writable();
  const std::string timings = canonical_json(s.timings_json, "run timings", true);
  if (s.candidates < 0 || s.evaluated < 0 || s.force_closure < 0 || s.distinct_fc < 0) {
    throw InputError("finish_run: negative candidate counts");
  }
  auto& c = impl_->conn;
  Transaction tx(c);
  const auto info = impl_->load_run_info(run_id);
  if (info.status != "running" && impl_->own_runs.contains(run_id))
    return;  // finished by another writer
  if (info.status != "running") {
    throw Error(c.path().string() + ": planner run " + std::to_string(run_id) +
                " is already finished (" + info.status + ")");
  }
  Statement u(c,
              "UPDATE runs SET status = ?, finished_at = ?, time_s = ?, timings = ?, "
              "candidates = ?, evaluated = ?, force_closure = ?, distinct_fc = ? WHERE id = ?");
  u.bind(1, status_text(s.status))
      .bind(2, detail::utc_now())
      .bind(3, s.time_s)
      .bind(4, timings)
      .bind(5, s.candidates)
      .bind(6, s.evaluated)
      .bind(7, s.force_closure)
      .bind(8, s.distinct_fc)
      .bind(9, run_id)
      .run();
  tx.commit();
  impl_->own_runs.erase(run_id);
}

// ------------------------------------------------------------------------------------ grasps

namespace {

constexpr const char* kGraspCols =
    "SELECT g.id, g.run_id, g.object_id, g.candidate_index, g.grasp_type, g.start_point, "
    "g.approach, g.roll, g.preshape, g.preshape_q, g.final_q, g.pose, g.contacts, "
    "g.force_closure, g.epsilon, g.norm, g.volume, g.robust_epsilon, g.robust_samples, "
    "r.planner, r.settings, r.seed, h.name, h.joint_names, o.name, o.hash, g.hand_id "
    "FROM grasps g JOIN runs r ON r.id = g.run_id JOIN hands h ON h.id = g.hand_id "
    "JOIN objects o ON o.id = g.object_id";

using JointNameCache = std::map<std::string, std::vector<std::string>>;

StoredGrasp read_grasp(const Statement& s, JointNameCache& names) {
  StoredGrasp out;
  auto& g = out.grasp;
  g.id = s.int64(0);
  out.run_id = s.int64(1);
  out.object_id = s.int64(2);
  g.candidate_index = static_cast<int>(s.int64(3));
  g.grasp_type = s.text(4);
  g.start_point = text_vec(s.text(5), "start_point");
  g.approach = text_vec(s.text(6), "approach");
  g.roll = s.real(7);
  g.preshape = s.text(8);
  g.preshape_q = text_doubles(s.text(9), "preshape_q");
  g.final_q = text_doubles(s.text(10), "final_q");
  g.pose = text_pose(s.text(11));
  g.contacts = text_contacts(s.text(12));
  g.quality.force_closure = s.int64(13) != 0;
  g.quality.epsilon = s.real(14);
  g.quality.norm = s.text(15);
  g.quality.volume = s.real(16);
  g.quality.robust_epsilon = s.real(17);
  g.quality.robust_samples = static_cast<int>(s.int64(18));
  g.planner = s.text(19);
  g.planner_settings = s.text(20);
  g.seed = static_cast<std::uint64_t>(s.int64(21));
  g.hand = s.text(22);
  const std::string jn = s.text(23);
  auto it = names.find(jn);
  if (it == names.end()) {
    it = names.emplace(jn, stored_json(jn, "hands.joint_names", string_list)).first;
  }
  out.joint_names = it->second;
  out.object_name = s.text(24);
  out.object_hash = s.text(25);
  out.hand_id = s.int64(26);
  return out;
}

}  // namespace

namespace {

std::vector<std::int64_t> ids_of(const Connection& c, const char* sql, const std::string& key) {
  Statement s(c, sql);
  s.bind(1, key);
  std::vector<std::int64_t> ids;
  while (s.step()) ids.push_back(s.int64(0));
  return ids;
}

std::string in_list(const std::vector<std::int64_t>& ids) {
  std::string s = "(";
  for (std::size_t i = 0; i < ids.size(); ++i) s += (i ? "," : "") + std::to_string(ids[i]);
  return s + ")";
}

}  // namespace

std::vector<StoredGrasp> GraspDatabase::query_grasps(const GraspQuery& q) const {
  const auto& c = impl_->conn;
  // Resolve names to ids first so the (object_id, quality) index serves the query.
  std::string where = " WHERE 1 = 1";
  if (!q.object.empty()) {
    const auto ids = ids_of(c,
                            "SELECT id FROM objects WHERE name = ?1 OR hash = lower(?1) OR "
                            "(length(?1) >= 6 AND substr(hash, 1, length(?1)) = lower(?1))",
                            q.object);
    if (ids.empty()) return {};
    where += " AND g.object_id IN " + in_list(ids);
  }
  if (!q.hand.empty()) {
    const auto ids = ids_of(c, "SELECT id FROM hands WHERE name = ?1", q.hand);
    if (ids.empty()) return {};
    where += " AND g.hand_id IN " + in_list(ids);
  }
  if (!q.planner.empty()) where += " AND r.planner = ?";
  if (q.run_id >= 0) where += " AND g.run_id = ?";
  if (q.force_closure_only) where += " AND g.force_closure = 1";
  // NULL ε and volume sort last (SQLite's DESC does so by itself).
  const char* nulls_last = c.is_postgres() ? " NULLS LAST" : "";
  Statement s(c, std::string(kGraspCols) + where + " ORDER BY g.force_closure DESC, g.epsilon DESC" +
                     nulls_last + ", g.volume DESC" + nulls_last + ", g.id" +
                     (q.limit >= 0 ? " LIMIT " + std::to_string(q.limit) : std::string()));
  int k = 0;
  if (!q.planner.empty()) s.bind(++k, q.planner);
  if (q.run_id >= 0) s.bind(++k, q.run_id);
  std::vector<StoredGrasp> out;
  JointNameCache names;
  while (s.step()) out.push_back(read_grasp(s, names));
  return out;
}

std::optional<StoredGrasp> GraspDatabase::get_grasp(std::int64_t id) const {
  Statement s(impl_->conn, std::string(kGraspCols) + " WHERE g.id = ?");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  JointNameCache names;
  return read_grasp(s, names);
}

std::int64_t GraspDatabase::count_grasps() const {
  Statement s(impl_->conn, "SELECT COUNT(*) FROM grasps");
  s.step();
  return s.int64(0);
}

}  // namespace pickplan::db
