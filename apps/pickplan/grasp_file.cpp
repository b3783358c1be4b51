// Grasp files: the JSON `pickplan grasps plan --json` and `grasps show --json` write, read
// back by the commands that act on planned grasps (sim grasp, plan).
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/core/input_file.hpp"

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

std::vector<GraspCase> read_grasp_cases(const std::string& path, std::optional<long> only, int dof) {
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
