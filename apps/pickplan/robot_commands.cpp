// `pickplan robot ...`: check (URDF, optionally with its SRDF).
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "pickplan/core/error.hpp"
#include "pickplan/geometry/mesh_io.hpp"
#include "pickplan/robot/robot_model.hpp"
#include "pickplan/robot/check.hpp"
#include "pickplan/robot/srdf.hpp"

namespace pickplan::cli {
namespace {

using nlohmann::json;

namespace fs = std::filesystem;

struct CheckOptions {
  std::string urdf;
  std::string srdf;
  std::vector<std::string> packages;
};

int run_check(const Globals& g, const CheckOptions& o) {
  const auto r = robot::check_robot(o.urdf, o.srdf, urdf_settings(o.packages));
  for (std::size_t i = 0; i < r.errors.size() && i < 10; ++i) {
    std::cerr << "error: " << r.errors[i] << "\n";
  }
  if (r.errors.size() > 10) {
    std::cerr << "error: ... and " << r.errors.size() - 10 << " more (see the issues list)\n";
  }
  for (const auto& w : r.warnings) std::cerr << "warning: " << w << "\n";
  const json out = json::parse(r.json);
  if (g.json) {
    std::cout << out.dump(2) << "\n";
  } else {
    std::cout << "robot   " << out["robot"].get<std::string>() << " (" << out["dof"].get<int>()
              << " DoF, " << out["links"].size() << " links, root "
              << out["root"].get<std::string>() << ")\n";
    if (r.issues.empty()) std::cout << "issues  none\n";
    for (const auto& s : r.issues) std::cout << "  - " << s << "\n";
    for (const auto& s : r.warnings) std::cout << "  - warning: " << s << "\n";
  }
  return r.bad_input ? 2 : 0;
}

}  // namespace

void add_package_option(CLI::App* c, std::vector<std::string>& packages) {
  c->add_option("--package", packages,
                "NAME=DIR: resolve package://NAME/... in DIR (repeatable; before "
                "$ROS_PACKAGE_PATH, then the URDF's folder and its parents)")
      ->allow_extra_args(false);
}

robot::UrdfLoadSettings urdf_settings(const std::vector<std::string>& packages) {
  robot::UrdfLoadSettings s;
  for (const auto& p : packages) {
    const auto eq = p.find('=');
    if (eq == 0 || eq == std::string::npos || eq + 1 == p.size())
      throw InputError("--package '" + p +
                       "': expected NAME=DIR, e.g. --package "
                       "panda_description=/opt/ros/share/panda_description");
    s.packages[p.substr(0, eq)] = p.substr(eq + 1);
  }
  s.package_path = robot::ros_package_path();
  return s;
}

void add_robot_commands(CLI::App& app, Globals& g) {
  auto* robot = app.add_subcommand("robot", "load and check robot descriptions (URDF, SRDF)");
  robot->require_subcommand(1);
  auto opts = std::make_shared<CheckOptions>();
  auto* check = robot->add_subcommand("check", "explain what is wrong with a URDF");
  check->add_option("URDF", opts->urdf, "robot description (.urdf)")->required();
  check->add_option("--srdf", opts->srdf,
                    "semantic description (.srdf) to check against the URDF: groups, states, "
                    "end effectors, disabled collision pairs");
  add_package_option(check, opts->packages);
  check->add_flag("--json", g.json, "print JSON for machines");
  check->footer(
      "Example:\n  pickplan robot check panda.urdf --srdf panda.srdf --json\n"
      "Exit code 2 when the URDF or SRDF cannot be read (the line is named), meshes are\n"
      "missing or cannot be loaded, or the SRDF names links, joints or groups that do not\n"
      "exist. A mesh outside the robot's folder (the ROS package holding the URDF, else its\n"
      "folder) or the package it names is a warning.");
  check->callback([&g, opts] { g.exit_code = guarded(g, [&] { return run_check(g, *opts); }); });
}

}  // namespace pickplan::cli
