#pragma once
// Exporting stored grasps to other tools' formats (`pickplan grasps export`,
// pickplan.export_grasps):
//   json     moveit_msgs/Grasp-shaped JSON with pickplan's extras, in the frames and joint
//            names of the robot the hand is mounted on (the hand file's `mount:`)
//   acronym  an ACRONYM-style HDF5 file (acronym.hpp): one object, one hand
//   graspit  one GraspIt! world file per grasp (graspit.hpp) in a folder
// Formats and frames: docs/database.md.
//
//   db::ExportSettings s;
//   s.format = "acronym"; s.out = "bracket.h5"; s.query.object = "bracket";
//   const auto r = db::export_grasps(db, s);   // r.count grasps written
#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "pickplan/db/grasp_db.hpp"

namespace pickplan::db {

/// How messages name the settings: as the CLI's flags (`--out FILE`) or as Python's named
/// arguments (`out='FILE'`).
enum class SettingNames { kCli, kPython };

struct ExportSettings {
  std::string format = "json";  ///< json, acronym or graspit
  /// json: the file to write (empty: only ExportResult::text); acronym: the HDF5 file;
  /// graspit: the folder (created if missing) that gets OBJECT_ID.xml per grasp.
  std::string out{};
  GraspQuery query{};  ///< the grasps exported, best first
  /// json: header.frame_id and allowed_touch_objects (empty: each grasp's stored object name).
  std::string object_name{};
  double approach_distance = 0.10;  ///< json: approach / retreat desired_distance, m
  double min_distance = 0.05;       ///< json: their min_distance, m
  double max_contact_force = 0;     ///< json: N, 0 = no limit
  /// graspit: the robot file the worlds name (empty: models/robots/HAND/HAND.xml).
  std::string graspit_robot{};
  SettingNames names = SettingNames::kCli;
  /// Called with each warning (no "warning: " prefix): a changed or unmounted hand file,
  /// objects that share a name.
  std::function<void(const std::string&)> warn{};
};

struct ExportResult {
  std::size_t count = 0;  ///< grasps exported (0: none matched, nothing written)
  /// json: the document (what `grasps export` prints without --out), also when written to out.
  std::string text{};
  /// acronym: the object's and the hand's names.
  std::string object{}, hand{};
  std::vector<std::filesystem::path> files{};  ///< the files written
};

/// The checks that need no database: a known format, an output where the format needs one
/// (not a file for graspit), 0 <= min_distance <= approach_distance, and an output that is not
/// the database at `db_path` nor one of SQLite's files beside it. InputError naming the
/// setting (as `s.names` says) otherwise.
void check_export_settings(const ExportSettings& s, const std::filesystem::path& db_path);

/// Writes the grasps `s.query` selects from `db` in `s.format` (check_export_settings first).
/// Files are written to a temporary name and renamed, so a reader never sees half of one.
/// Throws InputError for a selection the format cannot hold (acronym: more than one object or
/// hand), a hand whose file cannot be loaded, or an output that cannot be written.
ExportResult export_grasps(const GraspDatabase& db, const ExportSettings& s);

}  // namespace pickplan::db
