#include "pickplan/db/export.hpp"

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "pickplan/core/error.hpp"
#include "pickplan/db/acronym.hpp"
#include "pickplan/db/detail/moveit_grasp.hpp"
#include "pickplan/db/detail/output_file.hpp"
#include "pickplan/db/graspit.hpp"
#include "pickplan/db/stored_hands.hpp"
#include "pickplan/geometry/mesh_io.hpp"

namespace pickplan::db {

namespace {

using nlohmann::json;
namespace fs = std::filesystem;

/// A setting's name as `s.names` writes it: min-distance (CLI) or min_distance (Python).
std::string bare(const ExportSettings& s, std::string name) {
  if (s.names == SettingNames::kCli) {
    for (char& c : name) c = c == '_' ? '-' : c;
  }
  return name;
}

/// --min-distance (CLI) or min_distance (Python).
std::string setting(const ExportSettings& s, const std::string& name) {
  return s.names == SettingNames::kCli ? "--" + bare(s, name) : name;
}

/// --out x.h5 (CLI) or out='x.h5' (Python).
std::string setting(const ExportSettings& s, const std::string& name, const std::string& value) {
  return s.names == SettingNames::kCli ? setting(s, name) + " " + value
                                       : name + "='" + value + "'";
}

void warn(const ExportSettings& s, const std::string& message) {
  if (s.warn) s.warn(message);
}

/// Warns when the selection holds objects that share a name (every YCB mesh is
/// textured_simple_reoriented): their grasps would get the same frame_id.
void warn_shared_names(const ExportSettings& s, const std::vector<StoredGrasp>& gs) {
  std::map<std::string, std::set<std::string>> hashes;
  for (const auto& g : gs) hashes[g.object_name].insert(g.object_hash);
  for (const auto& [name, hs] : hashes) {
    if (hs.size() < 2) continue;
    warn(s, std::to_string(hs.size()) + " objects are named '" + name +
                "': their grasps share header.frame_id; export each with " +
                setting(s, "object", "HASH") + " " + setting(s, "object_name", "NAME") +
                " (pickplan grasps list --json shows the hashes)");
  }
}

/// `acronym`: the selection (one object, one hand) as an ACRONYM-style HDF5 file.
ExportResult export_acronym(const GraspDatabase& d, const ExportSettings& s,
                            const std::vector<StoredGrasp>& gs) {
  std::set<std::string> objects, hands_used;
  for (const auto& g : gs) {
    objects.insert(g.object_hash);
    hands_used.insert(g.grasp.hand);
  }
  if (objects.size() > 1 || hands_used.size() > 1) {
    throw InputError(setting(s, "format", "acronym") + ": the selection holds " +
                     std::to_string(objects.size()) + " objects and " +
                     std::to_string(hands_used.size()) +
                     " hands; an ACRONYM file holds one object and one gripper — add " +
                     setting(s, "object", "NAME|HASH") + " and " + setting(s, "hand", "H") +
                     " (pickplan grasps list shows them)");
  }
  StoredHands hands(d, s.warn);
  const auto& h = hands.require(gs.front().hand_id, "the ACRONYM export (its palm link frame)");
  const auto obj = d.object(gs.front().object_id);
  AcronymFile f;
  f.object_file = obj->source_path;
  f.object_scale = geometry::metres_per_unit(geometry::parse_length_unit(obj->unit));
  if (obj->has_mass_properties) {
    f.object_mass = obj->mass;
    f.object_volume = obj->volume;
    f.object_density = obj->density;
    f.object_com = obj->center_of_mass;
    f.object_inertia = obj->inertia;
  }
  f.object_hash = obj->hash;
  f.gripper = h.name;
  for (const auto& g : gs) {
    f.transforms.push_back((g.grasp.pose * h.tcp.inverse()).matrix());
    f.tcp_transforms.push_back(g.grasp.pose.matrix());
    f.epsilon.push_back(g.grasp.quality.epsilon);
    f.force_closure.push_back(g.grasp.quality.force_closure ? 1 : 0);
    f.volume.push_back(g.grasp.quality.volume);
    f.ids.push_back(g.grasp.id);
  }
  write_acronym(s.out, f);
  ExportResult r;
  r.count = gs.size();
  r.object = obj->name;
  r.hand = h.name;
  r.files = {s.out};
  return r;
}

/// GraspIt!'s joint values of a stored grasp: radians, millimetres for prismatic joints.
std::vector<double> graspit_dof_values(const hand::HandModel& h, const std::vector<double>& q) {
  std::vector<double> out;
  for (int i = 0; i < h.dof(); ++i) {
    const auto& joint = h.kinematics.joints[h.kinematics.q_joints[i]];
    const double v = q.at(i);
    out.push_back(joint.type == robot::JointType::kPrismatic ? 1000.0 * v : v);
  }
  return out;
}

/// `graspit`: one GraspIt! world file per grasp in the folder s.out.
ExportResult export_graspit(const GraspDatabase& d, const ExportSettings& s,
                            const std::vector<StoredGrasp>& gs) {
  std::error_code ec;
  fs::create_directories(s.out, ec);
  if (ec) {
    throw InputError(setting(s, "out", s.out) + ": cannot create the folder (" + ec.message() +
                     ")");
  }
  StoredHands hands(d, s.warn);
  std::map<std::int64_t, std::string> object_files;  // object id → its source mesh file
  ExportResult r;
  for (const auto& g : gs) {
    const auto& h = hands.require(g.hand_id, "the GraspIt! export (its palm link frame)");
    auto file = object_files.find(g.object_id);
    if (file == object_files.end()) {
      file = object_files.emplace(g.object_id, d.object(g.object_id)->source_path).first;
    }
    GraspitWorld w;
    w.object_file = file->second;
    w.robot_file = s.graspit_robot.empty() ? "models/robots/" + h.name + "/" + h.name + ".xml"
                                           : s.graspit_robot;
    w.robot_pose = g.grasp.pose * h.tcp.inverse();
    w.dof_values = graspit_dof_values(h, g.grasp.final_q);
    const fs::path path =
        fs::path(s.out) / (g.object_name + "_" + std::to_string(g.grasp.id) + ".xml");
    detail::write_file_atomically(path.string(), write_graspit_world(w));
    r.files.push_back(path);
  }
  r.count = gs.size();
  return r;
}

/// `json`: moveit_msgs/Grasp-shaped JSON, to s.out when given.
ExportResult export_moveit(const GraspDatabase& d, const ExportSettings& s,
                           const std::vector<StoredGrasp>& gs) {
  const detail::MoveItGraspOptions o{s.object_name, s.approach_distance, s.min_distance,
                                     s.max_contact_force};
  json a = json::array();
  StoredHands hands(d, s.warn);
  std::set<std::int64_t> unmounted;
  for (const auto& g : gs) {
    const auto& h = hands.require(g.hand_id, "the MoveIt export");
    if (h.mount.parent_link.empty() && unmounted.insert(g.hand_id).second) {
      warn(s, "hand '" + h.name + "' (" + h.yaml.string() +
                  ") has no mount: grasp_pose is its palm link '" +
                  h.kinematics.links[h.palm_link].name +
                  "' and the joint names are the hand's own; add mount: to the hand file for "
                  "the robot's (docs/hands.md)");
    }
    a.push_back(detail::moveit_grasp(g, h, o));
  }
  if (s.object_name.empty()) warn_shared_names(s, gs);
  const json doc = {{"format", "pickplan-moveit-grasps"},
                    {"version", 1},
                    {"db", d.path().string()},
                    {"count", gs.size()},
                    {"grasps", a}};
  ExportResult r;
  r.count = gs.size();
  r.text = doc.dump(2) + "\n";
  if (!s.out.empty()) {
    detail::write_file_atomically(s.out, r.text);
    r.files = {s.out};
  }
  return r;
}

}  // namespace

void check_export_settings(const ExportSettings& s, const fs::path& db_path) {
  if (s.format == "acronym") {
    if (s.out.empty()) {
      throw InputError(setting(s, "format", "acronym") + " writes an HDF5 file: give " +
                       setting(s, "out", "FILE.h5"));
    }
    detail::refuse_output_over_input(s.out, db_path, setting(s, "out", s.out));
  } else if (s.format == "graspit") {
    if (s.out.empty()) {
      throw InputError(setting(s, "format", "graspit") +
                       " writes one world file per grasp: give " + setting(s, "out", "FOLDER"));
    }
    std::error_code ec;
    if (fs::exists(s.out, ec) && !fs::is_directory(s.out, ec)) {
      throw InputError(setting(s, "out", s.out) + " is a file; " +
                       setting(s, "format", "graspit") + " writes into a folder");
    }
  } else if (s.format == "json") {
    if (!(s.approach_distance >= 0) || !(s.min_distance >= 0) ||
        s.min_distance > s.approach_distance || !std::isfinite(s.approach_distance)) {
      throw InputError(setting(s, "approach_distance") + " / " + setting(s, "min_distance") +
                       ": need 0 <= " + bare(s, "min_distance") +
                       " <= " + bare(s, "approach_distance") + " (m)");
    }
    if (!s.out.empty()) detail::refuse_output_over_input(s.out, db_path, setting(s, "out", s.out));
  } else {
    throw InputError(setting(s, "format", s.format) +
                     ": use json (moveit_msgs/Grasp-shaped), acronym (HDF5, " +
                     setting(s, "out", "FILE.h5") + ") or graspit (world files, " +
                     setting(s, "out", "FOLDER") + ")");
  }
}

ExportResult export_grasps(const GraspDatabase& db, const ExportSettings& s) {
  check_export_settings(s, db.path());
  const auto gs = db.query_grasps(s.query);
  if (gs.empty()) return {};
  if (s.format == "acronym") return export_acronym(db, s, gs);
  if (s.format == "graspit") return export_graspit(db, s, gs);
  return export_moveit(db, s, gs);
}

}  // namespace pickplan::db
