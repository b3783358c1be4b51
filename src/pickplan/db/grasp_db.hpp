#pragma once
// GraspDatabase: the SQLite grasp database (objects, hands, planner runs, grasps).
//
// One file, WAL journal, foreign keys on, every write in a transaction. A planner run uses it
// like this:
//
//   auto db = db::GraspDatabase::open("pickplan.db", db::OpenMode::kCreate);
//   const auto object_id = db.upsert_object(db::make_object_record(mesh, "mug", path, "mm"));
//   const auto hand_id = db.upsert_hand(db::make_hand_record(hand));
//   auto run = db.begin_run({object_id, hand_id, "medial-grid", settings_json, seed});
//   if (run.state != db::RunState::kFinished) {
//     for (...) db.add_grasp(run.run.id, grasp);   // each committed: kill -9 keeps it
//     db.finish_run(run.run.id, summary);
//   }
//   auto best = db.query_grasps({.object = "mug", .limit = 10});
//
// Idempotency: a run is identified by (object, hand, planner, canonical settings JSON, seed).
// begin_run on a finished identical run returns it untouched (kFinished); on an unfinished one
// (a writer that died) it resumes it (kResumed) keeping its grasps, and add_grasp ignores a
// grasp the run already holds (same candidate_index and bit-identical pose), so replaying the
// same seeded planner fills in only what was missing. Format and rules: docs/database.md.
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/mesh.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/grasp/grasp.hpp"
#include "pickplan/hand/hand_model.hpp"

namespace pickplan::db {

using geometry::Vec3;

/// Schema version this build writes (and the newest it can read).
constexpr int kSchemaVersion = 1;
/// PRAGMA application_id of a pickplan grasp database ('PkPl').
constexpr std::int32_t kApplicationId = 0x506b506c;

enum class OpenMode {
  kReadOnly,   ///< the file must exist and be a pickplan db of the current schema; no writes
  kReadWrite,  ///< the file must exist; older schemas are migrated forward
  kCreate,     ///< like kReadWrite, and a missing or empty file becomes a new database
};

enum class Synchronous {
  /// WAL + synchronous=NORMAL: a killed process loses no committed transaction; an OS crash
  /// or power cut may drop the last few commits but never corrupts the file. On PostgreSQL
  /// synchronous_commit=off: the same for the client, and a crash of the server's machine may
  /// drop the commits of its last fraction of a second, never corrupting the database.
  kNormal,
  /// synchronous=FULL (PostgreSQL: synchronous_commit=on): every commit is on disk when
  /// add_grasp returns (an fsync each).
  kFull,
};

struct OpenSettings {
  Synchronous synchronous = Synchronous::kNormal;
  /// Wait this long for another connection's lock (a writer's transaction, WAL recovery, the
  /// switch of a new file to WAL) before giving up with InputError.
  int busy_timeout_ms = 30000;
  /// Opening for writing runs PRAGMA quick_check (and refuses a damaged file, untouched) when
  /// the file is at most this big, and at any size when the open had to recover a WAL that a
  /// writer left behind without closing. Above it, damage is found by the statements that
  /// read it (SQLITE_CORRUPT → InputError). quick_check reads every page: 0.05 s for 32 MiB,
  /// 1.3–3.8 s per GB from the page cache, 44 s from a cold disk (docs/database.md).
  std::uintmax_t quick_check_max_bytes = std::uintmax_t{32} << 20;
};

/// An object mesh, identified by the content hash of its triangles in metres.
struct ObjectRecord {
  std::int64_t id = -1;
  std::string hash{};  ///< mesh_content_hash(): 64 hex digits (SHA-256)
  std::string name{};  ///< e.g. the file stem
  std::string source_path{};
  std::string unit = "m";  ///< unit the file was read in (m, cm, mm, in)
  std::int64_t triangles = 0;
  /// Mass properties (uniform density); has_mass_properties is false for meshes that are not
  /// closed (volume not meaningful), and the values are then NaN.
  bool has_mass_properties = false;
  double volume = 0;                                  ///< m³
  double density = 0;                                 ///< kg/m³
  double mass = 0;                                    ///< kg
  Vec3 center_of_mass = Vec3::Zero();                 ///< m, object frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  ///< about the centre of mass, kg·m²
};

struct HandRecord {
  std::int64_t id = -1;
  std::string name{};
  std::string file_hash{};  ///< SHA-256 of the hand YAML and its URDF (64 hex digits)
  std::string file_path{};
  std::vector<std::string> joint_names{};  ///< names of the hand's q entries (size dof)
};

/// SHA-256 (hex) of the triangle soup in metres: each triangle's three corners as
/// little-endian IEEE doubles, in order (vertex numbering and unused vertices do not matter;
/// -0 counts as +0).
std::string mesh_content_hash(const geometry::TriangleMesh& mesh);
/// How output names a database: the file path as given, or a PostgreSQL URL with its password
/// replaced by *** (as GraspDatabase::path() gives it).
std::string display_name(const std::string& db);
/// SHA-256 (hex) of a byte string.
std::string sha256_hex(std::string_view bytes);

/// Object record of a loaded mesh: hash, triangle count, and mass properties at `density`
/// (left out, NaN, when the mesh has no positive volume).
ObjectRecord make_object_record(const geometry::TriangleMesh& mesh, std::string name,
                                std::string source_path, std::string unit, double density = 1000.0);
/// Same for a loaded file: name = the file's stem, unit = the unit it was read in.
ObjectRecord make_object_record(const geometry::MeshLoadResult& loaded,
                                const std::filesystem::path& source, double density = 1000.0);
/// Hand record of a loaded hand: name, hash of its YAML + URDF files, joint names.
HandRecord make_hand_record(const hand::HandModel& hand);

/// Run identity plus bookkeeping. settings_json must be valid JSON; it is stored canonically
/// (keys sorted, no spaces) so key order and formatting do not make a different run.
struct RunRequest {
  std::int64_t object_id = -1;
  std::int64_t hand_id = -1;
  std::string planner{};
  std::string settings_json = "{}";
  std::uint64_t seed = 0;
  /// true: an identical finished run is deleted with its grasps and started again.
  bool redo = false;
};

/// What finish_run records. status: ok / timeout / no_result (core Status).
struct RunSummary {
  Status status = Status::kOk;
  double time_s = 0;                ///< wall time of the run
  std::string timings_json = "{}";  ///< free-form timing breakdown (JSON object)
  std::int64_t candidates = 0;      ///< candidates generated
  std::int64_t evaluated = 0;       ///< candidates closed and scored
  std::int64_t force_closure = 0;   ///< of those, force closure
  std::int64_t distinct_fc = 0;     ///< distinct force-closure grasps
};

struct PlannerRun {
  std::int64_t id = -1;
  std::int64_t object_id = -1, hand_id = -1;
  std::string object_name{}, hand_name{};
  std::string planner{}, settings_json{};
  std::uint64_t seed = 0;
  std::string status = "running";           ///< running, ok, timeout, no_result
  std::string started_at{}, finished_at{};  ///< ISO 8601 UTC; finished_at empty while running
  int attempts = 1;                         ///< 1 + times an unfinished run was resumed
  RunSummary summary{};                     ///< meaningful once finished
  std::int64_t grasp_count = 0;             ///< grasps stored for this run
};

enum class RunState {
  kNew,       ///< no identical run existed: a fresh run was started
  kResumed,   ///< an identical unfinished run existed: it continues, its grasps kept
  kFinished,  ///< an identical finished run existed: returned as is, nothing to do
};

struct BeginRunResult {
  PlannerRun run{};
  RunState state = RunState::kNew;
  /// candidate_index of every grasp the run already holds (kResumed / kFinished), ascending.
  std::vector<int> stored_candidates{};
};

/// Filter for query_grasps. Empty strings and negative ids match everything.
struct GraspQuery {
  std::string object{};  ///< object name, full hash, or a hash prefix of ≥ 6 hex digits
  std::string hand{};    ///< hand name
  std::string planner{};
  std::int64_t run_id = -1;
  bool force_closure_only = false;
  std::int64_t limit = -1;  ///< at most this many (-1: all)
};

/// A grasp as stored, with the names of what it belongs to.
struct StoredGrasp {
  grasp::Grasp grasp{};  ///< grasp.id is the database id
  std::int64_t run_id = -1;
  std::int64_t object_id = -1;
  std::int64_t hand_id = -1;  ///< GraspDatabase::hand(hand_id): the hand's record
  std::string object_name{}, object_hash{};
  std::vector<std::string> joint_names{};  ///< the hand's (for postures)
};

class GraspDatabase {
 public:
  /// Opens (or, with kCreate, creates) the database at `path`. Throws InputError — and leaves
  /// the file byte-for-byte untouched — when it is not a SQLite file (random bytes,
  /// truncated), another application's SQLite file, a pickplan db with a newer schema than
  /// this build knows, damaged (opening for writing: see OpenSettings::quick_check_max_bytes),
  /// or missing (kReadOnly / kReadWrite). Any number of processes and threads (one handle
  /// each) may open the same file at once; kReadOnly works in folders that cannot be written
  /// and leaves no -wal/-shm files behind when it refuses a file.
  ///
  /// `path` may also be a PostgreSQL URL (postgresql://user@host:port/dbname, libpq's
  /// format): the grasp database then lives in that server's database (current schema), which
  /// must exist; kCreate creates the tables. Any number of processes on any machines may use
  /// it at once: writers take turns (a transaction-level advisory lock, waiting up to
  /// busy_timeout_ms), readers never wait. A server that cannot be reached is an InputError
  /// within 5 s (the URL's connect_timeout overrides).
  static GraspDatabase open(const std::filesystem::path& path, OpenMode mode,
                            const OpenSettings& settings = {});
  ~GraspDatabase();
  GraspDatabase(GraspDatabase&&) noexcept;
  GraspDatabase& operator=(GraspDatabase&&) noexcept;

  /// The file, or the PostgreSQL URL without its password.
  const std::filesystem::path& path() const;
  int schema_version() const;
  /// True when the database is on a PostgreSQL server.
  bool is_postgres() const;

  /// Inserts the object or, when its hash is known, returns the existing id (name, source
  /// and mass properties of the first insert are kept).
  std::int64_t upsert_object(const ObjectRecord& object);
  /// Same for hands, keyed by (name, file_hash): a changed hand file is a different hand.
  std::int64_t upsert_hand(const HandRecord& hand);
  std::optional<ObjectRecord> object(std::int64_t id) const;
  std::vector<ObjectRecord> objects() const;
  std::optional<HandRecord> hand(std::int64_t id) const;

  /// Starts a run, resumes an unfinished identical one, or returns a finished identical one
  /// (see the header comment). Throws InputError for an unknown object/hand id, an empty
  /// planner name or settings that are not JSON.
  BeginRunResult begin_run(const RunRequest& request);
  /// Adds one grasp in its own committed transaction and returns its id (the existing id when
  /// the run already holds it). The grasp's hand, planner, planner_settings and seed must be
  /// empty/0 or equal the run's (they are filled from the run on read). Throws for an unknown
  /// run, for NaN/Inf in pose, points or joint values, and for a finished run — except one
  /// this handle began or resumed that another writer finished meanwhile (two identical plans
  /// at once): its grasps are then added to it as usual.
  std::int64_t add_grasp(std::int64_t run_id, const grasp::Grasp& g);
  /// Adds many grasps in ONE transaction (all or none); ids in order.
  std::vector<std::int64_t> add_grasps(std::int64_t run_id, std::span<const grasp::Grasp> gs);
  /// Marks the run finished with its summary. Throws for an unknown or already finished run;
  /// a run this handle began or resumed that another writer finished meanwhile keeps that
  /// writer's summary (no error).
  void finish_run(std::int64_t run_id, const RunSummary& summary);

  std::optional<PlannerRun> run(std::int64_t run_id) const;
  std::vector<PlannerRun> runs() const;

  /// Grasps matching `q`, best first: force closure, then ε, then volume (descending), then id.
  std::vector<StoredGrasp> query_grasps(const GraspQuery& q) const;
  std::optional<StoredGrasp> get_grasp(std::int64_t id) const;
  std::int64_t count_grasps() const;

  /// "ok" or the problems found: PRAGMA integrity_check on SQLite; on PostgreSQL (whose
  /// server keeps pages and constraints intact) that every grasp belongs to its run's object
  /// and hand.
  std::string integrity_check() const;

  struct Impl;

 private:
  explicit GraspDatabase(std::unique_ptr<Impl> impl);
  static GraspDatabase open_postgres(const std::string& url, OpenMode mode,
                                     const OpenSettings& settings);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pickplan::db
