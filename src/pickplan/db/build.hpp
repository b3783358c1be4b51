#pragma once
// Building grasp databases for many objects: manifests, shards, per-object seeds, a
// resumable build into a database, and merging shard databases into one.
//
//   const auto entries = db::read_manifest("parts.txt");
//   db::BuildSettings s;
//   s.planner = "antipodal"; s.n = 20; s.max_candidates = 2000; s.seed = 7;
//   s.shard = db::parse_shard("1/4");
//   auto database = db::GraspDatabase::open("shard1.db", db::OpenMode::kCreate);
//   const auto r = db::build_database(database, entries, hand, s);
//   ...
//   auto out = db::GraspDatabase::open("all.db", db::OpenMode::kCreate);
//   db::merge_database(out, db::GraspDatabase::open("shard1.db", db::OpenMode::kReadOnly));
//
// What a build stores does not depend on the shard layout, the machine or its load: every
// shard process deals the manifest's objects to the N shards the same way (assign_shards, by
// file size), an object's seed is object_seed(seed, id), and planning stops after n distinct
// force-closure grasps or max_candidates candidates. The wall budget per object is only a safety net: an object it
// stops is stored as incomplete (run status "timeout"). Format and rules: docs/scale.md.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "pickplan/core/deadline.hpp"
#include "pickplan/db/grasp_db.hpp"
#include "pickplan/grasp/generator.hpp"

namespace pickplan::db {

/// One object line of a manifest: `PATH [UNIT] [ID]`.
struct ManifestEntry {
  int line = 0;                  ///< 1-based line in the manifest file
  std::size_t index = 0;         ///< position among the object lines (0-based)
  std::filesystem::path path{};  ///< as written, resolved against the manifest's folder
  std::string unit = "auto";     ///< auto, m, cm, mm, in (as --unit)
  std::string id{};              ///< empty: the file stem + "-" + 8 hex digits of the mesh hash
};

/// Limits of read_manifest.
struct ManifestLimits {
  std::uintmax_t max_bytes = 64u << 20;
  std::size_t max_line_chars = 4096;
  std::size_t max_objects = 1000000;
};

/// Reads a manifest: one object a line, `PATH [UNIT] [ID]` separated by spaces or tabs (a PATH
/// with spaces in double quotes), `#` starts a comment, blank lines ignored. Relative paths are
/// relative to the manifest's folder. Throws InputError "FILE:LINE: what is wrong" for a bad
/// unit, a bad or repeated ID, extra columns, an unterminated quote, or a file that is missing,
/// not a regular file, over the limits, or holds no object. Whether each PATH exists is not
/// checked here: build_database reports missing files and goes on.
std::vector<ManifestEntry> read_manifest(const std::filesystem::path& file,
                                         const ManifestLimits& limits = {});

/// Shard `index` of `count` (0 ≤ index < count).
struct Shard {
  int index = 0;
  int count = 1;
};

/// The shard of every entry, for `count` shards: largest file first (ties in manifest order),
/// each to the shard with the fewest bytes so far (the lowest index among equals) — so shards
/// get similar amounts of work, and every process that reads the same manifest and files deals
/// them the same way. A missing file counts 0 bytes. The files must not change during a build.
std::vector<int> assign_shards(std::span<const ManifestEntry> entries, int count);

/// "I/N" with I counted from 0, e.g. "0/4" ... "3/4". InputError naming `what` otherwise.
Shard parse_shard(std::string_view text, std::string_view what = "--shard");

/// The shard an array job's environment gives: SLURM_ARRAY_TASK_ID with SLURM_ARRAY_TASK_COUNT
/// (offset by SLURM_ARRAY_TASK_MIN and divided by SLURM_ARRAY_TASK_STEP when set), else
/// JOB_COMPLETION_INDEX (Kubernetes Indexed Jobs) with `count` (> 0; the job's completions),
/// else 0/1. `count` > 0 also overrides SLURM_ARRAY_TASK_COUNT. InputError for values that are
/// not integers or out of range, or JOB_COMPLETION_INDEX without a count.
Shard shard_from_environment(int count = 0);

/// The seed of object `id` in a build seeded `seed` (SplitMix64 of seed and the id's FNV-1a
/// hash): independent of the shard layout.
std::uint64_t object_seed(std::uint64_t seed, std::string_view id);

/// The default object id: the file's stem, "-", the first 8 hex digits of the mesh hash.
std::string default_object_id(const std::filesystem::path& path, const std::string& mesh_hash);

/// The run-identity JSON of a build's run (what makes two runs the same run): n,
/// max_candidates, preshape, build_seed and the generator's settings.
std::string build_run_settings(int n, long max_candidates, const std::string& preshape,
                               std::uint64_t build_seed, const std::string& generator_settings);

/// Plans `generator` on the object into run `run_id` (begun with begin_run, not finished):
/// every distinct force-closure grasp is committed as it is found (planner_settings =
/// `run_settings`), so a killed process keeps them and a resumed run with the same seed adds
/// only those missing. Finishes the run with the result's summary unless `finish` is false
/// (the caller's own deadline cut the plan: the run stays unfinished and is resumed next
/// time). `s.on_grasp` is replaced.
grasp::PlanResult plan_into_run(GraspDatabase& db, std::int64_t run_id,
                                const std::string& run_settings,
                                grasp::CandidateGenerator& generator,
                                const grasp::ObjectContext& object, const hand::HandModel& hand,
                                grasp::PlanSettings s,
                                const std::function<bool(const grasp::PlanResult&)>& finish = {});

/// How build_database plans every object of its shard.
struct BuildSettings {
  std::string planner{};       ///< generator name (grasp::generator_names())
  int n = 20;                  ///< stop after this many distinct force-closure grasps
  long max_candidates = 2000;  ///< ... or after this many candidates
  std::uint64_t seed = 0;      ///< build seed; object seeds are object_seed(seed, id)
  std::string preshape{};      ///< as PlanSettings::preshape
  double object_budget_s = 600;  ///< safety net per object: stopped → stored as incomplete
  Shard shard{};
  /// Whole-build deadline: when it ends, the object being planned stays unfinished (resumed
  /// by the next build) and the rest are reported not started.
  Deadline deadline{};
  /// Plan again objects an earlier build stored as incomplete (their grasps are replaced).
  bool retry_incomplete = false;
  /// Called after each object of the shard with (objects done, objects in the shard, grasps
  /// stored so far by this build, seconds elapsed).
  std::function<void(std::size_t, std::size_t, long, double)> progress{};
};

/// What happened to one manifest object.
struct BuildOutcome {
  const ManifestEntry* entry = nullptr;
  /// planned (a new run, complete), resumed (an unfinished run completed), present (an
  /// identical run was already complete: skipped), incomplete (the object budget stopped it),
  /// interrupted (the build's deadline stopped it: resumed next time), not_started (the build's
  /// deadline ended first), missing (no such file), failed (the file could not be used).
  std::string status{};
  std::string id{}, message{};
  std::uint64_t seed = 0;
  std::int64_t run_id = -1;
  long grasps = 0;      ///< grasps the run holds
  long added = 0;       ///< of which this build stored
  long candidates = 0;  ///< candidates the run evaluated
  double time_s = 0;    ///< this build's time on the object (loading included)
  /// True for the outcomes a build must report as a failure (exit 1): missing, failed,
  /// incomplete, interrupted, not_started.
  bool is_problem() const;
};

struct BuildResult {
  std::vector<BuildOutcome> objects{};  ///< the shard's objects, in manifest order
  long grasps_added = 0;                ///< grasps this build stored
  double time_s = 0;
  /// How many objects ended with each status.
  std::map<std::string, long> counts() const;
};

/// The result as JSON text: shard_objects, counts (per status), problems, grasps_added and
/// objects [{index, line, path, unit, id, status, message, seed, run_id, grasps, added,
/// candidates, time_s}] (docs/scale.md, `pickplan db build --json`).
std::string to_json(const BuildResult& result);

/// Plans every object of `settings.shard` into `db` (see the header comment). Objects already
/// complete in `db` are skipped, unfinished ones resumed. A missing or unusable file is
/// reported in its outcome and the build goes on. Throws InputError for an unknown planner or
/// preshape, n ≤ 0 or max_candidates ≤ 0, before anything is stored.
BuildResult build_database(GraspDatabase& db, std::span<const ManifestEntry> entries,
                           const hand::HandModel& hand, const BuildSettings& settings);

struct MergeResult {
  long runs_added = 0;      ///< runs copied (new in the output)
  long runs_completed = 0;  ///< runs unfinished in the output that the input completed
  long runs_present = 0;    ///< runs the output already held complete (deduplicated)
  long runs_unfinished = 0; ///< runs unfinished in the input (copied, still unfinished)
  long grasps_added = 0;
  MergeResult& operator+=(const MergeResult& o) {
    runs_added += o.runs_added;
    runs_completed += o.runs_completed;
    runs_present += o.runs_present;
    runs_unfinished += o.runs_unfinished;
    grasps_added += o.grasps_added;
    return *this;
  }
};

/// {runs_added, runs_completed, runs_present, runs_unfinished, grasps_added} as JSON text.
std::string to_json(const MergeResult& result);

/// Adds every run of `in` (with its object, hand and grasps, in the input's id order) to `out`:
/// a run is identified as in begin_run (object hash, hand, planner, settings, seed), so one
/// already complete in `out` is skipped and nothing stored in `out` is changed or lost. Each
/// run's grasps are added in one transaction; a merge killed midway is completed by running it
/// again.
MergeResult merge_database(GraspDatabase& out, const GraspDatabase& in);

/// The database files `inputs` merged into the file `out` (created if missing), in order: one
/// MergeResult per input, and the output's grasp count afterwards. Every input is opened
/// read-only (InputError for one that is not a grasp database, or that is `out` itself) before
/// `out` is opened, so bad input writes nothing.
struct FileMergeResult {
  std::vector<MergeResult> per_input{};
  MergeResult total{};
  std::int64_t grasps = 0;
};
FileMergeResult merge_database_files(const std::vector<std::filesystem::path>& inputs,
                                     const std::filesystem::path& out);

}  // namespace pickplan::db
