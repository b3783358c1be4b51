// `pickplan robot ...`: check.
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/robot/robot_model.hpp"

namespace pickplan::cli {
namespace {

using nlohmann::json;

struct CheckOptions {
  std::string urdf;
};

int run_check(const Globals& g, const CheckOptions& o) {
  robot::UrdfLoadSettings ls;
  ls.require_meshes = false;  // collect missing meshes as issues instead of stopping at the first
  const auto m = robot::load_urdf(o.urdf, ls);
  std::vector<std::string> issues;
  json links = json::array();
  int missing = 0;
  for (const auto& l : m.links) {
    if (l.collision.empty() && l.has_visual) {
      issues.push_back("link '" + l.name +
                       "' has visual but no collision geometry: it is drawn but cannot collide");
    }
    for (const auto& c : l.collision) {
      if (c.kind != robot::Geometry::Kind::kMesh) continue;
      if (!std::filesystem::exists(c.mesh)) {
        ++missing;
        issues.push_back("link '" + l.name + "': collision mesh not found: " + c.mesh.string() +
                         " (map the package or fix the path)");
        continue;
      }
      try {
        geometry::MeshLoadSettings ms;
        ms.unit = geometry::LengthUnit::kMetre;  // URDF meshes are metres (times <mesh scale>)
        const auto mesh = geometry::load_mesh(c.mesh, ms).mesh;
        const double size = mesh.bounds().extent().cwiseProduct(c.scale.cwiseAbs()).maxCoeff();
        if (size > 5.0) {
          char buf[64];
          std::snprintf(buf, sizeof(buf), "%.3g", size);
          issues.push_back("link '" + l.name + "': collision mesh " + c.mesh.filename().string() +
                           " is " + buf +
                           " m across: probably millimetres; add scale=\"0.001 "
                           "0.001 0.001\" to its <mesh>");
        }
      } catch (const InputError& e) {
        issues.push_back("link '" + l.name + "': " + e.what());
      }
    }
    links.push_back({{"name", l.name}, {"collision_shapes", l.collision.size()}});
  }
  json joints = json::array();
  for (const auto& j : m.joints) {
    if (j.type != robot::JointType::kFixed && !j.mimic && j.velocity <= 0) {
      issues.push_back("joint '" + j.name +
                       "' has no velocity limit (time parameterisation needs one)");
    }
    json jj = {{"name", j.name}, {"type", std::string(robot::to_string(j.type))}};
    if (j.has_position_limits) jj["limits"] = {j.lower, j.upper};
    if (j.mimic) jj["mimic"] = m.joints[j.mimic->joint].name;
    joints.push_back(jj);
  }
  json out = {{"robot", m.name},
              {"file", o.urdf},
              {"dof", m.dof()},
              {"links", links},
              {"joints", joints},
              {"root", m.links[m.root_link].name},
              {"missing_meshes", missing},
              {"issues", issues}};
  if (g.json) {
    std::cout << out.dump(2) << "\n";
  } else {
    std::cout << "robot   " << m.name << " (" << m.dof() << " DoF, " << m.links.size()
              << " links, root " << m.links[m.root_link].name << ")\n";
    if (issues.empty()) std::cout << "issues  none\n";
    for (const auto& s : issues) std::cout << "  - " << s << "\n";
  }
  return missing > 0 ? 2 : 0;
}

}  // namespace

void add_robot_commands(CLI::App& app, Globals& g) {
  auto* robot = app.add_subcommand("robot", "load and check robot descriptions (URDF)");
  robot->require_subcommand(1);
  auto opts = std::make_shared<CheckOptions>();
  auto* check = robot->add_subcommand("check", "explain what is wrong with a URDF");
  check->add_option("URDF", opts->urdf, "robot description (.urdf)")->required();
  check->add_flag("--json", g.json, "print JSON for machines");
  check->footer(
      "Example:\n  pickplan robot check panda.urdf --json\n"
      "Exit code 2 when the URDF cannot be read (the line is named) or meshes are missing.");
  check->callback([&g, opts] { g.exit_code = guarded(g, [&] { return run_check(g, *opts); }); });
}

}  // namespace pickplan::cli
