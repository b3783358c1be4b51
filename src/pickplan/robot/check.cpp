#include "pickplan/robot/check.hpp"

#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "pickplan/core/error.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/robot/srdf.hpp"

namespace pickplan::robot {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// Larger than any robot link or offset: almost always millimetres read as metres.
constexpr double kScaleLimit = 5.0;

std::string metres(double x) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.3g", x);
  return buf;
}

// `p` with `..` and symbolic links resolved (as far as it exists).
fs::path real(const fs::path& p) {
  std::error_code ec;
  const fs::path r = fs::weakly_canonical(p, ec);
  return ec ? fs::absolute(p).lexically_normal() : r;
}

// Whether `p` lies in the folder tree `root`.
bool inside(const fs::path& p, const fs::path& root) {
  const fs::path a = real(p), b = real(root);
  return std::mismatch(b.begin(), b.end(), a.begin(), a.end()).first == b.end();
}

struct MeshFindings {
  std::vector<std::string> issues, errors, warnings;
  int missing = 0, unreadable = 0;
};

// A collision mesh: it exists, loads, has a plausible size and stays in the robot's folder
// tree (or the package it was resolved through).
void check_mesh(const std::string& urdf, const fs::path& robot_root, const Link& l,
                const Geometry& c, MeshFindings& f) {
  const std::string where =
      urdf + ":" + std::to_string(c.source_line) + ": link '" + l.name + "' <collision> <mesh>: ";
  if (std::error_code ec; !fs::exists(c.mesh, ec)) {
    ++f.missing;
    f.errors.push_back(where + "collision mesh not found: " + c.mesh.string() +
                       " (map the package with --package NAME=DIR or fix the path)");
    f.issues.push_back(f.errors.back());
    return;
  }
  if (!inside(c.mesh, robot_root) && (c.package_root.empty() || !inside(c.mesh, c.package_root))) {
    f.warnings.push_back(
        where + "mesh " + real(c.mesh).string() + " is outside the robot's folder " +
        robot_root.string() +
        (c.package_root.empty() ? "" : " and its package " + c.package_root.string()) +
        ": check the path ('../' leaves the folder)");
  }
  try {
    geometry::MeshLoadSettings ms;
    ms.unit = geometry::LengthUnit::kMetre;  // URDF meshes are metres (times <mesh scale>)
    const auto mesh = geometry::load_mesh(c.mesh, ms).mesh;
    const double size = mesh.bounds().extent().cwiseProduct(c.scale.cwiseAbs()).maxCoeff();
    if (size > kScaleLimit) {
      f.issues.push_back("link '" + l.name + "': collision mesh " + c.mesh.filename().string() +
                         " is " + metres(size) +
                         " m across: probably millimetres; add scale=\"0.001 "
                         "0.001 0.001\" to its <mesh>");
    }
  } catch (const InputError& e) {
    ++f.unreadable;
    f.errors.push_back(where + "cannot load " + c.mesh.string() + ": " + e.what());
    f.issues.push_back(f.errors.back());
  }
}

/// Links: collision meshes (exist, load, plausible size, inside the robot's folder), shape
/// sizes, links that move without geometry. Fills `frames` (pure frames on fixed joints).
json check_links(const RobotModel& m, const std::string& urdf, MeshFindings& mf, json& frames) {
  const fs::path robot_root = robot_folder(urdf);
  auto& issues = mf.issues;
  json links = json::array();
  for (const auto& l : m.links) {
    if (l.collision.empty() && l.has_visual) {
      issues.push_back("link '" + l.name +
                       "' has visual but no collision geometry: it is drawn but cannot collide");
    }
    for (const auto& c : l.collision) {
      if (c.kind == Geometry::Kind::kMesh) check_mesh(urdf, robot_root, l, c, mf);
    }
    for (const auto& c : l.collision) {
      double size = c.origin.translation().norm();
      if (c.kind == Geometry::Kind::kBox) size = std::max(size, c.size.maxCoeff());
      if (c.kind == Geometry::Kind::kCylinder || c.kind == Geometry::Kind::kCapsule) {
        size = std::max({size, c.radius, c.length});
      }
      if (c.kind == Geometry::Kind::kSphere) size = std::max(size, c.radius);
      if (size > kScaleLimit) {
        issues.push_back("link '" + l.name + "': collision " +
                         std::string(c.kind == Geometry::Kind::kMesh ? "mesh" : "shape") +
                         " at line " + std::to_string(c.source_line) + " is " + metres(size) +
                         " m in size or offset: probably millimetres; divide by 1000");
      }
    }
    if (l.collision.empty() && !l.has_visual) {
      // A pure frame (flange, TCP) hangs on a fixed joint; a body that moves should collide.
      const int pj = l.parent_joint;
      if (pj >= 0 && m.joints[pj].type != JointType::kFixed) {
        issues.push_back("link '" + l.name + "' moves (joint '" + m.joints[pj].name +
                         "') but has no collision geometry: it cannot collide");
      } else {
        frames.push_back(l.name);
      }
    }
    links.push_back({{"name", l.name}, {"collision_shapes", l.collision.size()}});
  }
  return links;
}

/// Joints: velocity and position limits, continuous joints, origins in millimetres.
json check_joints(const RobotModel& m, std::vector<std::string>& issues) {
  json joints = json::array();
  for (const auto& j : m.joints) {
    if (j.type != JointType::kFixed && !j.mimic && j.velocity <= 0) {
      issues.push_back("joint '" + j.name +
                       "' has no velocity limit (time parameterisation needs one)");
    }
    if (j.has_position_limits && !j.mimic && j.lower == j.upper) {
      issues.push_back("joint '" + j.name + "' has lower = upper = " + metres(j.lower) +
                       ": it cannot move (a <limit> without lower/upper defaults to 0)");
    }
    if (j.type == JointType::kContinuous && !j.mimic) {
      issues.push_back("joint '" + j.name +
                       "' is continuous: no position limits (planners sample it in [-pi, pi])");
    }
    const double offset = j.origin.translation().norm();
    if (offset > kScaleLimit) {
      issues.push_back("joint '" + j.name + "' <origin> is " + metres(offset) +
                       " m from its parent link: probably millimetres; URDF lengths are metres");
    }
    json jj = {{"name", j.name}, {"type", std::string(to_string(j.type))}};
    if (j.has_position_limits) jj["limits"] = {j.lower, j.upper};
    if (j.mimic) jj["mimic"] = m.joints[j.mimic->joint].name;
    joints.push_back(jj);
  }
  return joints;
}

/// The SRDF against the URDF: names that are not there are errors (counted in `problems_n`).
json check_srdf(const RobotModel& m, const std::string& srdf_path, MeshFindings& mf,
                int& problems_n) {
  std::vector<std::string> problems;
  const auto srdf = load_srdf(srdf_path, &m, &problems);
  problems_n = static_cast<int>(problems.size());
  for (auto& p : problems) {
    mf.errors.push_back(p);
    mf.issues.push_back(p);
  }
  if (srdf.robot_name != m.name) {
    mf.issues.push_back(srdf_path + ": <robot name='" + srdf.robot_name + "'> but the URDF is '" +
                        m.name + "'");
  }
  json groups = json::array();
  for (const auto& gr : srdf.groups) {
    json gj = {{"name", gr.name}};
    if (problems.empty()) {
      json names = json::array();
      for (int jx : group_joints(srdf, m, gr.name)) names.push_back(m.joints[jx].name);
      gj["joints"] = names;
    }
    groups.push_back(gj);
  }
  json states = json::array();
  for (const auto& st : srdf.group_states) states.push_back({{"name", st.name}, {"group", st.group}});
  json ees = json::array();
  for (const auto& ee : srdf.end_effectors) {
    ees.push_back({{"name", ee.name}, {"group", ee.group}, {"parent_link", ee.parent_link}});
  }
  return {{"file", srdf_path},
          {"groups", groups},
          {"group_states", states},
          {"end_effectors", ees},
          {"disabled_collisions", srdf.disabled_collisions.size()},
          {"problems", problems}};
}

}  // namespace

RobotCheck check_robot(const std::string& urdf, const std::string& srdf_path, UrdfLoadSettings ls) {
  ls.require_meshes = false;  // collect missing meshes as issues instead of stopping at the first
  const auto m = load_urdf(urdf, ls);
  MeshFindings mf;
  json frames = json::array();  // links without geometry on fixed joints (TCP, flange)
  const json links = check_links(m, urdf, mf, frames);
  const json joints = check_joints(m, mf.issues);
  int srdf_problems = 0;
  const json srdf_json = srdf_path.empty() ? json() : check_srdf(m, srdf_path, mf, srdf_problems);
  json out = {{"robot", m.name},
              {"file", urdf},
              {"dof", m.dof()},
              {"links", links},
              {"joints", joints},
              {"root", m.links[m.root_link].name},
              {"frames", frames},
              {"missing_meshes", mf.missing},
              {"unreadable_meshes", mf.unreadable},
              {"issues", mf.issues},
              {"warnings", mf.warnings}};
  if (!srdf_path.empty()) out["srdf"] = srdf_json;
  RobotCheck r;
  r.json = out.dump();
  r.errors = mf.errors;
  r.warnings = mf.warnings;
  r.issues = mf.issues;
  r.bad_input = mf.missing > 0 || mf.unreadable > 0 || srdf_problems > 0;
  return r;
}

}  // namespace pickplan::robot
