// Grasp files: the JSON `pickplan grasps plan --json` and `grasps show --json` write, read
// back by the commands that act on planned grasps (sim grasp, plan).
#include <cmath>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/core/log.hpp"
#include "pickplan/core/input_file.hpp"
#include "pickplan/db/acronym.hpp"
#include "pickplan/db/graspit.hpp"

namespace pickplan::cli {

using nlohmann::json;

namespace {

Eigen::Isometry3d pose_from_json(const json& j, const std::string& where) {
  try {
    const auto& p = j.at("position");
    const auto& o = j.at("orientation");
    const Eigen::Quaterniond q(o.at("w").get<double>(), o.at("x").get<double>(),
                               o.at("y").get<double>(), o.at("z").get<double>());
    if (!(std::abs(q.norm() - 1.0) < 1e-3)) throw InputError(where + ": quaternion not unit");
    Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
    out.linear() = q.normalized().toRotationMatrix();
    out.translation() = Eigen::Vector3d(p.at("x").get<double>(), p.at("y").get<double>(),
                                  p.at("z").get<double>());
    if (!out.translation().allFinite()) throw InputError(where + ": position is not finite");
    return out;
  } catch (const json::exception& e) {
    throw InputError(where + ": expected {\"position\": {x, y, z}, \"orientation\": {x, y, z, "
                             "w}} (" +
                     e.what() + ")");
  }
}

}  // namespace

namespace {

/// An ACRONYM-style HDF5 file: the TCP poses it records (pickplan's), else its gripper frames
/// (the palm link) moved to the hand's TCP; every grasp opens to the hand's default preshape.
std::vector<GraspCase> read_acronym_cases(const std::string& path, std::optional<long> only,
                                          const hand::HandModel& hand) {
  db::AcronymFile f;
  try {
    f = db::read_acronym(path);
  } catch (const InputError& e) {
    throw InputError(std::string("--grasps ") + e.what());
  }
  if (!f.gripper.empty() && f.gripper != hand.name) {
    log::warn("--grasps " + path + ": grasps of gripper '" + f.gripper + "', used with hand '" +
              hand.name + "' (its palm link frame and TCP)");
  }
  std::vector<GraspCase> out;
  for (std::size_t i = 0; i < f.transforms.size(); ++i) {
    if (only && static_cast<long>(i) != *only) continue;
    GraspCase c;
    c.index = static_cast<long>(i);
    const Eigen::Matrix4d m = f.tcp_transforms.empty() ? Eigen::Matrix4d(f.transforms[i] * hand.tcp.matrix())
                                                       : f.tcp_transforms[i];
    c.pose.matrix() = m;
    c.preshape_q = hand.preshape(hand.default_preshape);
    c.record = json::object();
    if (!f.epsilon.empty()) c.record["epsilon"] = std::isfinite(f.epsilon[i]) ? json(f.epsilon[i]) : json();
    if (!f.force_closure.empty()) c.record["force_closure"] = f.force_closure[i] != 0;
    if (!f.ids.empty()) c.record["id"] = f.ids[i];
    out.push_back(std::move(c));
  }
  if (only && out.empty()) {
    throw InputError("--index " + std::to_string(*only) + ": " + path + " holds " +
                     std::to_string(f.transforms.size()) + " grasp(s)");
  }
  return out;
}

/// A GraspIt! world file: its robot pose (the hand's base, its palm link) moved to the TCP; the
/// hand opened to its default preshape.
std::vector<GraspCase> read_graspit_case(const std::string& path, std::optional<long> only,
                                         const hand::HandModel& hand) {
  std::string text;
  try {
    text = read_regular_file(path, "GraspIt! world file", 64u << 20);
  } catch (const InputError& e) {
    throw InputError(std::string("--grasps ") + e.what());
  }
  const auto w = db::parse_graspit_world(text, "--grasps " + path);
  if (only && *only != 0) {
    throw InputError("--index " + std::to_string(*only) + ": " + path +
                     " is a GraspIt! world file, which holds one grasp (index 0)");
  }
  GraspCase c;
  c.index = 0;
  c.record = json::object();
  c.pose = w.object_pose.inverse() * w.robot_pose * hand.tcp;
  c.preshape_q = hand.preshape(hand.default_preshape);
  return {c};
}

bool has_extension(const std::string& path, std::initializer_list<const char*> exts) {
  for (const char* ext : exts) {
    const std::string e(ext);
    if (path.size() >= e.size() && path.compare(path.size() - e.size(), e.size(), e) == 0) return true;
  }
  return false;
}

}  // namespace

std::vector<GraspCase> read_grasp_cases(const std::string& path, std::optional<long> only,
                                        const hand::HandModel& hand) {
  if (has_extension(path, {".h5", ".hdf5"})) return read_acronym_cases(path, only, hand);
  if (has_extension(path, {".xml"})) return read_graspit_case(path, only, hand);
  const int dof = hand.dof();
  std::string text;
  try {
    text = read_regular_file(path, "grasps JSON");
  } catch (const InputError& e) {
    throw InputError(std::string("--grasps ") + e.what());
  }
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::exception& e) {
    throw InputError("--grasps " + path + ": not JSON (" + e.what() + ")");
  }
  const json list = doc.is_object() && doc.contains("grasps") ? doc["grasps"]
                    : doc.is_array()                           ? doc
                                                               : json::array({doc});
  std::vector<GraspCase> out;
  for (std::size_t i = 0; i < list.size(); ++i) {
    if (only && static_cast<long>(i) != *only) continue;
    const std::string where = "--grasps " + path + ": grasp " + std::to_string(i);
    const json& g = list[i];
    if (!g.is_object() || !g.contains("pose") || !g.contains("preshape_q")) {
      throw InputError(where + ": needs \"pose\" and \"preshape_q\" (the output of "
                               "`pickplan grasps plan --json`)");
    }
    GraspCase c;
    c.index = static_cast<long>(i);
    c.record = g;
    c.pose = pose_from_json(g["pose"], where + " pose");
    try {
      c.preshape_q = g["preshape_q"].get<std::vector<double>>();
    } catch (const json::exception&) {
      throw InputError(where + ": preshape_q must be an array of numbers");
    }
    if (static_cast<int>(c.preshape_q.size()) != dof) {
      throw InputError(where + ": preshape_q has " + std::to_string(c.preshape_q.size()) +
                       " values but the hand has " + std::to_string(dof) +
                       " joints (a grasp of another hand?)");
    }
    out.push_back(std::move(c));
  }
  if (only && out.empty()) {
    throw InputError("--index " + std::to_string(*only) + ": " + path + " holds " +
                     std::to_string(list.size()) + " grasp(s)");
  }
  return out;
}

}  // namespace pickplan::cli
